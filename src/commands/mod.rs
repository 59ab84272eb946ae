//! One function per subcommand (docs/commands.md). Each loads and validates its
//! problem before it writes anything, runs the pipeline, writes the
//! results folder and returns what goes to stdout.

mod check;
mod journal;
mod merge;
mod modes;
mod optimize;
mod progress;
mod shard;
mod simulate;
mod statics;
mod study;
mod sweep;
mod text;

use std::path::{Path, PathBuf};
use std::time::Instant;

pub use check::check;
pub use merge::merge;
pub use modes::modes;
pub use optimize::optimize;
pub use shard::Shard;
pub use simulate::{Run, simulate};
pub use statics::statics;
pub use study::{StudyFlags, study, study_variant};
pub use sweep::{run_variants, sweep};

use crate::number::Num;

/// `flexarm schema`: the JSON Schema of the problem file.
pub fn schema() -> String {
    crate::problem::json_schema()
}

use crate::analysis::{
    ModalBasis, ModalError, PROJECTED_MIN_MODES, PROJECTED_MODES_PER_MODE, ResponseMetrics, SimulationError,
    damped_modes, is_damped, weight_stiffness, weight_warnings,
};
use crate::model::Model;
use crate::problem::{Problem, ProblemError};
use crate::report::{Inputs, OutputDir, OutputError, Staging, Summary};
use text::TextTable;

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

/// Why a command failed; each kind has its exit code (docs/commands.md).
#[derive(Debug, thiserror::Error)]
pub enum CommandError {
    #[error(transparent)]
    Problem(#[from] ProblemError),
    #[error("modal analysis failed")]
    Modal(#[from] ModalError),
    /// Modal analysis failed on an arm with implausible inputs, which
    /// likely explain it (a unit slip that makes one link 1e19 times
    /// stiffer than the next is beyond double precision).
    #[error("modal analysis failed, perhaps because {hints}")]
    ModalImplausible {
        hints: String,
        #[source]
        source: ModalError,
    },
    #[error("simulation failed")]
    Simulation(#[from] SimulationError),
    #[error("invalid arm")]
    Arm(#[from] crate::model::ArmError),
    #[error("static analysis failed")]
    Static(#[from] crate::analysis::StaticError),
    /// The results folder cannot be used; found before any computation.
    #[error(transparent)]
    OutputUnusable(#[from] OutputError),
    #[error("cannot write results to {}", path.display())]
    Output {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("optimization failed")]
    Optimize(#[from] crate::optimize::OptimizeError),
    /// An optimization's modal analysis failed on an arm with implausible
    /// inputs (as [`Self::ModalImplausible`]).
    #[error("optimization failed: modal analysis failed, perhaps because {hints}")]
    OptimizeImplausible {
        hints: String,
        #[source]
        source: ModalError,
    },
    /// The command cannot run on this input (e.g. no `[optimization]`).
    #[error("{0}")]
    Usage(String),
    /// The study ran but a requirement (a gate) failed.
    #[error("{0}")]
    Gate(String),
    /// A study ran, and some of its variants failed (their rows say why).
    #[error("{0}")]
    Variants(String),
    /// A study stopped after some variants finished (the disk is full):
    /// their rows are kept in its folder for `--resume`.
    #[error(
        "{}; the variants that finished are kept in {}: run the study again with --resume to go on",
        error_chain(error.as_ref()),
        dir.display()
    )]
    Stopped { dir: PathBuf, error: Box<CommandError> },
}

impl CommandError {
    /// 2 for bad input or usage, 1 for a failed requirement or solver.
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Problem(_) | Self::Arm(_) | Self::Usage(_) | Self::OutputUnusable(_) => 2,
            Self::Modal(_)
            | Self::ModalImplausible { .. }
            | Self::Static(_)
            | Self::Simulation(_)
            | Self::Optimize(_)
            | Self::OptimizeImplausible { .. }
            | Self::Output { .. }
            | Self::Gate(_)
            | Self::Variants(_) => 1,
            Self::Stopped { error, .. } => error.exit_code(),
        }
    }
}

/// An error and its causes on one line, each cause once.
pub fn error_chain(e: &dyn std::error::Error) -> String {
    let mut text = e.to_string();
    let mut source = e.source();
    while let Some(s) = source {
        text.push_str(&format!(": {s}"));
        source = s.source();
    }
    text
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
    let model = Model::try_new(problem.arm.clone())?;
    let t1 = Instant::now();
    let solved = if dynamics {
        ModalBasis::for_dynamics(&model, problem.mode_count)
    } else {
        ModalBasis::solve(&model, problem.mode_count)
    };
    let basis = solved.map_err(|source| match problem.arm.implausible() {
        hints if hints.is_empty() => CommandError::Modal(source),
        hints => CommandError::ModalImplausible {
            hints: hints.join("; "),
            source,
        },
    })?;
    // The damped modes, or why there are none: they only add to the report,
    // so a failure to resolve them is a warning.
    let rayleigh = &problem.simulation.rayleigh;
    let damped = if is_damped(&model, rayleigh) {
        Some(match damped_modes(&model, rayleigh, problem.mode_count) {
            Ok(Some(modes)) => Ok(modes),
            Ok(None) => Err(format!(
                "the damping ratios did not converge on projections of up to {} undamped modes; none are reported",
                (PROJECTED_MODES_PER_MODE * problem.mode_count).max(PROJECTED_MIN_MODES)
            )),
            Err(e @ ModalError::NotConverged { .. }) => {
                Err(format!("the damping ratios are not reported: {e}"))
            }
            Err(e) => return Err(e.into()),
        })
    } else {
        None
    };
    let t2 = Instant::now();
    let mut summary = Summary::new(command, &problem.name, &problem.arm, &basis, problem.mode_count);
    match damped {
        Some(Ok(modes)) => summary.set_damped(&modes),
        Some(Err(warning)) => summary.warnings.push(warning),
        None => {}
    }
    summary.warnings.extend(problem.arm.implausible());
    if let Some(w) = weight_stiffness(&model, &basis, problem.gravity_m_s2) {
        summary.warnings.extend(weight_warnings(w));
    }
    summary.inputs = Some(Inputs::new(
        &problem.arm,
        &problem.torques,
        &problem.simulation,
        problem.mode_count,
    ));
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

/// The staging folder of a run's results (`--out` or `results/<name>/`),
/// prepared before the computation so an unusable target is found first.
pub(crate) fn prepare(opts: &Options, name: &str) -> Result<Staging, CommandError> {
    let path = opts
        .out
        .clone()
        .unwrap_or_else(|| Path::new("results").join(name));
    Ok(Staging::new(&path)?)
}

/// Moves the staged results into place; returns their folder.
pub(crate) fn commit(staging: Staging) -> Result<PathBuf, CommandError> {
    let path = staging.target().to_path_buf();
    staging
        .commit()
        .map_err(|source| CommandError::Output { path, source })
}

/// Writes one file of the results, mapping the error to its path.
pub(crate) fn write(dir: &OutputDir, name: &str, contents: impl AsRef<[u8]>) -> Result<(), CommandError> {
    dir.write(name, contents).map_err(|source| CommandError::Output {
        path: dir.shown(name),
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

/// Prints a run's warnings to stderr (not with `--quiet`), each after
/// `context` (e.g. a sweep's run folder).
pub(crate) fn warn(opts: &Options, context: &str, warnings: &[String]) {
    if opts.quiet {
        return;
    }
    for w in warnings {
        eprintln!("warning: {context}{w}");
    }
}

/// The frequency table printed by `modes` and `simulate`.
pub(crate) fn frequency_table(a: &Analyzed) -> String {
    let p = &a.problem;
    let mut s = format!(
        "{}: {} link{}, {} DOFs, link mass {} kg\n",
        p.name,
        p.arm.links.len(),
        if p.arm.links.len() == 1 { "" } else { "s" },
        a.model.len(),
        text::plain(p.arm.total_link_mass_kg(), 6)
    );
    let mut t = TextTable::new(&["mode", "freq_hz", "omega_rad_s"]);
    for (i, (f, w)) in a
        .summary
        .frequencies_hz
        .iter()
        .zip(&a.summary.omega_rad_s)
        .enumerate()
    {
        t.row(vec![(i + 1).to_string(), text::plain(*f, 8), text::plain(*w, 8)]);
    }
    s.push_str(&t.render());
    // The damped modes in a table of their own: overdamped modes have
    // none, and a servo damper moves the modes, so the i-th damped mode
    // need not be the i-th undamped one.
    let summary = &a.summary;
    if let (Some(zeta), Some(natural), Some(damped)) = (
        &summary.damping_ratios,
        &summary.damped_natural_hz,
        &summary.damped_frequencies_hz,
    ) {
        if zeta.is_empty() {
            s.push_str("  damped modes: none oscillates (overdamped)\n");
        } else {
            let mut t = TextTable::new(&["damped_mode", "natural_hz", "damped_hz", "damping_ratio"]);
            for (i, ((z, n), d)) in zeta.iter().zip(natural).zip(damped).enumerate() {
                t.row(vec![
                    (i + 1).to_string(),
                    text::plain(*n, 8),
                    text::plain(*d, 8),
                    text::plain(*z, 4),
                ]);
            }
            s.push_str(&t.render());
        }
    }
    s
}

/// The angles and the residual vibration of a response block.
pub(crate) fn metrics_table(m: &ResponseMetrics) -> String {
    let mut t = TextTable::new(&["actuator", "final_theta_rad", "peak_theta_rad"]);
    for (k, (f, p)) in m.final_theta_rad.iter().zip(&m.peak_theta_rad).enumerate() {
        t.row(vec![(k + 1).to_string(), text::plain(*f, 6), text::plain(*p, 6)]);
    }
    let mut s = t.render();
    if m.residual.iter().all(|r| r.peak_m.is_none()) {
        s.push_str(&format!(
            "  no residual vibration: the run ends before the excitation does (t = {} s)\n",
            Num(m.excitation_end_s)
        ));
        return s + &tracking_table(m);
    }
    s.push_str(&format!("  residual after t = {} s:\n", Num(m.excitation_end_s)));
    let mut t = TextTable::new(&["tip", "peak", "rms", "dominant", "settling"]);
    let length = |x: Option<f64>| x.map_or("-".to_string(), |x| text::si(x, "m", 4));
    for (k, r) in m.residual.iter().enumerate() {
        t.row(vec![
            (k + 1).to_string(),
            length(r.peak_m),
            length(r.rms_m),
            r.dominant_hz
                .map_or("-".to_string(), |f| format!("{} Hz", text::plain(f, 6))),
            r.settling_time_s
                .map_or("not settled".to_string(), |t| format!("{} s", text::plain(t, 4))),
        ]);
    }
    s.push_str(&t.render());
    s + &tracking_table(m)
}

/// The servos' tracking errors of a response block (empty without moves).
fn tracking_table(m: &ResponseMetrics) -> String {
    if !m.tracking_error_rad.iter().any(Option::is_some) {
        return String::new();
    }
    let mut t = TextTable::new(&["servo", "max_tracking_error_rad", "final_tracking_error_rad"]);
    for (k, e) in m.tracking_error_rad.iter().enumerate() {
        if let Some(e) = e {
            t.row(vec![
                (k + 1).to_string(),
                text::plain(e.max_rad, 4),
                text::plain(e.final_rad, 4),
            ]);
        }
    }
    t.render()
}
