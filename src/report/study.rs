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

use super::order;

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

/// Appends one record of a study's CSV from `r` to `buf`: a line, or more
/// when a quoted field holds line breaks (a text parameter's value). It is
/// complete when it ends with `\n` outside quotes, i.e. after an even
/// number of `"` (a quote inside a field is written twice). Returns
/// whether it is complete; `false` with nothing read at the end.
pub fn read_record(r: &mut impl BufRead, buf: &mut Vec<u8>) -> io::Result<bool> {
    let start = buf.len();
    let mut quotes = 0;
    loop {
        let from = buf.len();
        if r.read_until(b'\n', buf)? == 0 {
            return Ok(false);
        }
        quotes += buf[from..].iter().filter(|&&b| b == b'"').count();
        if quotes % 2 == 0 {
            return Ok(buf.last() == Some(&b'\n') && buf.len() > start);
        }
    }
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

/// Reads `study.csv` per numeric metric, the metrics in parallel, in
/// memory that does not grow with the table (a column's quantiles take
/// more than one pass once it is longer than 2²⁰ rows).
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
                    let column = column_statistics(&reader, col, quantiles, order::BUDGET);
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

/// The statistics of column `col` of the table `reader` opens, or `None`
/// when it holds no finite number or is not numeric. Memory is bounded
/// whatever the table's length: one pass counts the column (and keeps it,
/// if it fits `budget` numbers); longer columns find their quantiles in a
/// few more ([`order::order_statistics`]).
fn column_statistics(
    reader: &dyn Fn() -> io::Result<csv::Reader<std::fs::File>>,
    col: usize,
    quantiles: bool,
    budget: usize,
) -> io::Result<Option<MetricStatistics>> {
    let (mut count, mut min, mut max) = (0usize, f64::INFINITY, f64::NEG_INFINITY);
    let mut sum = MeanSum::default();
    let mut first = Vec::new();
    let numeric = finite_cells(reader()?, col, &mut |x| {
        count += 1;
        sum.add(x);
        if x.total_cmp(&min).is_lt() {
            min = x;
        }
        if x.total_cmp(&max).is_gt() {
            max = x;
        }
        if quantiles && count <= budget {
            first.push(x);
        } else if count == budget + 1 {
            first = Vec::new();
        }
    })?;
    if !numeric || count == 0 {
        return Ok(None);
    }
    let quantiles = if quantiles {
        // Linear interpolation between the order statistics around p (n − 1).
        let at = |p: f64| {
            let h = p * (count - 1) as f64;
            (h.floor() as usize, h.fract())
        };
        let ranks: Vec<usize> = QUANTILES
            .iter()
            .flat_map(|(_, p)| {
                let lo = at(*p).0;
                [lo, (lo + 1).min(count - 1)]
            })
            .collect();
        let pass = |f: &mut dyn FnMut(f64)| finite_cells(reader()?, col, f).map(|_| ());
        let x = order::order_statistics(pass, count, first, &ranks, budget)?;
        Some(
            QUANTILES
                .iter()
                .zip(x.chunks_exact(2))
                .map(|((k, p), pair)| (k.to_string(), between(pair[0], pair[1], at(*p).1)))
                .collect(),
        )
    } else {
        None
    };
    Ok(Some(MetricStatistics {
        count,
        min,
        mean: sum.mean(count),
        max,
        quantiles,
    }))
}

/// a + f (b − a) for a ≤ b and f in [0, 1), without overflow where b − a
/// exceeds the largest number (a = −1e308, b = 1e308).
fn between(a: f64, b: f64, f: f64) -> f64 {
    let x = a + f * (b - a);
    if x.is_finite() { x } else { a * (1.0 - f) + b * f }
}

/// Neumaier's compensated sum, for the mean to rounding whatever the
/// order, kept twice: of the numbers, and of the numbers times 2⁻⁶⁴ for
/// when the first overflows (numbers near 1e308). Scaling by a power of
/// two is exact but for numbers below about 1e-289, which cannot matter
/// to a sum that overflowed.
#[derive(Default)]
struct MeanSum {
    plain: (f64, f64),
    scaled: (f64, f64),
}

/// 2⁻⁶⁴.
const SUM_SCALE: f64 = 1.0 / 18_446_744_073_709_551_616.0;

impl MeanSum {
    fn add(&mut self, x: f64) {
        fn neumaier((sum, compensation): &mut (f64, f64), x: f64) {
            let t = *sum + x;
            *compensation += if sum.abs() >= x.abs() {
                (*sum - t) + x
            } else {
                (x - t) + *sum
            };
            *sum = t;
        }
        neumaier(&mut self.plain, x);
        neumaier(&mut self.scaled, x * SUM_SCALE);
    }

    fn mean(&self, count: usize) -> f64 {
        let plain = (self.plain.0 + self.plain.1) / count as f64;
        if plain.is_finite() {
            plain
        } else {
            (self.scaled.0 + self.scaled.1) / count as f64 / SUM_SCALE
        }
    }
}

/// Calls `f` with every finite number in column `col` of `table` (empty
/// cells and non-finite numbers skipped); `false` at the first cell that
/// is not a number.
fn finite_cells(
    mut table: csv::Reader<std::fs::File>,
    col: usize,
    f: &mut dyn FnMut(f64),
) -> io::Result<bool> {
    let mut rec = csv::ByteRecord::new();
    while table.read_byte_record(&mut rec).map_err(io::Error::other)? {
        let cell = &rec[col];
        if cell.is_empty() {
            continue;
        }
        match std::str::from_utf8(cell).ok().map(str::parse::<f64>) {
            Some(Ok(x)) if x.is_finite() => f(x),
            Some(Ok(_)) => {}
            _ => return Ok(false),
        }
    }
    Ok(true)
}

/// Where one row lies in a journal or table.
#[derive(Debug, Clone, Copy)]
pub struct RowSpan {
    pub variant: u64,
    pub offset: u64,
    pub len: usize,
}

/// Calls `each` with the complete records of a journal or table after its
/// `skip` first lines, in file order ([`read_record`]); a last record
/// without its `\n` (a run killed mid-write) is not complete. Returns
/// where the complete part ends.
pub fn complete_rows(
    path: &Path,
    skip: usize,
    each: &mut dyn FnMut(RowSpan) -> io::Result<()>,
) -> io::Result<u64> {
    let mut r = io::BufReader::new(std::fs::File::open(path)?);
    let (mut offset, mut line) = (0u64, Vec::new());
    let mut index = 0;
    loop {
        line.clear();
        if !read_record(&mut r, &mut line)? {
            break;
        }
        let n = line.len();
        if index >= skip {
            let variant = row_variant(&line).ok_or_else(|| {
                io::Error::new(
                    io::ErrorKind::InvalidData,
                    format!("line {} has no variant number", index + 1),
                )
            })?;
            each(RowSpan {
                variant,
                offset,
                len: n,
            })?;
        }
        offset += n as u64;
        index += 1;
    }
    Ok(offset)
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

    /// A column longer than the budget (so its quantiles take more
    /// passes) has the statistics it has within it, bit for bit; the mean
    /// is the exact one to rounding, whatever the order of the rows.
    #[test]
    fn a_column_past_the_budget_has_the_same_statistics() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("study.csv");
        let mut table = String::from("variant,f,error\n");
        // 3001 numbers in a scrambled order, with repeats and a narrow spread.
        let xs: Vec<f64> = (0..3001u64)
            .map(|i| 20.0 + ((i * 7919) % 3001 / 3) as f64 * 1e-12)
            .collect();
        for (i, x) in xs.iter().enumerate() {
            table += &format!("{i},{x},\n");
        }
        std::fs::write(&path, table).unwrap();
        let reader = || Ok(csv::Reader::from_reader(std::fs::File::open(&path)?));
        let within = column_statistics(&reader, 1, true, 4000).unwrap().unwrap();
        let past = column_statistics(&reader, 1, true, 50).unwrap().unwrap();
        assert_eq!(within.count, 3001);
        assert_eq!(
            (past.count, past.min, past.max),
            (within.count, within.min, within.max)
        );
        assert_eq!(past.mean.to_bits(), within.mean.to_bits());
        let mean = 20.0 + xs.iter().map(|x| x - 20.0).sum::<f64>() / 3001.0;
        assert!((within.mean - mean).abs() <= 2.0 * f64::EPSILON * mean);
        let (a, b) = (within.quantiles.unwrap(), past.quantiles.unwrap());
        for (k, v) in &a {
            assert_eq!(v.to_bits(), b[k].to_bits(), "{k}");
        }
        let mut sorted = xs.clone();
        sorted.sort_by(f64::total_cmp);
        assert_eq!(a["p50"].to_bits(), sorted[1500].to_bits());
    }

    /// Numbers near the largest double: the mean and the quantiles are
    /// finite (a plain sum, and the spread b − a, overflow), the mean the
    /// exact one; a constant column's mean is its value, bit for bit.
    #[test]
    fn a_column_near_the_largest_number_has_finite_statistics() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("study.csv");
        let reader = || Ok(csv::Reader::from_reader(std::fs::File::open(&path)?));
        let stats = |xs: &[f64]| {
            let mut table = String::from("variant,f,error\n");
            for (i, x) in xs.iter().enumerate() {
                table += &format!("{i},{x:e},\n");
            }
            std::fs::write(&path, table).unwrap();
            column_statistics(&reader, 1, true, 4000).unwrap().unwrap()
        };
        let big = stats(&[1.5e308, 1.7e308, 1.6e308, 1.6e308]);
        assert_eq!(big.mean.to_bits(), 1.6e308f64.to_bits());
        assert_eq!(
            big.quantiles.as_ref().unwrap()["p50"].to_bits(),
            1.6e308f64.to_bits()
        );
        let wide = stats(&[-1.7e308, 1.7e308]);
        assert_eq!(wide.mean.to_bits(), 0.0f64.to_bits());
        let q = wide.quantiles.unwrap();
        assert_eq!(q["p50"].to_bits(), 0.0f64.to_bits());
        assert!((q["p75"] - 0.85e308).abs() <= 1e-15 * 0.85e308, "{}", q["p75"]);
        for c in [1.7e308, 3.0e-310, 20.001] {
            assert_eq!(stats(&[c; 7]).mean.to_bits(), c.to_bits(), "{c:e}");
        }
    }

    /// Records of one line, of several (a quoted line break), with
    /// doubled quotes; one cut off inside its quotes or before its line
    /// break is incomplete.
    #[test]
    fn records_span_the_line_breaks_inside_quotes() {
        let text = b"1,plain,\n2,\"a\nb\",x\n3,\"say \"\"hi\"\"\n\nthere\",\n4,\"cut\nof";
        let mut r = io::BufReader::new(&text[..]);
        let mut records = Vec::new();
        loop {
            let mut buf = Vec::new();
            let complete = read_record(&mut r, &mut buf).unwrap();
            if buf.is_empty() {
                break;
            }
            records.push((complete, String::from_utf8(buf).unwrap()));
        }
        let expected = [
            (true, "1,plain,\n"),
            (true, "2,\"a\nb\",x\n"),
            (true, "3,\"say \"\"hi\"\"\n\nthere\",\n"),
            (false, "4,\"cut\nof"),
        ];
        assert_eq!(records.len(), expected.len());
        for ((c, r), (ec, er)) in records.iter().zip(expected) {
            assert_eq!((*c, r.as_str()), (ec, er));
        }
        let mut buf = Vec::new();
        assert!(!read_record(&mut io::BufReader::new(&b"5,no break"[..]), &mut buf).unwrap());
    }
}
