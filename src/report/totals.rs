//! The counts and per-metric statistics of a finished `study.csv`
//! (docs/studies.md, `summary.json`), in memory that does not grow with
//! the table.

use std::collections::BTreeMap;
use std::io;
use std::path::Path;

use rayon::prelude::*;
use serde::Serialize;

use super::order;
use super::study::{Metric, WARNING_SEPARATOR, WARNINGS_COLUMN};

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
    /// Variants that ran with at least one warning.
    pub warned: usize,
    /// The warnings by kind, in the order of their first variant.
    pub warnings: Vec<WarningKind>,
    pub metrics: BTreeMap<String, MetricStatistics>,
}

/// Failures listed in the summary; `study.csv` has them all.
pub const FAILURES_LISTED: usize = 20;

/// Kinds of warning listed in the summary (the first met); `study.csv`
/// has every variant's.
pub const WARNING_KINDS_LISTED: usize = 20;

/// One kind of warning over a study: the warnings that read the same but
/// for their numbers ("θ2 moves -0.858 rad …" and "θ2 moves -0.861 rad …").
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WarningKind {
    /// The first variant's warning of this kind, as it reads.
    pub warning: String,
    /// Its variant.
    pub first_variant: u64,
    /// Variants with a warning of this kind.
    pub variants: usize,
}

/// The warnings of a table, by kind, in bounded memory.
#[derive(Default)]
struct WarningTally {
    warned: usize,
    /// Each kind's text with its numbers blanked, and the kind.
    kinds: Vec<(String, WarningKind)>,
}

impl WarningTally {
    /// Tallies the `warnings` cell of `variant`.
    fn add(&mut self, variant: u64, cell: &str) {
        if cell.is_empty() {
            return;
        }
        self.warned += 1;
        let mut seen: Vec<String> = Vec::new();
        for warning in cell.split(WARNING_SEPARATOR) {
            let key = without_numbers(warning);
            if seen.contains(&key) {
                continue;
            }
            if let Some((_, kind)) = self.kinds.iter_mut().find(|(k, _)| *k == key) {
                kind.variants += 1;
            } else if self.kinds.len() < WARNING_KINDS_LISTED {
                let kind = WarningKind {
                    warning: warning.to_string(),
                    first_variant: variant,
                    variants: 1,
                };
                self.kinds.push((key.clone(), kind));
            }
            seen.push(key);
        }
    }
}

/// `text` with every number that stands alone ("-0.858", "35", "1e-4";
/// not the digit of a name like "θ2" or "f1") replaced by `#`.
fn without_numbers(text: &str) -> String {
    let chars: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < chars.len() {
        let after_name = i > 0 && (chars[i - 1].is_alphanumeric() || chars[i - 1] == '_');
        let signed = matches!(chars[i], '-' | '+') && chars.get(i + 1).is_some_and(char::is_ascii_digit);
        if !after_name && (chars[i].is_ascii_digit() || signed) {
            i += 1;
            while i < chars.len() {
                let c = chars[i];
                let exponent_sign = matches!(c, '-' | '+') && matches!(chars[i - 1], 'e' | 'E');
                if c.is_ascii_digit() || c == '.' || matches!(c, 'e' | 'E') || exponent_sign {
                    i += 1;
                } else {
                    break;
                }
            }
            out.push('#');
        } else {
            out.push(chars[i]);
            i += 1;
        }
    }
    out
}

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
    let warnings_col = header.iter().position(|h| h == WARNINGS_COLUMN);
    // The row count, the failures and the warnings beside one metric per
    // thread, each pass holding its own column.
    let (totals, stats) = rayon::join(
        || reader().and_then(|table| row_counts(table, error_col, warnings_col)),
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
/// and the first [`FAILURES_LISTED`] failures, and the warnings (column
/// `warnings_col`) by kind; no metrics.
fn row_counts(
    mut table: csv::Reader<std::fs::File>,
    error_col: usize,
    warnings_col: Option<usize>,
) -> io::Result<StudyTotals> {
    // One record reused for every row (no allocation per row).
    let mut rec = csv::ByteRecord::new();
    let (mut rows, mut failed, mut failures) = (0, 0, Vec::new());
    let mut warnings = WarningTally::default();
    // The row's variant, read only for the rows that are listed.
    let variant = |rec: &csv::ByteRecord| {
        let number = std::str::from_utf8(&rec[0]).ok().and_then(|v| v.parse().ok());
        number.unwrap_or(0)
    };
    while table.read_byte_record(&mut rec).map_err(io::Error::other)? {
        rows += 1;
        if let Some(col) = warnings_col.filter(|&c| !rec[c].is_empty()) {
            warnings.add(variant(&rec), &String::from_utf8_lossy(&rec[col]));
        }
        if !rec[error_col].is_empty() {
            failed += 1;
            if failures.len() < FAILURES_LISTED {
                let error = String::from_utf8_lossy(&rec[error_col]).into_owned();
                failures.push((variant(&rec), error));
            }
        }
    }
    Ok(StudyTotals {
        rows,
        completed: rows - failed,
        failed,
        failures,
        warned: warnings.warned,
        warnings: warnings.kinds.into_iter().map(|(_, kind)| kind).collect(),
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Numbers that stand alone are blanked, the digits of names are not.
    #[test]
    fn a_warnings_kind_is_its_text_without_numbers() {
        assert_eq!(
            without_numbers("θ2 moves -0.858 rad (±0.25 rad): off by 35 % at 1e-4 s, f1 +2.5E+3"),
            "θ2 moves # rad (±# rad): off by # % at # s, f1 #"
        );
        assert_eq!(without_numbers("link_3 of links.2"), "link_3 of links.#");
    }

    /// Warnings tally per kind in the order first met, each once per
    /// variant; a row with none is not counted; kinds past
    /// [`WARNING_KINDS_LISTED`] are counted as warned but not listed.
    #[test]
    fn warnings_tally_by_kind() {
        let mut t = WarningTally::default();
        t.add(0, "");
        t.add(1, "θ2 moves -0.858 rad | hub turns at 3 rad/s");
        t.add(2, "θ2 moves -0.861 rad | θ2 moves -0.9 rad");
        t.add(3, "θ3 moves 1 rad");
        let kinds: Vec<_> = t.kinds.iter().map(|(_, k)| k.clone()).collect();
        let kind = |warning: &str, first_variant, variants| WarningKind {
            warning: warning.into(),
            first_variant,
            variants,
        };
        assert_eq!(t.warned, 3);
        assert_eq!(
            kinds,
            [
                kind("θ2 moves -0.858 rad", 1, 2),
                kind("hub turns at 3 rad/s", 1, 1),
                kind("θ3 moves 1 rad", 3, 1)
            ]
        );
        let mut many = WarningTally::default();
        for i in 0..WARNING_KINDS_LISTED + 5 {
            many.add(i as u64, &format!("kind {}", "x".repeat(i)));
        }
        assert_eq!(
            (many.warned, many.kinds.len()),
            (WARNING_KINDS_LISTED + 5, WARNING_KINDS_LISTED)
        );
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
}
