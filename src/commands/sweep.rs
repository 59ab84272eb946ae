//! `flexarm sweep FILE`: one run (modes + simulation) per swept value, in
//! parallel; each run's results in a subfolder, `sweep.csv`, overlays.

use std::path::Path;
use std::time::Instant;

use rayon::prelude::*;
use serde::Serialize;

use super::progress::bar;
use super::simulate::{Run, run, write_run};
use super::{CommandError, Options, output_dir, stdout, write};
use crate::analysis::ResponseMetrics;
use crate::problem::{Problem, SweepValue};
use crate::report::{SweepRow, metrics_figure, response_figure, sweep_table};

/// Runs every variant in parallel (rayon's pool), in order of the values.
pub fn run_variants(variants: &[Problem], on_done: &(dyn Fn() + Sync)) -> Result<Vec<Run>, CommandError> {
    variants
        .par_iter()
        .map(|v| {
            let r = run("sweep", v.clone(), &mut |_, _| {});
            on_done();
            r
        })
        .collect()
}

/// `summary.json` of a sweep.
#[derive(Serialize)]
struct SweepSummary<'a> {
    name: &'a str,
    tool_version: &'static str,
    command: &'static str,
    parameter: &'a str,
    runs: Vec<RunSummary<'a>>,
    timings_s: std::collections::BTreeMap<String, f64>,
}

#[derive(Serialize)]
struct RunSummary<'a> {
    value: String,
    folder: String,
    frequencies_hz: &'a [f64],
    response: &'a ResponseMetrics,
}

/// A folder name for run `i`: its index and value, safe characters only.
fn folder(i: usize, value: &SweepValue) -> String {
    let v: String = value
        .to_string()
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "-_.".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect();
    format!("{:02}-{v}", i + 1)
}

pub fn sweep(path: &Path, opts: &Options) -> Result<String, CommandError> {
    let problem = Problem::load(path)?;
    let Some(sw) = problem.sweep.clone() else {
        return Err(CommandError::Usage(format!(
            "{}: has no [sweep] section to run",
            path.display()
        )));
    };
    let dir = output_dir(opts, &problem.name)?;
    let progress = bar(sw.variants.len() as u64, opts.quiet || opts.json, "sweep");
    let t0 = Instant::now();
    let runs = run_variants(&sw.variants, &|| progress.inc(1))?;
    let elapsed = t0.elapsed().as_secs_f64();
    progress.finish_and_clear();
    let mut rows = Vec::with_capacity(runs.len());
    let mut summaries = Vec::with_capacity(runs.len());
    for (i, (r, value)) in runs.iter().zip(&sw.values).enumerate() {
        let name = folder(i, value);
        write_run(
            &dir.subdir(&name).map_err(|source| CommandError::Output {
                path: dir.path().join(&name),
                source,
            })?,
            r,
        )?;
        let s = &r.analyzed.summary;
        let metrics = s.response.as_ref().expect("run fills the response");
        rows.push(SweepRow {
            value: value.to_string(),
            number: match value {
                SweepValue::Number(x) => Some(*x),
                SweepValue::Text(_) => None,
            },
            fundamental_hz: s.frequencies_hz[0],
            metrics: metrics.clone(),
        });
        summaries.push(RunSummary {
            value: value.to_string(),
            folder: name,
            frequencies_hz: &s.frequencies_hz,
            response: metrics,
        });
    }
    write(&dir, "sweep.csv", sweep_table(&rows))?;
    let labelled: Vec<(String, &crate::analysis::Response)> = runs
        .iter()
        .zip(&sw.values)
        .map(|(r, v)| (v.to_string(), &r.response))
        .collect();
    let title = format!("{}: {} swept", problem.name, sw.parameter);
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
        name: &problem.name,
        tool_version: env!("CARGO_PKG_VERSION"),
        command: "sweep",
        parameter: &sw.parameter,
        runs: summaries,
        timings_s,
    };
    let json = serde_json::to_string_pretty(&summary).expect("a summary of finite numbers serializes") + "\n";
    write(&dir, "summary.json", &json)?;
    Ok(stdout(opts, json, || {
        let mut s = format!(
            "{}: {} runs of {} in {:.3} s\n",
            problem.name,
            rows.len(),
            sw.parameter,
            elapsed
        );
        s.push_str(&sweep_table(&rows).replace(',', "  "));
        s.push_str(&format!("results in {}\n", dir.path().display()));
        s
    }))
}
