//! `flexarm simulate FILE`: Newmark response to the joint torques.

use std::path::Path;
use std::time::Instant;

use super::progress::bar;
use super::{Analyzed, CommandError, Options, analyze, frequency_table, output_dir, stdout, write};
use crate::analysis::{Response, ResponseMetrics, simulate as integrate};
use crate::problem::Problem;
use crate::report::{OutputDir, modes_table, response_figure, response_table};

/// A problem analyzed and simulated; the summary holds the response block.
pub struct Run {
    pub analyzed: Analyzed,
    pub response: Response,
}

/// Modes, then the Newmark response; `progress(done, total)` per chunk of steps.
pub(crate) fn run(
    command: &str,
    problem: Problem,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Run, CommandError> {
    let mut a = analyze(command, problem, true)?;
    let sim = a.problem.simulation;
    let t0 = Instant::now();
    let response = integrate(&a.model, &a.basis, &a.problem.torques, &sim, progress);
    a.summary
        .timings_s
        .insert("simulate".into(), t0.elapsed().as_secs_f64());
    a.summary.response = Some(ResponseMetrics::of(&response));
    Ok(Run {
        analyzed: a,
        response,
    })
}

/// Writes `response.csv`, `response.svg`, `modes.csv` and `summary.json`;
/// returns the summary's JSON.
pub(crate) fn write_run(dir: &OutputDir, run: &Run) -> Result<String, CommandError> {
    let a = &run.analyzed;
    write(dir, "response.csv", response_table(&run.response))?;
    let title = format!("{}: response", a.problem.name);
    write(
        dir,
        "response.svg",
        response_figure(&title, &[(String::new(), &run.response)]).to_svg(),
    )?;
    write(dir, "modes.csv", modes_table(&a.basis, a.problem.mode_count))?;
    let json = a.summary.to_json();
    write(dir, "summary.json", &json)?;
    Ok(json)
}

pub fn simulate(path: &Path, opts: &Options) -> Result<String, CommandError> {
    let problem = Problem::load(path)?;
    let dir = output_dir(opts, &problem.name)?;
    let sim = problem.simulation;
    let progress = bar(sim.steps() as u64, opts.quiet || opts.json, "simulate");
    let r = run("simulate", problem, &mut |done, _| {
        progress.set_position(done as u64)
    })?;
    progress.finish_and_clear();
    let json = write_run(&dir, &r)?;
    Ok(stdout(opts, json, || text(&r, &dir)))
}

/// The frequency table, the angles and the residual vibration.
fn text(r: &Run, dir: &OutputDir) -> String {
    let sim = r.analyzed.problem.simulation;
    let a = &r.analyzed;
    let metrics = a.summary.response.as_ref().expect("run fills the response");
    let mut s = frequency_table(a);
    s.push_str(&format!(
        "  {} steps of {} s to t = {} s\n",
        sim.steps(),
        sim.time_step_s,
        sim.end_time_s
    ));
    s.push_str("  actuator  final_theta_rad  peak_theta_rad\n");
    for (k, (f, p)) in metrics
        .final_theta_rad
        .iter()
        .zip(&metrics.peak_theta_rad)
        .enumerate()
    {
        s.push_str(&format!("  {:>8}  {:>15.6e}  {:>14.6e}\n", k + 1, f, p));
    }
    s.push_str(&format!(
        "  residual after t = {} s:\n  tip   peak_m        rms_m         dominant_hz\n",
        metrics.excitation_end_s
    ));
    for (k, r) in metrics.residual.iter().enumerate() {
        let f = r.dominant_hz.map_or("-".to_string(), |f| format!("{f:.4}"));
        s.push_str(&format!(
            "  {:>3}   {:<12.6e}  {:<12.6e}  {f}\n",
            k + 1,
            r.peak_m,
            r.rms_m
        ));
    }
    s.push_str(&format!("results in {}\n", dir.path().display()));
    s
}
