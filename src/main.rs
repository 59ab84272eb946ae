//! The `flexarm` binary: parses the command line, calls one library
//! function per subcommand, prints the result or the error, and exits with
//! 0 (success), 1 (a requirement or solver failed) or 2 (bad input).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand};
use flexarm::commands::{self, CommandError, Options};

#[derive(Parser)]
#[command(
    name = "flexarm",
    version,
    about = "Design of lightweight flexible robot arms: modes, dynamics, shape optimization",
    after_help = "Examples:\n  flexarm optimize problems/paper_optimize.toml --require-gain 1.0\n  flexarm modes problems/paper_uniform.toml\n  flexarm simulate problems/paper_sine.toml --out /tmp/run\n  flexarm check problems/*.toml"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Natural frequencies (Hz and rad/s) and mode shapes.
    #[command(after_help = "Example:\n  flexarm modes problems/paper_uniform.toml --json")]
    Modes(Common),
    /// Newmark response to the joint torques.
    #[command(after_help = "Example:\n  flexarm simulate problems/paper_sine.toml")]
    Simulate(Common),
    /// The [sweep] study: one run per value, overlaid plots.
    #[command(after_help = "Example:\n  flexarm sweep problems/paper_fig4_payload.toml")]
    Sweep(Common),
    /// Shape optimization of the [optimization] study, then the dynamics of
    /// the initial versus the optimized design.
    #[command(after_help = "Example:\n  flexarm optimize problems/paper_optimize.toml --require-gain 1.0")]
    Optimize {
        #[command(flatten)]
        common: Common,
        /// Exit 1 unless f_optimized ≥ G · f_initial (a CI gate).
        #[arg(long, value_name = "G")]
        require_gain: Option<f64>,
    },
    /// Validate problem files, run nothing.
    #[command(after_help = "Example:\n  flexarm check problems/*.toml")]
    Check {
        /// Problem files (TOML).
        #[arg(required = true)]
        files: Vec<PathBuf>,
    },
}

#[derive(Args)]
struct Common {
    /// Problem file (TOML).
    file: PathBuf,
    /// Results folder [default: results/<name>/].
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Print summary.json to stdout, and nothing else.
    #[arg(long)]
    json: bool,
    /// No table on stdout, no progress bar.
    #[arg(long)]
    quiet: bool,
}

impl Common {
    fn options(&self) -> Options {
        Options {
            out: self.out.clone(),
            json: self.json,
            quiet: self.quiet,
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Modes(c) => commands::modes(&c.file, &c.options()),
        Command::Simulate(c) => commands::simulate(&c.file, &c.options()),
        Command::Sweep(c) => commands::sweep(&c.file, &c.options()),
        Command::Optimize { common, require_gain } => {
            commands::optimize(&common.file, &common.options(), *require_gain)
        }
        Command::Check { files } => {
            return match commands::check(files) {
                Ok(out) => {
                    print!("{out}");
                    ExitCode::SUCCESS
                }
                Err(errors) => {
                    for e in errors {
                        eprintln!("error: {e}");
                    }
                    ExitCode::from(2)
                }
            };
        }
    };
    match result {
        Ok(out) => {
            print!("{out}");
            ExitCode::SUCCESS
        }
        Err(e) => report(&e),
    }
}

fn report(e: &CommandError) -> ExitCode {
    eprint!("error: {e}");
    let mut source = std::error::Error::source(e);
    while let Some(s) = source {
        eprint!(": {s}");
        source = s.source();
    }
    eprintln!();
    ExitCode::from(e.exit_code() as u8)
}
