//! Results of a study (docs/studies.md): the columns of `study.csv`, each
//! metric read from a variant's `summary.json` by its JSON pointer (so a
//! column is exactly the number the single run reports), and one CSV line
//! per variant. A finished table's statistics are `totals.rs`'s, reading
//! its records `records.rs`'s.

use serde_json::Value;

/// A metric column: its name in `study.csv` and where the summary holds it.
#[derive(Debug, Clone)]
pub struct Metric {
    pub name: String,
    pointer: String,
}

impl Metric {
    pub(super) fn new(name: impl Into<String>, pointer: impl Into<String>) -> Self {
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

/// `variant`, the parameters by their dotted paths, the metrics,
/// `warnings`, `error`.
pub fn study_header(parameters: &[String], metrics: &[Metric]) -> Vec<String> {
    let mut h = vec!["variant".to_string()];
    h.extend(parameters.iter().cloned());
    h.extend(metrics.iter().map(|m| m.name.clone()));
    h.push(WARNINGS_COLUMN.into());
    h.push("error".into());
    h
}

/// The column of a variant's warnings, between the metrics and `error`.
pub const WARNINGS_COLUMN: &str = "warnings";

/// Between two warnings in a `warnings` cell (no warning holds it).
pub const WARNING_SEPARATOR: &str = " | ";

/// The `warnings` cell of a run (in `study.csv` and `sweep.csv`): its
/// warnings, each on one line, joined by `" | "`; empty when
/// it has none.
pub fn warnings_cell<S: AsRef<str>>(warnings: impl IntoIterator<Item = S>) -> String {
    let one_line = |w: S| {
        let text = w.as_ref().split_whitespace().collect::<Vec<_>>().join(" ");
        text.replace('|', "/")
    };
    warnings
        .into_iter()
        .map(one_line)
        .collect::<Vec<_>>()
        .join(WARNING_SEPARATOR)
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

/// The row of `variant`: its parameter values, then the metrics and
/// warnings of its summary, or empty metrics and warnings and the error
/// (on one line).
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
            let warnings = summary.get("warnings").and_then(Value::as_array);
            cells.push(warnings_cell(
                warnings.into_iter().flatten().filter_map(Value::as_str),
            ));
            cells.push(String::new());
        }
        Err(e) => {
            cells.extend(metrics.iter().map(|_| String::new()));
            cells.push(String::new());
            cells.push(e.split_whitespace().collect::<Vec<_>>().join(" "));
        }
    }
    csv_line(&cells)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A metric is the summary's number bit for bit; a missing one is
    /// empty; the warnings are one cell, each on one line; an error row has
    /// empty metrics and warnings and a one-line error.
    #[test]
    fn rows_read_the_summary() {
        let metrics = study_metrics(MetricSet::Modes, 2, &[], &[]);
        let x: f64 = 0.1 + 0.2;
        let summary = serde_json::json!({
            "frequencies_hz": [x],
            "total_link_mass_kg": 1.5e-300,
            "warnings": ["first\n  one", "a | b"],
        });
        let line = study_row(7, &["a,b".into()], Ok(&summary), &metrics);
        let text = String::from_utf8(line).unwrap();
        let rec: Vec<String> = csv::Reader::from_reader(format!("h1,h2,h3,h4,h5,h6,h7\n{text}").as_bytes())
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
        assert_eq!(rec[5], "first one | a / b");
        assert_eq!(rec[6], "");
        let quiet = serde_json::json!({"frequencies_hz": [x]});
        let line = study_row(9, &["1".into()], Ok(&quiet), &metrics);
        assert!(String::from_utf8(line).unwrap().ends_with(",,\n"));
        let line = study_row(8, &["1".into()], Err("bad\nthing  here"), &metrics);
        assert_eq!(String::from_utf8(line).unwrap(), "8,1,,,,,bad thing here\n");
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
}
