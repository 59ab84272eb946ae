//! `flexarm sweep FILE`: one run (modes + simulation, or an optimization
//! and the optimized design's simulation) per swept value, in parallel;
//! each run's results in a subfolder, `sweep.csv`, overlays.

use std::path::Path;
use std::time::Instant;

use rayon::prelude::*;
use serde::Serialize;

use super::optimize::{Optimized, compute, write_results};
use super::progress::bar;
use super::simulate::{Run, run, write_run};
use super::{CommandError, Options, commit, prepare, stdout, write};
use crate::analysis::ResponseMetrics;
use crate::number::Num;
use crate::problem::{Problem, SweepRun, SweepValue, sweep_folder};
use crate::report::{
    OutputDir, ResponseTraces, Summary, SweepRow, SweptOptimization, metrics_figure, response_figure,
    sweep_table, unit_of,
};

/// Runs every variant in parallel (rayon's pool), in order of the values;
/// variant i streams its `response.csv` into `dirs[i]` when given.
pub fn run_variants(
    variants: &[Problem],
    dirs: Option<&[OutputDir]>,
    on_done: &(dyn Fn() + Sync),
) -> Result<Vec<Run>, CommandError> {
    variants
        .par_iter()
        .enumerate()
        .map(|(i, v)| {
            let r = run("sweep", v.clone(), dirs.map(|d| &d[i]), &mut |_| {});
            on_done();
            r
        })
        .collect()
}

/// `summary.json` of a sweep.
#[derive(Serialize)]
struct SweepSummary<'a> {
    schema_version: u32,
    name: &'a str,
    tool_version: &'static str,
    command: &'static str,
    parameter: &'a str,
    runs: Vec<RunSummary<'a>>,
    timings_s: std::collections::BTreeMap<String, f64>,
}

#[derive(Serialize)]
struct RunSummary<'a> {
    /// The swept value with its type: a number or a string.
    value: &'a SweepValue,
    folder: String,
    frequencies_hz: &'a [f64],
    /// The optimized design's for a sweep of optimizations.
    response: &'a ResponseMetrics,
    #[serde(skip_serializing_if = "Option::is_none")]
    optimization: Option<SweptOptimization>,
    /// The run's warnings (its own `summary.json`'s), when it has any.
    #[serde(skip_serializing_if = "<[String]>::is_empty")]
    warnings: &'a [String],
}

/// One finished run of a sweep.
enum Outcome {
    Simulated(Box<Run>),
    Optimized(Box<Optimized>),
}

impl Outcome {
    fn summary(&self) -> &Summary {
        match self {
            Self::Simulated(r) => &r.analyzed.summary,
            Self::Optimized(o) => &o.summary,
        }
    }

    /// The response the row and the overlay show: the optimized design's
    /// for an optimization.
    fn response(&self) -> (Option<&ResponseMetrics>, &ResponseTraces) {
        match self {
            Self::Simulated(r) => (r.analyzed.summary.response.as_ref(), &r.traces),
            Self::Optimized(o) => (
                o.summary.optimization.as_ref().map(|s| &s.comparison.optimized),
                &o.final_.traces,
            ),
        }
    }

    fn optimization(&self) -> Option<SweptOptimization> {
        match self {
            Self::Simulated(_) => None,
            Self::Optimized(o) => Some(SweptOptimization {
                initial_fundamental_hz: o.outcome.initial_fundamental_hz,
                optimized_fundamental_hz: o.outcome.optimized_fundamental_hz,
                gain: o.outcome.gain(),
            }),
        }
    }

    /// The run's own files in its folder (a simulation streamed its
    /// `response.csv` there already).
    fn write(&self, dir: &OutputDir) -> Result<(), CommandError> {
        match self {
            Self::Simulated(r) => write_run(dir, r).map(drop),
            Self::Optimized(o) => write_results(dir, o).map(drop),
        }
    }
}

pub fn sweep(path: &Path, opts: &Options) -> Result<String, CommandError> {
    let problem = Problem::load(path)?;
    let Some(sw) = problem.sweep.clone() else {
        return Err(CommandError::Usage(format!(
            "{}: has no [sweep] section to run",
            path.display()
        )));
    };
    let staging = prepare(opts, &problem.name)?;
    let dir = staging.dir();
    let names: Vec<String> = sw
        .values
        .iter()
        .enumerate()
        .map(|(i, v)| sweep_folder(i, v))
        .collect();
    let dirs = names
        .iter()
        .map(|name| {
            dir.subdir(name).map_err(|source| CommandError::Output {
                path: dir.shown(name),
                source,
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let progress = bar(sw.variants.len() as u64, opts.quiet || opts.json, "sweep");
    let t0 = Instant::now();
    let outcomes: Vec<Outcome> = match sw.run {
        SweepRun::Simulate => run_variants(&sw.variants, Some(&dirs), &|| progress.inc(1))?
            .into_iter()
            .map(|r| Outcome::Simulated(Box::new(r)))
            .collect(),
        SweepRun::Optimize => sw
            .variants
            .par_iter()
            .map(|v| {
                let o = compute(v, false);
                progress.inc(1);
                o.map(|o| Outcome::Optimized(Box::new(o)))
            })
            .collect::<Result<_, _>>()?,
    };
    let elapsed = t0.elapsed().as_secs_f64();
    progress.finish_and_clear();
    let mut rows = Vec::with_capacity(outcomes.len());
    let mut summaries = Vec::with_capacity(outcomes.len());
    for ((o, value), (name, sub)) in outcomes.iter().zip(&sw.values).zip(names.iter().zip(&dirs)) {
        o.write(sub)?;
        let s = o.summary();
        let Some(metrics) = o.response().0 else {
            continue;
        };
        rows.push(SweepRow {
            value: value.to_string(),
            number: match value {
                SweepValue::Number(x) => Some(*x),
                SweepValue::Text(_) => None,
            },
            fundamental_hz: s.frequencies_hz.first().copied().unwrap_or(f64::NAN),
            second_hz: s.frequencies_hz.get(1).copied(),
            metrics: metrics.clone(),
            optimization: o.optimization(),
            warnings: s.warnings.clone(),
        });
        summaries.push(RunSummary {
            value,
            folder: name.clone(),
            frequencies_hz: &s.frequencies_hz,
            response: metrics,
            optimization: o.optimization(),
            warnings: &s.warnings,
        });
    }
    let table = sweep_table(&rows);
    write(&dir, "sweep.csv", &table)?;
    let unit = unit_of(&sw.parameter);
    let labelled: Vec<(String, &ResponseTraces)> = outcomes
        .iter()
        .zip(&sw.values)
        .map(|(o, v)| {
            let label = match (v, unit) {
                (SweepValue::Number(x), u) if u != "-" => format!("{} = {} {u}", sw.parameter, Num(*x)),
                _ => format!("{} = {v}", sw.parameter),
            };
            (label, o.response().1)
        })
        .collect();
    let what = match sw.run {
        SweepRun::Simulate => "",
        SweepRun::Optimize => " (optimized designs)",
    };
    let title = format!("{}: {} swept{what}", problem.name, sw.parameter);
    write(&dir, "sweep.svg", response_figure(&title, &labelled).to_svg())?;
    if sw.is_numeric() {
        write(
            &dir,
            "metrics.svg",
            metrics_figure(&problem.name, &sw.parameter, &rows).to_svg(),
        )?;
    }
    let mut timings_s = std::collections::BTreeMap::new();
    timings_s.insert("runs".to_string(), elapsed);
    let summary = SweepSummary {
        schema_version: crate::report::SCHEMA_VERSION,
        name: &problem.name,
        tool_version: env!("CARGO_PKG_VERSION"),
        command: "sweep",
        parameter: &sw.parameter,
        runs: summaries,
        timings_s,
    };
    let json = crate::report::to_json(&summary);
    write(&dir, "summary.json", &json)?;
    let folder = commit(staging)?;
    for (o, name) in outcomes.iter().zip(&names) {
        super::warn(opts, &format!("{name}: "), &o.summary().warnings);
    }
    let failed: Vec<String> = outcomes
        .iter()
        .zip(&names)
        .filter_map(|(o, name)| match o {
            Outcome::Optimized(o) => o.outcome.failure().map(|why| format!("{name}: {why}")),
            Outcome::Simulated(_) => None,
        })
        .collect();
    if !failed.is_empty() {
        return Err(CommandError::Gate(format!(
            "optimization failed in {} (results in {})",
            failed.join("; "),
            folder.display()
        )));
    }
    Ok(stdout(opts, json, || {
        let mut s = format!(
            "{}: {} runs of {} in {:.3} s\n",
            problem.name,
            rows.len(),
            sw.parameter,
            elapsed
        );
        let n = rows.first().map_or(0, |r| r.metrics.final_theta_rad.len());
        let mut header = vec![sw.parameter.clone()];
        if sw.run == SweepRun::Optimize {
            header.extend(["f1_initial_hz", "gain"].map(String::from));
        }
        header.push("f1_hz".to_string());
        header.extend((1..=n).map(|k| format!("final_theta{k}_rad")));
        header.extend((1..=n).map(|k| format!("residual_peak_tip{k}")));
        let mut t = super::text::TextTable::new(&header);
        for row in &rows {
            let mut cells = vec![row.value.clone()];
            if let Some(o) = &row.optimization {
                cells.extend([
                    super::text::plain(o.initial_fundamental_hz, 6),
                    super::text::plain(o.gain, 5),
                ]);
            }
            cells.push(super::text::plain(row.fundamental_hz, 6));
            cells.extend(
                row.metrics
                    .final_theta_rad
                    .iter()
                    .map(|x| super::text::plain(*x, 4)),
            );
            cells.extend(
                row.metrics
                    .residual
                    .iter()
                    .map(|r| r.peak_m.map_or("-".to_string(), |x| super::text::si(x, "m", 3))),
            );
            t.row(cells);
        }
        s.push_str(&t.render());
        s.push_str(&format!("results in {}\n", folder.display()));
        s
    }))
}
