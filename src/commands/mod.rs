//! One function per subcommand (SPEC §4). Each loads and validates its
//! problem before it writes anything, runs the pipeline, writes the
//! results folder and returns what goes to stdout.

mod check;
mod modes;
mod optimize;
mod progress;
mod simulate;
mod sweep;

use std::path::{Path, PathBuf};
use std::time::Instant;

pub use check::check;
pub use modes::modes;
pub use optimize::optimize;
pub use simulate::Run;
pub use simulate::simulate;
pub use sweep::{run_variants, sweep};

use crate::analysis::{ModalBasis, ModalError};
use crate::model::Model;
use crate::problem::{Problem, ProblemError};
use crate::report::{OutputDir, Summary};

/// Flags shared by the commands.
#[derive(Debug, Clone, Default)]
pub struct Options {
    /// Results folder; default `results/<name>/`.
    pub out: Option<PathBuf>,
    /// Print `summary.json` to stdout and nothing else.
    pub json: bool,
    /// No table on stdout, no progress bar.
    pub quiet: bool,
}

/// Why a command failed; each kind has its exit code (SPEC §4).
#[derive(Debug, thiserror::Error)]
pub enum CommandError {
    #[error(transparent)]
    Problem(#[from] ProblemError),
    #[error("modal analysis failed: {0}")]
    Modal(#[from] ModalError),
    #[error("cannot write results to {}: {source}", path.display())]
    Output {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("optimization failed: {0}")]
    Optimize(#[from] crate::optimize::OptimizeError),
    /// The command cannot run on this input (e.g. no `[optimization]`).
    #[error("{0}")]
    Usage(String),
    /// The study ran but a requirement (a gate) failed.
    #[error("{0}")]
    Gate(String),
}

impl CommandError {
    /// 2 for bad input, 1 for a failed requirement or solver.
    pub fn exit_code(&self) -> i32 {
        match self {
            Self::Problem(_) | Self::Usage(_) => 2,
            Self::Modal(_) | Self::Optimize(_) | Self::Output { .. } | Self::Gate(_) => 1,
        }
    }
}

/// A problem assembled and solved for its modes, with stage timings.
pub struct Analyzed {
    pub problem: Problem,
    pub model: Model,
    pub basis: ModalBasis,
    pub summary: Summary,
}

/// Assembles and solves `problem` for its modes; with `dynamics`, the basis
/// a simulation wants ([`ModalBasis::for_dynamics`]).
pub(crate) fn analyze(command: &str, problem: Problem, dynamics: bool) -> Result<Analyzed, CommandError> {
    let t0 = Instant::now();
    let model = Model::new(problem.arm.clone());
    let t1 = Instant::now();
    let basis = if dynamics {
        ModalBasis::for_dynamics(&model, problem.mode_count)?
    } else {
        ModalBasis::solve(&model, problem.mode_count)?
    };
    let t2 = Instant::now();
    let mut summary = Summary::new(command, &problem.name, &problem.arm, &basis, problem.mode_count);
    summary
        .timings_s
        .insert("assemble".into(), (t1 - t0).as_secs_f64());
    summary.timings_s.insert("modes".into(), (t2 - t1).as_secs_f64());
    Ok(Analyzed {
        problem,
        model,
        basis,
        summary,
    })
}

pub(crate) fn output_dir(opts: &Options, name: &str) -> Result<OutputDir, CommandError> {
    let path = opts
        .out
        .clone()
        .unwrap_or_else(|| Path::new("results").join(name));
    OutputDir::create(&path).map_err(|source| CommandError::Output { path, source })
}

/// Writes one file of the results, mapping the error to its path.
pub(crate) fn write(dir: &OutputDir, name: &str, contents: impl AsRef<[u8]>) -> Result<(), CommandError> {
    dir.write(name, contents).map_err(|source| CommandError::Output {
        path: dir.path().join(name),
        source,
    })
}

/// What a command prints: the summary with `--json`, nothing with
/// `--quiet`, else its text.
pub(crate) fn stdout(opts: &Options, json: String, text: impl FnOnce() -> String) -> String {
    if opts.json {
        json
    } else if opts.quiet {
        String::new()
    } else {
        text()
    }
}

/// The frequency table printed by `modes` and `simulate`.
pub(crate) fn frequency_table(a: &Analyzed) -> String {
    let p = &a.problem;
    let mut s = format!(
        "{}: {} link{}, {} DOFs, link mass {:.6} kg\n  mode       freq_hz    omega_rad_s\n",
        p.name,
        p.arm.links.len(),
        if p.arm.links.len() == 1 { "" } else { "s" },
        a.model.len(),
        p.arm.total_link_mass_kg()
    );
    for (i, (f, w)) in a
        .summary
        .frequencies_hz
        .iter()
        .zip(&a.summary.omega_rad_s)
        .enumerate()
    {
        s.push_str(&format!("  {:>4}  {:>12.6}  {:>13.6}\n", i + 1, f, w));
    }
    s
}
