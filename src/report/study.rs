//! Results of a study (docs/studies.md): the columns of `study.csv`, each
//! metric read from a variant's `summary.json` by its JSON pointer (so a
//! column is exactly the number the single run reports), one CSV line per
//! variant, and the per-metric statistics of a finished table.

use std::collections::BTreeMap;
use std::io::{self, BufRead};
use std::path::Path;

use rayon::prelude::*;
use serde::Serialize;
use serde_json::Value;

/// A metric column: its name in `study.csv` and where the summary holds it.
#[derive(Debug, Clone)]
pub struct Metric {
    pub name: String,
    pointer: String,
}

impl Metric {
    fn new(name: impl Into<String>, pointer: impl Into<String>) -> Self {
        Self {
            name: name.into(),
            pointer: pointer.into(),
        }
    }

    /// The cell of this metric in `summary`: a number in shortest
    /// round-trip form, text as is, empty when the summary has none.
    fn cell(&self, summary: &Value, number: &mut zmij::Buffer) -> String {
        match summary.pointer(&self.pointer) {
            Some(Value::Number(n)) => match (n.as_u64(), n.as_i64(), n.as_f64()) {
                (Some(u), _, _) => u.to_string(),
                (None, Some(i), _) => i.to_string(),
                (None, None, Some(x)) => number.format(x).to_string(),
                _ => String::new(),
            },
            Some(Value::String(s)) => s.clone(),
            Some(Value::Bool(b)) => b.to_string(),
            _ => String::new(),
        }
    }
}

/// What a study's variants are run for, as the columns need it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MetricSet {
    Modes,
    Simulate,
    Static,
    Optimize,
}

/// The per-link metrics of a simulation: column name, summary pointer.
const SIMULATE_PER_LINK: [(&str, &str); 8] = [
    ("final_theta{k}_rad", "/response/final_theta_rad/{i}"),
    ("peak_theta{k}_rad", "/response/peak_theta_rad/{i}"),
    ("peak_tip{k}_m", "/response/peak_tip_m/{i}"),
    ("residual_peak_tip{k}_m", "/response/residual/{i}/peak_m"),
    ("residual_rms_tip{k}_m", "/response/residual/{i}/rms_m"),
    (
        "residual_dominant_tip{k}_hz",
        "/response/residual/{i}/dominant_hz",
    ),
    ("settling_time_tip{k}_s", "/response/residual/{i}/settling_time_s"),
    ("peak_stress{k}_pa", "/response/peak_stress/{i}/stress_pa"),
];

/// The per-link metrics of a static equilibrium.
const STATIC_PER_LINK: [(&str, &str); 4] = [
    ("static_tip_deflection{k}_m", "/static/tip_deflection_m/{i}"),
    ("static_theta{k}_rad", "/static/theta_rad/{i}"),
    ("peak_stress{k}_pa", "/static/peak_stress/{i}/stress_pa"),
    ("safety_factor{k}", "/static/peak_stress/{i}/safety_factor"),
];

/// The metric columns of a study of an arm with `links` links; `tracked`
/// are the actuators (0-based) with a servo move, `designed` the designed
/// links (1-based) of an optimization. Names as in `sweep.csv`.
pub fn study_metrics(set: MetricSet, links: usize, tracked: &[usize], designed: &[usize]) -> Vec<Metric> {
    let mut m = vec![
        Metric::new("fundamental_hz", "/frequencies_hz/0"),
        Metric::new("second_hz", "/frequencies_hz/1"),
        Metric::new("total_link_mass_kg", "/total_link_mass_kg"),
    ];
    // Per link: the name with {k} (1-based) and the pointer with {i} (0-based).
    let per = |m: &mut Vec<Metric>, table: &[(&str, &str)]| {
        for (name, pointer) in table {
            m.extend((0..links).map(|i| {
                Metric::new(
                    name.replace("{k}", &(i + 1).to_string()),
                    pointer.replace("{i}", &i.to_string()),
                )
            }));
        }
    };
    match set {
        MetricSet::Modes => {}
        MetricSet::Simulate => {
            per(&mut m, &SIMULATE_PER_LINK);
            m.extend(tracked.iter().map(|k| {
                Metric::new(
                    format!("tracking_error_max{}_rad", k + 1),
                    format!("/response/tracking_error_rad/{k}/max_rad"),
                )
            }));
        }
        MetricSet::Static => per(&mut m, &STATIC_PER_LINK),
        MetricSet::Optimize => {
            m.push(Metric::new(
                "initial_fundamental_hz",
                "/optimization/initial_fundamental_hz",
            ));
            m.push(Metric::new(
                "optimized_fundamental_hz",
                "/optimization/optimized_fundamental_hz",
            ));
            m.push(Metric::new("gain", "/optimization/gain"));
            m.push(Metric::new("iterations", "/optimization/iterations"));
            m.extend(designed.iter().enumerate().map(|(j, link)| {
                Metric::new(
                    format!("optimized_mass_link{link}_kg"),
                    format!("/optimization/optimized_mass_kg/{j}"),
                )
            }));
            m.push(Metric::new("termination", "/optimization/termination"));
        }
    }
    m
}

/// `variant`, the parameters by their dotted paths, the metrics, `error`.
pub fn study_header(parameters: &[String], metrics: &[Metric]) -> Vec<String> {
    let mut h = vec!["variant".to_string()];
    h.extend(parameters.iter().cloned());
    h.extend(metrics.iter().map(|m| m.name.clone()));
    h.push("error".into());
    h
}

/// One CSV record (ending in `\n`) from its cells.
pub fn csv_line<S: AsRef<str>>(cells: &[S]) -> Vec<u8> {
    let mut w = csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(Vec::new());
    // Writing to memory cannot fail.
    let _ = w.write_record(cells.iter().map(AsRef::as_ref));
    w.into_inner().unwrap_or_default()
}

/// The row of `variant`: its parameter values, then the metrics of its
/// summary, or empty metrics and the error (on one line).
pub fn study_row(
    variant: u64,
    values: &[String],
    outcome: Result<&Value, &str>,
    metrics: &[Metric],
) -> Vec<u8> {
    let mut cells = vec![variant.to_string()];
    cells.extend(values.iter().cloned());
    let mut number = zmij::Buffer::new();
    match outcome {
        Ok(summary) => {
            cells.extend(metrics.iter().map(|m| m.cell(summary, &mut number)));
            cells.push(String::new());
        }
        Err(e) => {
            cells.extend(metrics.iter().map(|_| String::new()));
            cells.push(e.split_whitespace().collect::<Vec<_>>().join(" "));
        }
    }
    csv_line(&cells)
}

/// The variant number a `study.csv` line starts with.
pub fn row_variant(line: &[u8]) -> Option<u64> {
    let end = line.iter().position(|&b| b == b',')?;
    std::str::from_utf8(&line[..end]).ok()?.parse().ok()
}

/// Statistics of one metric over the variants that ran.
#[derive(Debug, Clone, Serialize)]
pub struct MetricStatistics {
    /// Variants with a finite value.
    pub count: usize,
    pub min: f64,
    pub mean: f64,
    pub max: f64,
    /// `p05`, `p25`, `p50`, `p75`, `p95` (linear interpolation between
    /// order statistics), for sampled designs.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub quantiles: Option<BTreeMap<String, f64>>,
}

/// The counts and statistics of a finished `study.csv`.
#[derive(Debug, Clone, Serialize)]
pub struct StudyTotals {
    pub rows: usize,
    pub completed: usize,
    pub failed: usize,
    /// The first failures (variant and error), at most `FAILURES_LISTED` (20).
    pub failures: Vec<(u64, String)>,
    pub metrics: BTreeMap<String, MetricStatistics>,
}

/// Failures listed in the summary; `study.csv` has them all.
pub const FAILURES_LISTED: usize = 20;

/// The quantiles reported, by name.
const QUANTILES: [(&str, f64); 5] = [
    ("p05", 0.05),
    ("p25", 0.25),
    ("p50", 0.5),
    ("p75", 0.75),
    ("p95", 0.95),
];

/// Reads `study.csv` once per numeric metric, the metrics in parallel, so
/// memory holds one column (8 bytes per variant) per thread, never the
/// table.
pub fn study_totals(path: &Path, metrics: &[Metric], quantiles: bool) -> io::Result<StudyTotals> {
    let reader = || -> io::Result<csv::Reader<std::fs::File>> {
        Ok(csv::Reader::from_reader(std::fs::File::open(path)?))
    };
    let header: Vec<String> = reader()?
        .headers()
        .map_err(io::Error::other)?
        .iter()
        .map(String::from)
        .collect();
    let error_col = header.len() - 1;
    // The row count and the failures beside one metric per thread, each
    // pass holding its own column.
    let (totals, stats) = rayon::join(
        || reader().and_then(|table| row_counts(table, error_col)),
        || {
            metrics
                .par_iter()
                .filter_map(|m| {
                    let col = header.iter().position(|h| *h == m.name)?;
                    let column = reader().and_then(|table| column_statistics(table, col, quantiles));
                    column.transpose().map(|s| s.map(|s| (m.name.clone(), s)))
                })
                .collect::<io::Result<BTreeMap<_, _>>>()
        },
    );
    Ok(StudyTotals {
        metrics: stats?,
        ..totals?
    })
}

/// The rows of `table`, the failed ones (an error in column `error_col`)
/// and the first [`FAILURES_LISTED`] failures; no metrics.
fn row_counts(mut table: csv::Reader<std::fs::File>, error_col: usize) -> io::Result<StudyTotals> {
    // One record reused for every row (no allocation per row).
    let mut rec = csv::ByteRecord::new();
    let (mut rows, mut failed, mut failures) = (0, 0, Vec::new());
    while table.read_byte_record(&mut rec).map_err(io::Error::other)? {
        rows += 1;
        if !rec[error_col].is_empty() {
            failed += 1;
            if failures.len() < FAILURES_LISTED {
                let variant = std::str::from_utf8(&rec[0]).ok().and_then(|v| v.parse().ok());
                let error = String::from_utf8_lossy(&rec[error_col]).into_owned();
                failures.push((variant.unwrap_or(0), error));
            }
        }
    }
    Ok(StudyTotals {
        rows,
        completed: rows - failed,
        failed,
        failures,
        metrics: BTreeMap::new(),
    })
}

/// The statistics of column `col` of `table`, or `None` when it holds no
/// finite number or is not numeric.
fn column_statistics(
    mut table: csv::Reader<std::fs::File>,
    col: usize,
    quantiles: bool,
) -> io::Result<Option<MetricStatistics>> {
    let mut rec = csv::ByteRecord::new();
    let mut xs = Vec::new();
    while table.read_byte_record(&mut rec).map_err(io::Error::other)? {
        let cell = &rec[col];
        if cell.is_empty() {
            continue;
        }
        match std::str::from_utf8(cell).ok().map(str::parse::<f64>) {
            Some(Ok(x)) if x.is_finite() => xs.push(x),
            Some(Ok(_)) => {}
            _ => return Ok(None),
        }
    }
    if xs.is_empty() {
        return Ok(None);
    }
    xs.sort_by(f64::total_cmp);
    let n = xs.len();
    let q = |p: f64| {
        let h = p * (n - 1) as f64;
        let (lo, frac) = (h.floor() as usize, h.fract());
        xs[lo] + frac * (xs[(lo + 1).min(n - 1)] - xs[lo])
    };
    Ok(Some(MetricStatistics {
        count: n,
        min: xs[0],
        mean: xs.iter().sum::<f64>() / n as f64,
        max: xs[n - 1],
        quantiles: quantiles.then(|| QUANTILES.iter().map(|(k, p)| (k.to_string(), q(*p))).collect()),
    }))
}

/// Where one row lies in a journal or table.
#[derive(Debug, Clone, Copy)]
pub struct RowSpan {
    pub variant: u64,
    pub offset: u64,
    pub len: usize,
}

/// The complete lines of a journal or table after its `skip` first lines;
/// a last line without its `\n` (a run killed mid-write) is not complete.
/// Also returns where the complete part ends.
pub fn complete_rows(path: &Path, skip: usize) -> io::Result<(Vec<RowSpan>, u64)> {
    let mut r = io::BufReader::new(std::fs::File::open(path)?);
    let (mut rows, mut offset, mut line) = (Vec::new(), 0u64, Vec::new());
    let mut index = 0;
    loop {
        line.clear();
        let n = r.read_until(b'\n', &mut line)?;
        if n == 0 || line.last() != Some(&b'\n') {
            break;
        }
        if index >= skip {
            let variant = row_variant(&line).ok_or_else(|| {
                io::Error::new(
                    io::ErrorKind::InvalidData,
                    format!("line {} has no variant number", index + 1),
                )
            })?;
            rows.push(RowSpan {
                variant,
                offset,
                len: n,
            });
        }
        offset += n as u64;
        index += 1;
    }
    Ok((rows, offset))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A metric is the summary's number bit for bit; a missing one is
    /// empty; an error row has empty metrics and a one-line error.
    #[test]
    fn rows_read_the_summary() {
        let metrics = study_metrics(MetricSet::Modes, 2, &[], &[]);
        let x: f64 = 0.1 + 0.2;
        let summary = serde_json::json!({"frequencies_hz": [x], "total_link_mass_kg": 1.5e-300});
        let line = study_row(7, &["a,b".into()], Ok(&summary), &metrics);
        let text = String::from_utf8(line).unwrap();
        let rec: Vec<String> = csv::Reader::from_reader(format!("h1,h2,h3,h4,h5,h6\n{text}").as_bytes())
            .records()
            .next()
            .unwrap()
            .unwrap()
            .iter()
            .map(String::from)
            .collect();
        assert_eq!(rec[0], "7");
        assert_eq!(rec[1], "a,b");
        assert_eq!(rec[2].parse::<f64>().unwrap().to_bits(), x.to_bits());
        assert_eq!(rec[3], "");
        assert_eq!(rec[4].parse::<f64>().unwrap().to_bits(), 1.5e-300f64.to_bits());
        assert_eq!(rec[5], "");
        let line = study_row(8, &["1".into()], Err("bad\nthing  here"), &metrics);
        assert_eq!(String::from_utf8(line).unwrap(), "8,1,,,,bad thing here\n");
    }

    /// A study leaves the resolved inputs out of each variant's summary:
    /// no metric of any run reads them.
    #[test]
    fn no_metric_reads_the_inputs() {
        for set in [
            MetricSet::Modes,
            MetricSet::Simulate,
            MetricSet::Static,
            MetricSet::Optimize,
        ] {
            for m in study_metrics(set, 3, &[0, 2], &[1, 2]) {
                assert!(!m.pointer.starts_with("/inputs"), "{set:?}: {}", m.pointer);
            }
        }
    }

    /// The statistics of a small table by hand: counts and failures, a
    /// metric's min / mean / max and interpolated quantiles over its finite
    /// cells (an empty and an infinite one left out), no statistics for a
    /// text column or one absent from the table.
    #[test]
    fn totals_are_the_statistics_of_the_table() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("study.csv");
        let table = "variant,p,f,note,error\n\
                     0,1,4.0,a,\n\
                     1,2,,b,\n\
                     2,3,1.0,c,\n\
                     3,4,inf,d,\n\
                     4,5,2.0,e,\n\
                     5,6,,f,\"failed, here\"\n\
                     6,7,3.0,g,\n";
        std::fs::write(&path, table).unwrap();
        let metrics = [
            Metric::new("f", "/f"),
            Metric::new("note", "/note"),
            Metric::new("absent", "/x"),
        ];
        let totals = study_totals(&path, &metrics, true).unwrap();
        assert_eq!((totals.rows, totals.completed, totals.failed), (7, 6, 1));
        assert_eq!(totals.failures, vec![(5, "failed, here".to_string())]);
        assert_eq!(totals.metrics.keys().collect::<Vec<_>>(), ["f"]);
        let f = &totals.metrics["f"];
        assert_eq!((f.count, f.min, f.max), (4, 1.0, 4.0));
        assert!((f.mean - 2.5).abs() < 1e-15);
        // Sorted 1, 2, 3, 4: p25 at position 0.75, p95 at 2.85.
        let q = f.quantiles.as_ref().unwrap();
        assert!((q["p25"] - 1.75).abs() < 1e-15, "{}", q["p25"]);
        assert!((q["p50"] - 2.5).abs() < 1e-15, "{}", q["p50"]);
        assert!((q["p95"] - 3.85).abs() < 1e-15, "{}", q["p95"]);
        assert!(
            study_totals(&path, &metrics, false).unwrap().metrics["f"]
                .quantiles
                .is_none()
        );
    }
}
