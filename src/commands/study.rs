//! `flexarm study FILE`: every variant of `[study]` (or this shard's),
//! validated first, then run in parallel on rayon's pool; each row is
//! journaled as it completes, and `study.csv` (variant order) and
//! `summary.json` are written at the end (docs/studies.md).

use std::path::{Path, PathBuf};
use std::time::Instant;

use rayon::prelude::*;
use serde::Serialize;
use serde_json::Value;

use super::journal::{CHUNK, Journal, TABLE, atomic_write};
use super::progress::rate_bar;
use super::shard::Shard;
use super::{CommandError, Options, analyze, stdout, warn};
use crate::problem::{Design, Distribution, Problem, Study, StudyRun, display};
use crate::report::{
    Metric, MetricSet, StudyTotals, csv_line, study_header, study_metrics, study_row, study_totals,
};

/// The flags of `flexarm study`.
#[derive(Debug, Clone, Default)]
pub struct StudyFlags {
    /// `--shard K/N`; without it a Slurm job array's variables are read.
    pub shard: Option<String>,
    /// `--resume`: keep the finished rows of the run in the folder.
    pub resume: bool,
    /// `--keep runs`: each variant's full results in `runs/<variant>/`.
    pub keep_runs: bool,
}

/// `summary.json` of a study (or of merged shards).
#[derive(Serialize)]
pub(crate) struct StudySummary<'a> {
    pub schema_version: u32,
    pub name: &'a str,
    pub tool_version: &'static str,
    pub command: &'static str,
    pub run: StudyRun,
    pub design: Design,
    pub seed: u64,
    pub parameters: Vec<ParameterSummary<'a>>,
    /// Variants of the whole study.
    pub variants: u64,
    /// This run's part of it; absent for the whole study.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub shard: Option<Shard>,
    /// Rows in `study.csv`.
    pub rows: usize,
    pub completed: usize,
    pub failed: usize,
    /// Rows kept from the previous run by `--resume`.
    pub skipped: usize,
    /// Variants this process ran (validated, then run or failed).
    pub ran: usize,
    pub failures: Vec<Failure>,
    /// Variants that ran with warnings, and the warnings by kind.
    pub warned: usize,
    pub warnings: Vec<crate::report::WarningKind>,
    pub metrics: std::collections::BTreeMap<String, crate::report::MetricStatistics>,
    pub timings_s: std::collections::BTreeMap<String, f64>,
}

#[derive(Serialize)]
pub(crate) struct ParameterSummary<'a> {
    path: &'a str,
    #[serde(skip_serializing_if = "Option::is_none")]
    values: Option<&'a [toml::Value]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    uniform: Option<[f64; 2]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    normal: Option<[f64; 2]>,
}

#[derive(Serialize)]
pub(crate) struct Failure {
    variant: u64,
    error: String,
}

impl<'a> StudySummary<'a> {
    pub(crate) fn new(problem: &'a Problem, study: &'a Study, shard: Shard, totals: StudyTotals) -> Self {
        let parameters = study
            .parameters()
            .iter()
            .map(|p| {
                let mut s = ParameterSummary {
                    path: &p.path,
                    values: None,
                    uniform: None,
                    normal: None,
                };
                match &p.distribution {
                    Distribution::Values(v) => s.values = Some(v),
                    Distribution::Uniform { low, high } => s.uniform = Some([*low, *high]),
                    Distribution::Normal { mean, sd } => s.normal = Some([*mean, *sd]),
                }
                s
            })
            .collect();
        Self {
            schema_version: crate::report::SCHEMA_VERSION,
            name: &problem.name,
            tool_version: env!("CARGO_PKG_VERSION"),
            command: "study",
            run: study.run,
            design: study.design(),
            seed: study.seed,
            parameters,
            variants: study.variants(),
            shard: (!shard.is_whole()).then_some(shard),
            rows: totals.rows,
            completed: totals.completed,
            failed: totals.failed,
            skipped: 0,
            ran: 0,
            failures: totals
                .failures
                .into_iter()
                .map(|(variant, error)| Failure { variant, error })
                .collect(),
            warned: totals.warned,
            warnings: totals.warnings,
            metrics: totals.metrics,
            timings_s: Default::default(),
        }
    }
}

/// Kinds of warning printed after a study (`summary.json` lists up to
/// [`crate::report::WARNING_KINDS_LISTED`]).
const WARNING_KINDS_PRINTED: usize = 5;

/// Prints how many variants ran with warnings, and the first kinds.
pub(crate) fn warn_variants(opts: &Options, summary: &StudySummary<'_>) {
    if summary.warned == 0 {
        return;
    }
    let mut lines = vec![format!(
        "{} of {} variants ran with warnings (each row's are in the `warnings` column of study.csv, by kind in summary.json):",
        summary.warned, summary.rows
    )];
    lines.extend(summary.warnings.iter().take(WARNING_KINDS_PRINTED).map(|k| {
        format!(
            "{} variant{} (the first, variant {}): {}",
            k.variants,
            if k.variants == 1 { "" } else { "s" },
            k.first_variant,
            k.warning
        )
    }));
    if summary.warnings.len() > WARNING_KINDS_PRINTED {
        lines.push(format!(
            "and {} more kinds in summary.json",
            summary.warnings.len() - WARNING_KINDS_PRINTED
        ));
    }
    warn(opts, "study: ", &lines);
}

/// The columns of `problem`'s study: header line and metrics.
pub(crate) fn columns(problem: &Problem, study: &Study) -> (Vec<u8>, Vec<Metric>) {
    let set = match study.run {
        StudyRun::Modes => MetricSet::Modes,
        StudyRun::Simulate => MetricSet::Simulate,
        StudyRun::Static => MetricSet::Static,
        StudyRun::Optimize => MetricSet::Optimize,
    };
    let links = problem.arm.links.len();
    let tracked: Vec<usize> = (0..links)
        .filter(|&k| problem.actuation.move_of(k).is_some())
        .collect();
    let designed = problem
        .optimization
        .as_ref()
        .map_or(Vec::new(), |o| o.links.iter().map(|k| k + 1).collect());
    let metrics = study_metrics(set, links, &tracked, &designed);
    let paths: Vec<String> = study.parameters().iter().map(|p| p.path.clone()).collect();
    (csv_line(&study_header(&paths, &metrics)), metrics)
}

/// The counts and statistics of a finished `study.csv` of `study`, with
/// quantiles for sampled designs.
pub(crate) fn totals(table: &Path, metrics: &[Metric], study: &Study) -> Result<StudyTotals, CommandError> {
    study_totals(table, metrics, study.design() != Design::Grid).map_err(|source| CommandError::Output {
        path: table.to_path_buf(),
        source,
    })
}

/// The default folder: `results/<name>/`, or `results/<name>-shard-K-of-N/`.
fn default_folder(name: &str, shard: Shard) -> PathBuf {
    let folder = if shard.is_whole() {
        name.to_string()
    } else {
        format!("{name}-shard-{}-of-{}", shard.k, shard.count)
    };
    Path::new("results").join(folder)
}

pub fn study(path: &Path, opts: &Options, flags: &StudyFlags) -> Result<String, CommandError> {
    let t0 = Instant::now();
    let problem = Problem::load(path)?;
    let Some(study) = problem.study.clone() else {
        return Err(CommandError::Usage(format!(
            "{}: has no [study] section to run",
            path.display()
        )));
    };
    let shard = Shard::resolve(flags.shard.as_deref(), |k| std::env::var(k).ok())?;
    let bytes = std::fs::read(path).map_err(|source| crate::problem::ProblemError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let dir = opts
        .out
        .clone()
        .unwrap_or_else(|| default_folder(&problem.name, shard));
    let (header, metrics) = columns(&problem, &study);
    let (journal, done) = Journal::open(&dir, &bytes, study.variants(), shard, header, flags.resume)?;
    // The variants to run (of positions `range` in the shard), lazily:
    // memory does not grow with their number.
    let in_shard = shard.len(study.variants());
    let pending = |range: std::ops::Range<u64>| {
        range
            .into_par_iter()
            .filter(|&p| !done.contains(p))
            .map(|p| shard.variant(p))
    };
    let skipped = done.count() as usize;
    let to_run = in_shard.saturating_sub(skipped as u64);
    // Every variant is validated before any runs, so that invalid ones are
    // reported at once. Nothing is kept per variant: their rows find the
    // errors again.
    let checking = rate_bar(to_run, opts.quiet || opts.json, "study: validating");
    let invalid = invalid_variants(&study, pending(0..in_shard), &|| checking.inc(1));
    checking.finish_and_clear();
    if let (count, Some((i, e))) = invalid {
        warn(
            opts,
            "study: ",
            &[format!(
                "{count} of {to_run} variants are not valid problems and get rows with their errors (the first, variant {i}: {e}); {}",
                if count < to_run {
                    "the others run"
                } else {
                    "none runs"
                }
            )],
        );
    }
    let stopped = |error| CommandError::Stopped {
        dir: dir.clone(),
        error: Box::new(error),
    };
    let t1 = Instant::now();
    let progress = rate_bar(to_run, opts.quiet || opts.json, "study");
    let runs_dir = dir.join("runs");
    if flags.keep_runs {
        std::fs::create_dir_all(&runs_dir)
            .map_err(|source| CommandError::Output {
                path: runs_dir.clone(),
                source,
            })
            .map_err(stopped)?;
    }
    let width = study.variants().saturating_sub(1).to_string().len();
    // Chunk by chunk, so that the journal is in chunk order (journal.rs).
    for c in done.first_chunk()..in_shard.div_ceil(CHUNK) {
        pending(c * CHUNK..((c + 1) * CHUNK).min(in_shard))
            .try_for_each(|i| {
                let values: Vec<String> = study.values(i).iter().map(display).collect();
                let keep = flags.keep_runs.then(|| runs_dir.join(format!("{i:0width$}")));
                let outcome = run_variant(&study, &problem.name, i, keep.as_deref());
                journal.append(&study_row(
                    i,
                    &values,
                    outcome.as_ref().map_err(String::as_str),
                    &metrics,
                ))?;
                progress.inc(1);
                Ok::<(), CommandError>(())
            })
            .map_err(stopped)?;
    }
    progress.finish_and_clear();
    let t2 = Instant::now();
    let table = journal.finish().map_err(stopped)?;
    let totals = totals(&table, &metrics, &study).map_err(stopped)?;
    let failed = totals.failed;
    let mut summary = StudySummary::new(&problem, &study, shard, totals);
    summary.skipped = skipped;
    summary.ran = to_run as usize;
    summary
        .timings_s
        .insert("validate".into(), (t1 - t0).as_secs_f64());
    summary.timings_s.insert("runs".into(), (t2 - t1).as_secs_f64());
    summary
        .timings_s
        .insert("total".into(), t0.elapsed().as_secs_f64());
    let json = crate::report::to_json(&summary);
    atomic_write(&dir, "summary.json", json.as_bytes()).map_err(stopped)?;
    warn_variants(opts, &summary);
    if failed > 0 {
        return Err(CommandError::Variants(format!(
            "{failed} of {} variants failed (the `error` column of {}){}",
            summary.rows,
            dir.join(TABLE).display(),
            if failed < summary.rows {
                "; the others ran"
            } else {
                ""
            }
        )));
    }
    Ok(stdout(opts, json, || {
        format!(
            "{}: {} variants ({} run, {} kept from before) of {} in {:.3} s\nresults in {}\n",
            problem.name,
            summary.rows,
            to_run,
            skipped,
            study.run.name(),
            (t2 - t1).as_secs_f64(),
            dir.display()
        )
    }))
}

/// `flexarm study FILE --variant N`: variant `n` of the study in `path` as
/// a problem file (its `[study]` left out, named `<name>-variant-<n>`), as
/// `--keep runs` writes it; exit 2 when there is no such variant or it is
/// not a valid problem.
pub fn study_variant(path: &Path, n: u64) -> Result<String, CommandError> {
    let problem = Problem::load(path)?;
    let Some(study) = problem.study.as_ref() else {
        return Err(CommandError::Usage(format!(
            "{}: has no [study] section to take a variant of",
            path.display()
        )));
    };
    if n >= study.variants() {
        return Err(CommandError::Usage(format!(
            "{}: --variant must be in 0..={}, got {n}",
            path.display(),
            study.variants() - 1
        )));
    }
    let invalid = |e: String| CommandError::Usage(format!("{}: variant {n}: {e}", path.display()));
    valid_variant(study, n).map_err(invalid)?;
    let text = study
        .variant_text(n, Some(&variant_name(&problem.name, n)))
        .map_err(invalid)?;
    // The file as printed loads (its new name within the limits too).
    Problem::parse_str(&text).map_err(|e| invalid(format!("{}: {}", e.key, e.message)))?;
    Ok(text)
}

/// The name of variant `i` of the study `name` as a problem file of its
/// own: not the study's, so that its results do not replace the study's
/// in `results/<name>/`.
fn variant_name(name: &str, i: u64) -> String {
    format!("{name}-variant-{i}")
}

/// Invalid variants: how many, and the first (by index) with its error.
pub(crate) type Invalid = (u64, Option<(u64, String)>);

/// The invalid ones of `variants`, validated in parallel; `each` is called
/// once per variant (a progress bar).
pub(crate) fn invalid_variants(
    study: &Study,
    variants: impl ParallelIterator<Item = u64>,
    each: &(dyn Fn() + Sync),
) -> Invalid {
    variants
        .filter_map(|i| {
            let error = valid_variant(study, i).err();
            each();
            error.map(|e| (1, Some((i, e))))
        })
        .reduce(|| (0, None), tally)
}

/// Variant `i` as a problem its run can take, or why not: a valid problem
/// file, and for `static` every actuator held (which a study may vary).
fn valid_variant(study: &Study, i: u64) -> Result<Problem, String> {
    let problem = study.variant(i)?;
    if study.run == StudyRun::Static {
        super::statics::held(&problem, study.file()).map_err(|e| e.to_string())?;
    }
    Ok(problem)
}

/// Two tallies of invalid variants as one.
fn tally(a: Invalid, b: Invalid) -> Invalid {
    let first = match (a.1, b.1) {
        (Some(x), Some(y)) => Some(if x.0 <= y.0 { x } else { y }),
        (x, y) => x.or(y),
    };
    (a.0 + b.0, first)
}

/// Runs variant `i` and returns its summary as JSON, or its error on one
/// line (the same as validation's for an invalid variant). With `keep`,
/// a valid variant's problem file (named [`variant_name`] of the study's
/// `name`) and its full results go to `keep.toml` and `keep/`, exactly as
/// the single command writes them.
fn run_variant(study: &Study, name: &str, i: u64, keep: Option<&Path>) -> Result<Value, String> {
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        // Validated first either way, so an invalid variant's error is
        // validation's and it leaves no files.
        let problem = valid_variant(study, i).map_err(CommandError::Usage)?;
        let Some(dir) = keep else {
            return compute(study.run, problem, study.file());
        };
        let text = study
            .variant_text(i, Some(&variant_name(name, i)))
            .map_err(CommandError::Usage)?;
        let file = dir.with_extension("toml");
        std::fs::write(&file, text).map_err(|source| CommandError::Output {
            path: file.clone(),
            source,
        })?;
        let opts = Options {
            out: Some(dir.to_path_buf()),
            json: true,
            quiet: true,
        };
        let json = match study.run {
            StudyRun::Modes => super::modes(&file, &opts),
            StudyRun::Simulate => super::simulate(&file, &opts),
            StudyRun::Static => super::statics(&file, &opts),
            StudyRun::Optimize => super::optimize(&file, &opts, None),
        }?;
        serde_json::from_str(&json).map_err(|e| CommandError::Usage(format!("summary.json: {e}")))
    }));
    match outcome {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(e)) => Err(super::error_chain(&e)),
        Err(panic) => Err(format!(
            "internal error (a bug: please report it): {}",
            panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_default()
        )),
    }
}

/// The summary of one variant computed in memory, as the single command
/// computes it, less the resolved inputs, which no metric reads.
fn compute(run: StudyRun, problem: Problem, file: &Path) -> Result<Value, CommandError> {
    let mut summary = match run {
        StudyRun::Modes => analyze("modes", problem, false)?.summary,
        StudyRun::Simulate => {
            super::simulate::run("simulate", problem, None, &mut |_| {})?
                .analyzed
                .summary
        }
        StudyRun::Static => super::statics::equilibrium("static", problem, file)?.0.summary,
        StudyRun::Optimize => {
            let o = super::optimize::compute(&problem, false)?;
            if let Some(why) = o.outcome.failure() {
                return Err(CommandError::Gate(format!("optimization failed: {why}")));
            }
            o.summary
        }
    };
    summary.inputs = None;
    serde_json::to_value(&summary).map_err(|e| CommandError::Usage(format!("summary.json: {e}")))
}
