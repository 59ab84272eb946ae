//! The `flexarm` binary: parses the command line, calls one library
//! function per subcommand, prints the result or the error, and exits with
//! 0 (success), 1 (a requirement or solver failed) or 2 (bad input).

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, CommandFactory, Parser, Subcommand};
use clap_complete::Shell;
use flexarm::commands::{self, CommandError, Options};

#[derive(Parser)]
#[command(
    name = "flexarm",
    version,
    disable_help_subcommand = true,
    about = "Design of lightweight flexible robot arms: modes, dynamics, shape optimization",
    after_help = "Examples:\n  flexarm optimize problems/paper_optimize.toml --require-gain 1.0\n  flexarm modes problems/paper_uniform.toml\n  flexarm simulate problems/paper_sine.toml --out /tmp/run\n  flexarm check problems/*.toml"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Static equilibrium under [gravity] with the drives holding: tip
    /// deflections, servo sag, bending moment and stress along each link.
    #[command(after_help = "Example:\n  flexarm static problems/tube_arm_vertical.toml")]
    Static(Common),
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
        #[arg(long, value_name = "G", allow_hyphen_values = true)]
        require_gain: Option<f64>,
    },
    /// The [study]: many variants (grid, latin-hypercube, monte-carlo) of
    /// one problem, each run as modes, simulate, static or optimize, in
    /// parallel; shardable across a cluster.
    #[command(
        after_help = "Examples:\n  flexarm study problems/study_monte_carlo.toml\n  flexarm study problems/study_monte_carlo.toml --shard 2/8 --resume\n  flexarm study problems/study_monte_carlo.toml --variant 7 > v.toml\n  sbatch examples/slurm/study.sbatch (a Slurm job array, then a merge)"
    )]
    Study {
        #[command(flatten)]
        common: Common,
        /// Run only shard K of N: the variants i with i mod N = K − 1.
        /// Without it, a Slurm job array's SLURM_ARRAY_TASK_* variables
        /// choose the shard; default folder results/<name>-shard-K-of-N/.
        #[arg(long, value_name = "K/N")]
        shard: Option<String>,
        /// Keep the finished rows of the run in the results folder and run
        /// only the rest (refused if the problem file changed).
        #[arg(long)]
        resume: bool,
        /// `--keep runs`: each variant's problem file and full results in
        /// runs/<variant>.toml and runs/<variant>/.
        #[arg(long, value_name = "WHAT", value_parser = ["runs"])]
        keep: Option<String>,
        /// Print variant N (a row's `variant`) as a problem file and run
        /// nothing: `flexarm study F --variant 7 > v.toml` reruns it with any
        /// command and its full results.
        #[arg(long, value_name = "N", conflicts_with_all = ["shard", "resume", "keep", "out", "json"])]
        variant: Option<u64>,
    },
    /// Join the results folders of a study's shards into one, as the
    /// unsharded run writes it.
    #[command(after_help = "Example:\n  flexarm merge results/mc-shard-*-of-4 --out results/mc")]
    Merge {
        /// The shards' results folders, in any order.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// The merged study's folder.
        #[arg(long, value_name = "DIR", required = true)]
        out: PathBuf,
        /// Print summary.json to stdout, and nothing else.
        #[arg(long)]
        json: bool,
        /// No text on stdout.
        #[arg(long)]
        quiet: bool,
    },
    /// Validate problem files, run nothing.
    #[command(after_help = "Example:\n  flexarm check problems/*.toml")]
    Check {
        /// Problem files (TOML).
        #[arg(required = true)]
        files: Vec<PathBuf>,
    },
    /// Print the JSON Schema of the problem file (for editors with TOML
    /// schema support).
    #[command(after_help = "Example:\n  flexarm schema > flexarm.schema.json")]
    Schema,
    /// Print a shell completion script.
    #[command(
        after_help = "Example:\n  flexarm completions bash > ~/.local/share/bash-completion/completions/flexarm"
    )]
    Completions {
        /// The shell to complete for.
        shell: Shell,
    },
    /// Print the man page (roff).
    #[command(after_help = "Example:\n  flexarm man > flexarm.1 && man ./flexarm.1")]
    Man,
    /// Print this help, or the help of a command.
    Help {
        /// The command to explain.
        command: Option<String>,
    },
}

#[derive(Args)]
struct Common {
    /// Problem file (TOML).
    file: PathBuf,
    /// Results folder [default: results/<name>/]; replaced as a whole, so
    /// it must be new, empty, or an earlier flexarm results folder.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Print summary.json to stdout, and nothing else.
    #[arg(long)]
    json: bool,
    /// No table on stdout, no warnings, no progress bar.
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
        Command::Static(c) => commands::statics(&c.file, &c.options()),
        Command::Simulate(c) => commands::simulate(&c.file, &c.options()),
        Command::Sweep(c) => commands::sweep(&c.file, &c.options()),
        Command::Optimize { common, require_gain } => {
            commands::optimize(&common.file, &common.options(), *require_gain)
        }
        Command::Study {
            common,
            variant: Some(n),
            ..
        } => commands::study_variant(&common.file, *n),
        Command::Study {
            common,
            shard,
            resume,
            keep,
            variant: None,
        } => {
            let flags = commands::StudyFlags {
                shard: shard.clone(),
                resume: *resume,
                keep_runs: keep.is_some(),
            };
            commands::study(&common.file, &common.options(), &flags)
        }
        Command::Merge {
            dirs,
            out,
            json,
            quiet,
        } => {
            let opts = Options {
                out: Some(out.clone()),
                json: *json,
                quiet: *quiet,
            };
            commands::merge(dirs, &opts)
        }
        Command::Check { files } => {
            return match commands::check(files) {
                Ok(out) => print(out.as_bytes()),
                Err(errors) => {
                    for e in errors {
                        report(&e);
                    }
                    ExitCode::from(2)
                }
            };
        }
        Command::Schema => Ok(commands::schema()),
        Command::Completions { shell } => {
            let mut out = Vec::new();
            clap_complete::generate(*shell, &mut Cli::command(), "flexarm", &mut out);
            return print(&out);
        }
        Command::Man => {
            let mut out = Vec::new();
            if let Err(e) = clap_mangen::Man::new(Cli::command()).render(&mut out) {
                report(&e);
                return ExitCode::from(1);
            }
            return print(&out);
        }
        Command::Help { command } => return help(command.as_deref()),
    };
    match result {
        Ok(out) => print(out.as_bytes()),
        Err(e) => {
            report(&e);
            ExitCode::from(e.exit_code())
        }
    }
}

/// `flexarm help [COMMAND]`.
fn help(command: Option<&str>) -> ExitCode {
    let mut cli = Cli::command();
    let text = match command {
        None => cli.render_long_help(),
        Some(name) => match cli.find_subcommand_mut(name) {
            Some(sub) => sub.render_long_help(),
            None => {
                report(&CommandError::Usage(format!(
                    "no command {name:?}; `flexarm --help` lists them"
                )));
                return ExitCode::from(2);
            }
        },
    };
    print(text.to_string().as_bytes())
}

/// Writes to stdout; a reader that closed the pipe early (`| head`) ends
/// the run cleanly, as ripgrep does.
fn print(bytes: &[u8]) -> ExitCode {
    let mut out = std::io::stdout().lock();
    match out.write_all(bytes).and_then(|()| out.flush()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => ExitCode::SUCCESS,
        Err(e) => {
            report(&e);
            ExitCode::from(1)
        }
    }
}

/// `error: ` and the error's chain, each cause once.
fn report(e: &dyn std::error::Error) {
    let _ = writeln!(std::io::stderr().lock(), "error: {}", commands::error_chain(e));
}
