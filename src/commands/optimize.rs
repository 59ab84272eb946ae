//! `flexarm optimize FILE [--require-gain G]`: shape optimization, then the
//! dynamics of the initial versus the optimized design.

use std::path::Path;
use std::time::Instant;

use super::progress::bar;
use super::{CommandError, Options, output_dir, stdout, write};
use crate::analysis::{ModalBasis, Response, ResponseMetrics, simulate};
use crate::model::{Arm, Model};
use crate::optimize::optimize as run_optimizer;
use crate::problem::{Problem, to_toml};
use crate::report::{Comparison, OptimizationSummary, Summary, history_table, response_figure, shape_figure};

pub fn optimize(path: &Path, opts: &Options, require_gain: Option<f64>) -> Result<String, CommandError> {
    let problem = Problem::load(path)?;
    let Some(settings) = problem.optimization.clone() else {
        return Err(CommandError::Usage(format!(
            "{}: has no [optimization] section to run",
            path.display()
        )));
    };
    if let Some(g) = require_gain.filter(|g| !(g.is_finite() && *g > 0.0)) {
        return Err(CommandError::Usage(format!(
            "--require-gain must be a positive number, got {g}"
        )));
    }
    let dir = output_dir(opts, &problem.name)?;
    let t0 = Instant::now();
    let out = run_optimizer(&problem.arm, &settings, !(opts.quiet || opts.json))?;
    let t1 = Instant::now();
    let optimized = Problem {
        name: format!("{}-optimized", problem.name),
        description: format!("Optimized design of {} (flexarm optimize)", problem.name),
        arm: out.optimized_arm.clone(),
        optimization: None,
        sweep: None,
        ..problem.clone()
    };
    let (model, basis) = modes_of(&optimized.arm, problem.mode_count)?;
    let (initial_model, initial_basis) = modes_of(&problem.arm, problem.mode_count)?;
    let initial = respond(&problem, &initial_model, &initial_basis, opts, "simulate initial")?;
    let final_ = respond(&problem, &model, &basis, opts, "simulate optimized")?;
    let t2 = Instant::now();
    let comparison = Comparison {
        initial: ResponseMetrics::of(&initial),
        optimized: ResponseMetrics::of(&final_),
    };
    let mut summary = Summary::new(
        "optimize",
        &problem.name,
        &optimized.arm,
        &basis,
        problem.mode_count,
    );
    summary
        .timings_s
        .insert("optimize".into(), (t1 - t0).as_secs_f64());
    summary
        .timings_s
        .insert("simulate".into(), (t2 - t1).as_secs_f64());
    summary.optimization = Some(OptimizationSummary::new(&out, comparison));
    write(&dir, "history.csv", history_table(&out.history))?;
    write(&dir, "shape.svg", shape_figure(&problem.name, &out).to_svg())?;
    write(&dir, "optimized.toml", to_toml(&optimized))?;
    let runs = [
        ("initial".to_string(), &initial),
        ("optimized".to_string(), &final_),
    ];
    write(
        &dir,
        "compare.svg",
        response_figure(&format!("{}: initial vs optimized", problem.name), &runs).to_svg(),
    )?;
    let json = summary.to_json();
    write(&dir, "summary.json", &json)?;
    if out.hit_max_iterations && !opts.quiet {
        eprintln!(
            "warning: stopped at max_iterations = {} before converging ({})",
            out.iterations, out.termination
        );
    }
    if let Some(note) = out.start_note.as_ref().filter(|_| !opts.quiet) {
        eprintln!("warning: {note}");
    }
    if let Some(g) = require_gain.filter(|&g| out.gain() < g) {
        return Err(CommandError::Gate(format!(
            "gate failed: gain {:.6} < required {g} (f1 {:.6} Hz → {:.6} Hz)",
            out.gain(),
            out.initial_fundamental_hz,
            out.optimized_fundamental_hz
        )));
    }
    Ok(stdout(opts, json, || table(&summary, dir.path())))
}

/// The model of `arm` and the basis a simulation wants.
fn modes_of(arm: &Arm, count: usize) -> Result<(Model, ModalBasis), CommandError> {
    let model = Model::new(arm.clone());
    let basis = ModalBasis::for_dynamics(&model, count)?;
    Ok((model, basis))
}

/// The problem's torques and simulation applied to a design's model.
fn respond(
    problem: &Problem,
    model: &Model,
    basis: &ModalBasis,
    opts: &Options,
    what: &str,
) -> Result<Response, CommandError> {
    let sim = problem.simulation;
    let progress = bar(sim.steps() as u64, opts.quiet || opts.json, what);
    let r = simulate(model, basis, &problem.torques, &sim, &mut |done, _| {
        progress.set_position(done as u64)
    });
    progress.finish_and_clear();
    Ok(r)
}

/// The comparison table on stdout: value initial, optimized, change in %.
fn table(summary: &Summary, dir: &Path) -> String {
    let o = summary
        .optimization
        .as_ref()
        .expect("optimize fills the optimization block");
    let (a, b) = (&o.comparison.initial, &o.comparison.optimized);
    let mut s = format!(
        "{}: optimized links {:?} in {} iterations ({})\n",
        summary.name, o.links, o.iterations, o.termination
    );
    s.push_str(&format!(
        "  {:<28} {:>14} {:>14} {:>9}\n",
        "quantity", "initial", "optimized", "change"
    ));
    let mut line = |name: String, x: f64, y: f64| {
        let change = if x.abs() > 0.0 {
            format!("{:+.2}%", 100.0 * (y - x) / x.abs())
        } else {
            "-".into()
        };
        s.push_str(&format!("  {name:<28} {x:>14.6e} {y:>14.6e} {change:>9}\n"));
    };
    line(
        "fundamental f1 (Hz)".into(),
        o.initial_fundamental_hz,
        o.optimized_fundamental_hz,
    );
    for (k, (x, y)) in o.initial_mass_kg.iter().zip(&o.optimized_mass_kg).enumerate() {
        line(format!("mass of link {} (kg)", o.links[k]), *x, *y);
    }
    for k in 0..a.peak_theta_rad.len() {
        line(
            format!("peak |θ{}| (rad)", k + 1),
            a.peak_theta_rad[k].abs(),
            b.peak_theta_rad[k].abs(),
        );
    }
    for k in 0..a.residual.len() {
        line(
            format!("residual peak tip {} (m)", k + 1),
            a.residual[k].peak_m,
            b.residual[k].peak_m,
        );
        line(
            format!("residual RMS tip {} (m)", k + 1),
            a.residual[k].rms_m,
            b.residual[k].rms_m,
        );
    }
    s.push_str(&format!(
        "  gain f1 optimized / initial = {:.6}\nresults in {}\n",
        o.gain,
        dir.display()
    ));
    s
}
