//! `flexarm optimize FILE [--require-gain G]`: shape optimization, then the
//! dynamics of the initial versus the optimized design.

use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use super::progress::bar;
use super::simulate::{Run, run};
use super::text::{TextTable, plain, si};
use super::{CommandError, Options, commit, prepare, stdout, write};
use crate::number::Num;
use crate::optimize::{
    IterationRecord, OnIteration, OptimizationOutcome, OptimizationSettings, OptimizeError,
    optimize as run_optimizer, pareto, status_name,
};
use crate::problem::{Problem, to_toml};
use crate::report::{
    Comparison, OptimizationSummary, OutputDir, Summary, history_table, pareto_figure, pareto_table,
    profile_table, response_figure, shape_figure,
};

pub fn optimize(path: &Path, opts: &Options, require_gain: Option<f64>) -> Result<String, CommandError> {
    let problem = Problem::load(path)?;
    if problem.optimization.is_none() {
        return Err(CommandError::Usage(format!(
            "{}: has no [optimization] section to run",
            path.display()
        )));
    }
    if let Some(g) = require_gain.filter(|g| !(g.is_finite() && *g > 0.0)) {
        return Err(CommandError::Usage(format!(
            "--require-gain must be a positive number, got {}",
            Num(g)
        )));
    }
    let staging = prepare(opts, &problem.name)?;
    let dir = staging.dir();
    let o = compute(&problem, !(opts.quiet || opts.json))?;
    let json = write_results(&dir, &o)?;
    let folder = commit(staging)?;
    super::warn(opts, "", &o.summary.warnings);
    if let Some(why) = o.outcome.failure() {
        return Err(CommandError::Gate(format!(
            "optimization failed: {why} (results in {})",
            folder.display()
        )));
    }
    let out = &o.outcome;
    if let Some(g) = require_gain.filter(|&g| out.gain() < g) {
        return Err(CommandError::Gate(format!(
            "gate failed: gain {} < required {} (f1 {} Hz → {} Hz)",
            plain(out.gain(), 6),
            Num(g),
            plain(out.initial_fundamental_hz, 6),
            plain(out.optimized_fundamental_hz, 6)
        )));
    }
    Ok(stdout(opts, json, || table(&o.summary, &folder)))
}

/// An optimization with the dynamics of the initial and the optimized
/// design, and the Pareto front when the file asks for one.
pub(crate) struct Optimized {
    pub summary: Summary,
    pub outcome: OptimizationOutcome,
    settings: OptimizationSettings,
    problem: Problem,
    optimized: Problem,
    initial: Run,
    /// The optimized design's run.
    pub final_: Run,
}

/// The command's error for an optimization that failed: a failed modal
/// analysis names the arm's implausible inputs, which likely explain it.
fn failed(problem: &Problem, e: OptimizeError) -> CommandError {
    match e {
        OptimizeError::Modal(source) => match problem.arm.implausible() {
            hints if hints.is_empty() => OptimizeError::Modal(source).into(),
            hints => CommandError::OptimizeImplausible {
                hints: hints.join("; "),
                source,
            },
        },
        e => e.into(),
    }
}

/// Runs `problem`'s `[optimization]` (it must have one); `verbose` shows
/// the iterations and progress bars.
pub(crate) fn compute(problem: &Problem, verbose: bool) -> Result<Optimized, CommandError> {
    let settings = problem
        .optimization
        .clone()
        .ok_or_else(|| CommandError::Usage(format!("{}: has no [optimization] section", problem.name)))?;
    let t0 = Instant::now();
    let on_iteration: Option<OnIteration> = verbose.then(|| {
        Arc::new(|r: &IterationRecord| {
            eprintln!(
                "iteration {:>3}: f1 = {} Hz, move limit {}, {}{}",
                r.iteration,
                r.frequencies_hz.first().map_or("-".to_string(), |f| plain(*f, 8)),
                plain(r.move_limit, 3),
                r.subproblem.map_or("start", status_name),
                if r.accepted { "" } else { ", rejected" }
            )
        }) as OnIteration
    });
    let out = run_optimizer(&problem.arm, &settings, on_iteration).map_err(|e| failed(problem, e))?;
    let t1 = Instant::now();
    let optimized = Problem {
        name: format!("{}-optimized", problem.name),
        description: format!("Optimized design of {} (flexarm optimize)", problem.name),
        arm: out.optimized_arm.clone(),
        optimization: None,
        pareto: None,
        sweep: None,
        study: None,
        ..problem.clone()
    };
    let steps = problem.simulation.steps() as u64;
    let progress = bar(steps, !verbose, "simulate initial");
    let initial = run("optimize", problem.clone(), None, &mut |d| {
        progress.set_position(d as u64)
    })?;
    progress.finish_and_clear();
    let progress = bar(steps, !verbose, "simulate optimized");
    let final_ = run("optimize", optimized.clone(), None, &mut |d| {
        progress.set_position(d as u64)
    })?;
    progress.finish_and_clear();
    let t2 = Instant::now();
    let (Some(a), Some(b)) = (
        initial.analyzed.summary.response.clone(),
        final_.analyzed.summary.response.clone(),
    ) else {
        return Err(CommandError::Usage(
            "the comparison runs recorded no response".into(),
        ));
    };
    let comparison = Comparison {
        initial: a,
        optimized: b,
    };
    let mut summary = Summary::new(
        "optimize",
        &problem.name,
        &optimized.arm,
        &final_.analyzed.basis,
        problem.mode_count,
    );
    summary.inputs = final_.analyzed.summary.inputs.clone();
    summary
        .timings_s
        .insert("optimize".into(), (t1 - t0).as_secs_f64());
    summary
        .timings_s
        .insert("simulate".into(), (t2 - t1).as_secs_f64());
    if out.hit_max_iterations {
        summary.warnings.push(format!(
            "stopped at max_iterations = {} before converging ({})",
            out.iterations, out.termination
        ));
    }
    summary.warnings.extend(out.start_note.clone());
    summary.warnings.extend(comparison_warnings(
        &initial.analyzed.summary.warnings,
        &final_.analyzed.summary.warnings,
    ));
    summary.optimization = Some(OptimizationSummary::new(&out, &settings, comparison));
    if let Some(levels) = &problem.pareto {
        // One optimization per mass level, each from its neighbour's optimum.
        let t3 = Instant::now();
        let front = pareto(&problem.arm, &settings, &levels.ratios()).map_err(|e| failed(problem, e))?;
        summary
            .timings_s
            .insert("pareto".into(), t3.elapsed().as_secs_f64());
        summary.pareto = Some(front);
    }
    Ok(Optimized {
        summary,
        outcome: out,
        settings,
        problem: problem.clone(),
        optimized,
        initial,
        final_,
    })
}

/// The warnings of the two comparison runs (`simulate`'s, for the initial
/// and the optimized design), each saying which design it is about; one
/// both runs gave once.
fn comparison_warnings(initial: &[String], optimized: &[String]) -> Vec<String> {
    let initial_only = initial.iter().map(|w| {
        if optimized.contains(w) {
            format!("both designs: {w}")
        } else {
            format!("initial design: {w}")
        }
    });
    let optimized_only = optimized
        .iter()
        .filter(|w| !initial.contains(w))
        .map(|w| format!("optimized design: {w}"));
    initial_only.chain(optimized_only).collect()
}

/// Writes an optimization's files; returns its summary's JSON.
pub(crate) fn write_results(dir: &OutputDir, o: &Optimized) -> Result<String, CommandError> {
    let (problem, out, settings) = (&o.problem, &o.outcome, &o.settings);
    write(dir, "history.csv", history_table(&out.history))?;
    write(dir, "profile.csv", profile_table(out))?;
    write(
        dir,
        "shape.svg",
        shape_figure(
            &problem.name,
            out,
            (settings.diameter_min_m, settings.diameter_max_m),
        )
        .to_svg(),
    )?;
    write(dir, "optimized.toml", to_toml(&o.optimized))?;
    let runs = [
        ("initial".to_string(), &o.initial.traces),
        ("optimized".to_string(), &o.final_.traces),
    ];
    write(
        dir,
        "compare.svg",
        response_figure(&format!("{}: initial vs optimized", problem.name), &runs).to_svg(),
    )?;
    if let Some(front) = &o.summary.pareto {
        write(dir, "pareto.csv", pareto_table(front))?;
        write(dir, "pareto.svg", pareto_figure(&problem.name, front).to_svg())?;
    }
    let json = o.summary.to_json();
    write(dir, "summary.json", &json)?;
    Ok(json)
}

/// The comparison table on stdout: value initial, optimized, change in %.
fn table(summary: &Summary, dir: &Path) -> String {
    let Some(o) = summary.optimization.as_ref() else {
        return String::new();
    };
    let (a, b) = (&o.comparison.initial, &o.comparison.optimized);
    let mut s = format!(
        "{}: optimized links {:?} in {} iterations ({})\n",
        summary.name, o.links, o.iterations, o.termination
    );
    let mut t = TextTable::new(&["quantity", "initial", "optimized", "change"]);
    let mut line = |name: String, x: f64, y: f64, unit: &str| {
        let change = if x.abs() > 0.0 {
            format!("{:+.2}%", 100.0 * (y - x) / x.abs())
        } else {
            "-".into()
        };
        let show = |v: f64| {
            if unit == "m" {
                si(v, "m", 4)
            } else {
                format!("{} {unit}", plain(v, 6))
            }
        };
        t.row(vec![name, show(x), show(y), change]);
    };
    line(
        "fundamental f1".into(),
        o.initial_fundamental_hz,
        o.optimized_fundamental_hz,
        "Hz",
    );
    for (k, (x, y)) in o.initial_mass_kg.iter().zip(&o.optimized_mass_kg).enumerate() {
        line(format!("mass of link {}", o.links[k]), *x, *y, "kg");
    }
    for k in 0..a.peak_theta_rad.len() {
        line(
            format!("peak |θ{}|", k + 1),
            a.peak_theta_rad[k].abs(),
            b.peak_theta_rad[k].abs(),
            "rad",
        );
    }
    for k in 0..a.residual.len() {
        let (ra, rb) = (&a.residual[k], &b.residual[k]);
        // None without a residual window (the run ends before the excitation).
        if let (Some(x), Some(y)) = (ra.peak_m, rb.peak_m) {
            line(format!("residual peak tip {}", k + 1), x, y, "m");
        }
        if let (Some(x), Some(y)) = (ra.rms_m, rb.rms_m) {
            line(format!("residual RMS tip {}", k + 1), x, y, "m");
        }
        if let (Some(x), Some(y)) = (a.residual[k].settling_time_s, b.residual[k].settling_time_s) {
            line(format!("settling time tip {}", k + 1), x, y, "s");
        }
    }
    s.push_str(&t.render());
    s.push_str(&format!(
        "  gain f1 optimized / initial = {}\nresults in {}\n",
        plain(o.gain, 7),
        dir.display()
    ));
    s
}
