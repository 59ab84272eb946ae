//! `flexarm simulate FILE`: Newmark response to the joint torques.

use std::path::Path;
use std::time::Instant;

use super::progress::bar;
use super::{Analyzed, CommandError, Options, analyze, commit, frequency_table, prepare, stdout, write};
use crate::analysis::{
    Equations, Loads, MetricsRecorder, PreparedSpectrum, Simulation, SimulationError, deflection_warnings,
    integrate, linear_range_warnings, resolution_warnings, settled_tips_m,
};
use crate::model::{Model, stress_rows};
use crate::number::Num;
use crate::problem::Problem;
use crate::report::{BackgroundCsv, OutputDir, ResponseCsv, ResponseTraces, modes_table, response_figure};

/// Steps between two calls of the progress callback.
const PROGRESS_EVERY: usize = 1000;

/// A problem analyzed and simulated; the summary holds the response block.
pub struct Run {
    pub analyzed: Analyzed,
    /// The envelopes the response figure is drawn from.
    pub traces: ResponseTraces,
    /// `response.svg`, when drawn while the spectra were computed.
    figure: Option<String>,
}

/// Modes, then the Newmark response, streamed: `response.csv` into `dir`
/// when given, the metrics and the figure's envelopes in memory (bounded).
/// `progress(done)` is called every [`PROGRESS_EVERY`] steps.
pub(crate) fn run(
    command: &str,
    problem: Problem,
    dir: Option<&OutputDir>,
    progress: &mut dyn FnMut(usize),
) -> Result<Run, CommandError> {
    let mut a = analyze(command, problem, true)?;
    let sim = a.problem.simulation;
    let links = a.problem.arm.links.len();
    let end_s = a.problem.excitation_end_s();
    let tracked: Vec<bool> = (0..links)
        .map(|k| a.problem.actuation.move_of(k).is_some())
        .collect();
    let loads = Loads::new(&a.model, &a.problem.torques, &a.problem.actuation)
        .with_gravity(&a.model, a.problem.gravity_m_s2);
    let yield_pa = a.problem.arm.links.iter().map(|l| l.yield_strength_pa).collect();
    let mut metrics = MetricsRecorder::new(links, end_s, sim.time_step_s, a.problem.settle_band_m, &tracked)
        .with_stress(stress_rows(&a.model).0, yield_pa);
    // Under gravity the run starts in the static equilibrium, and the
    // residual vibration is about the one it settles to: the linear
    // model's, whose weight is the same at every angle; the nonlinear
    // model's after the excitation ([`nonlinear_settled_tips`]), or, when
    // there is none, its start (the first sample's tips).
    let nonlinear = sim.model == Equations::Nonlinear;
    let settled = if nonlinear {
        nonlinear_settled_tips(&a.model, &loads, &sim, end_s, &mut a.summary.warnings)
    } else {
        loads
            .equilibrium()
            .map(|q0| (0..links).map(|k| q0[a.model.dofs.tip_deflection(k)]).collect())
    };
    let about_start = nonlinear && a.problem.gravity_m_s2 > 0.0 && settled.is_none();
    if let Some(tips) = settled {
        metrics = metrics.about(tips);
    }
    let mut traces = ResponseTraces::new(links, sim.end_time_s, end_s, &tracked);
    let csv_path = dir.map(|d| d.shown("response.csv"));
    let output = |source| CommandError::Output {
        path: csv_path.clone().unwrap_or_default(),
        source,
    };
    let csv = match dir {
        Some(d) => Some(
            d.create("response.csv")
                .and_then(|f| ResponseCsv::new(f, links, &tracked, nonlinear))
                .map_err(output)?,
        ),
        None => None,
    };
    let t0 = Instant::now();
    // response.csv is formatted and written on a second thread while this
    // one integrates, then computes the spectra while that one finishes.
    let (response, figure) = std::thread::scope(|scope| {
        // The tips' spectra are planned beside the integration (unless an
        // earlier run on this thread, of a sweep or study, planned them).
        let residual = metrics.residual_samples(sim.steps());
        metrics.reserve_residual(residual);
        let spectra =
            PreparedSpectrum::wanted(residual).then(|| scope.spawn(move || PreparedSpectrum::new(residual)));
        let mut csv = csv.map(|c| BackgroundCsv::spawn(c, links, scope));
        let integrated = integrate(&a.model, &a.basis, &loads, &sim, &mut |s| {
            if let Some(csv) = csv.as_mut() {
                csv.push(s).map_err(SimulationError::Sink)?;
            }
            if s.step == 0 && about_start {
                metrics.set_equilibrium(s.tip_m.to_vec());
            }
            metrics.push(s);
            traces.push(s);
            if s.step % PROGRESS_EVERY == 0 {
                progress(s.step);
            }
            Ok(())
        });
        // The last rows are written while the spectra are computed.
        let ended = csv.as_mut().map(BackgroundCsv::end).transpose();
        // The figure needs only the envelopes: it is drawn beside the spectra.
        let figure =
            (dir.is_some() && integrated.is_ok()).then(|| scope.spawn(|| figure_svg(&a.problem, &traces)));
        if let Some(Ok(prepared)) = spectra.map(|s| s.join()) {
            prepared.adopt();
        }
        let response = integrated.is_ok().then(|| metrics.finish());
        let written = ended.and_then(|_| csv.map(BackgroundCsv::finish).transpose());
        let figure = figure.and_then(|f| f.join().ok());
        match (integrated, written) {
            (Err(SimulationError::Sink(source)), _) | (Ok(()), Err(source)) => Err(output(source)),
            (Err(e), _) => Err(e.into()),
            (Ok(()), Ok(_)) => Ok((response, figure)),
        }
    })?;
    a.summary
        .timings_s
        .insert("simulate".into(), t0.elapsed().as_secs_f64());
    if let Some(metrics) = &response {
        let f1 = a.basis.frequencies_hz().first().copied();
        if !nonlinear {
            a.summary.warnings.extend(linear_range_warnings(metrics, f1));
        }
        let lengths = a.problem.arm.lengths_m();
        a.summary
            .warnings
            .extend(deflection_warnings(&metrics.peak_tip_m, &lengths));
        a.summary
            .warnings
            .extend(resolution_warnings(metrics, sim.time_step_s));
    }
    a.summary.response = response;
    Ok(Run {
        analyzed: a,
        traces,
        figure,
    })
}

/// The nonlinear model's tips under gravity at rest after the excitation:
/// the static equilibrium at the inputs of the run's end (a move changes
/// how the weight bends the links; at the excitation's end a trapezoidal
/// move's θ̈_ref is still the mean of its last corner's sides). `None`
/// without gravity, with a free actuator, for a run that ends within its
/// excitation, or when none is found (with a warning).
fn nonlinear_settled_tips(
    model: &Model,
    loads: &Loads<'_>,
    sim: &Simulation,
    end_s: f64,
    warnings: &mut Vec<String>,
) -> Option<Vec<f64>> {
    if end_s >= sim.end_time_s {
        return None;
    }
    settled_tips_m(model, loads, sim, sim.end_time_s).unwrap_or_else(|_| {
        warnings.push(format!(
            "no static equilibrium under gravity was found at the inputs after t = {} s (the moves' final angles, the torques ended): the residual vibration and settling are measured about the start's",
            Num(end_s)
        ));
        None
    })
}

/// Writes `response.svg`, `modes.csv` and `summary.json` (`response.csv`
/// was streamed by [`run`]); returns the summary's JSON.
pub(crate) fn write_run(dir: &OutputDir, run: &Run) -> Result<String, CommandError> {
    let a = &run.analyzed;
    match &run.figure {
        Some(svg) => write(dir, "response.svg", svg)?,
        None => write(dir, "response.svg", figure_svg(&a.problem, &run.traces))?,
    }
    write(dir, "modes.csv", modes_table(&a.basis, a.problem.mode_count))?;
    let json = a.summary.to_json();
    write(dir, "summary.json", &json)?;
    Ok(json)
}

/// `response.svg` of one run.
fn figure_svg(problem: &Problem, traces: &ResponseTraces) -> String {
    let title = format!("{}: response", problem.name);
    response_figure(&title, &[(String::new(), traces)]).to_svg()
}

pub fn simulate(path: &Path, opts: &Options) -> Result<String, CommandError> {
    let problem = Problem::load(path)?;
    let staging = prepare(opts, &problem.name)?;
    let dir = staging.dir();
    let progress = bar(
        problem.simulation.steps() as u64,
        opts.quiet || opts.json,
        "simulate",
    );
    let r = run("simulate", problem, Some(&dir), &mut |done| {
        progress.set_position(done as u64)
    })?;
    progress.finish_and_clear();
    let json = write_run(&dir, &r)?;
    let folder = commit(staging)?;
    super::warn(opts, "", &r.analyzed.summary.warnings);
    Ok(stdout(opts, json, || text(&r, &folder)))
}

/// The frequency table, the angles and the residual vibration.
fn text(r: &Run, folder: &Path) -> String {
    let sim = r.analyzed.problem.simulation;
    let a = &r.analyzed;
    let mut s = frequency_table(a);
    s.push_str(&format!(
        "  {} steps of {} s to t = {} s\n",
        sim.steps(),
        Num(sim.time_step_s),
        Num(sim.end_time_s)
    ));
    if let Some(metrics) = a.summary.response.as_ref() {
        s.push_str(&super::metrics_table(metrics));
    }
    s.push_str(&format!("results in {}\n", folder.display()));
    s
}
