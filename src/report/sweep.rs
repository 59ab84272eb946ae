//! Results of a parametric sweep: `sweep.csv` (one row per value) and the
//! plot of the metrics against a numeric swept value. The overlays of the
//! responses are [`super::response_figure`] with one curve per value.

use super::plot::{Figure, Panel, Series};
use super::table::Table;
use crate::analysis::ResponseMetrics;

/// One run of the sweep as the report sees it.
#[derive(Debug, Clone)]
pub struct SweepRow {
    /// The swept value as written.
    pub value: String,
    /// The value as a number, for numeric sweeps.
    pub number: Option<f64>,
    pub fundamental_hz: f64,
    pub metrics: ResponseMetrics,
}

/// `value, fundamental_hz, final_theta1_rad, …, peak_theta1_rad, …,
/// residual_peak_tip1_m, …, residual_rms_tip1_m, …`.
pub fn sweep_table(rows: &[SweepRow]) -> String {
    let n = rows.first().map_or(0, |r| r.metrics.final_theta_rad.len());
    let mut header = vec!["value".to_string(), "fundamental_hz".to_string()];
    header.extend((1..=n).map(|k| format!("final_theta{k}_rad")));
    header.extend((1..=n).map(|k| format!("peak_theta{k}_rad")));
    header.extend((1..=n).map(|k| format!("residual_peak_tip{k}_m")));
    header.extend((1..=n).map(|k| format!("residual_rms_tip{k}_m")));
    let mut t = Table::new(&header);
    for r in rows {
        let m = &r.metrics;
        let mut row = vec![r.value.clone(), r.fundamental_hz.to_string()];
        row.extend(m.final_theta_rad.iter().map(f64::to_string));
        row.extend(m.peak_theta_rad.iter().map(f64::to_string));
        row.extend(m.residual.iter().map(|x| x.peak_m.to_string()));
        row.extend(m.residual.iter().map(|x| x.rms_m.to_string()));
        t.row(&row);
    }
    t.into_string()
}

/// Metrics against the swept value (numeric sweeps).
pub fn metrics_figure(title: &str, parameter: &str, rows: &[SweepRow]) -> Figure {
    let n = rows.first().map_or(0, |r| r.metrics.final_theta_rad.len());
    let points =
        |f: &dyn Fn(&SweepRow) -> f64| rows.iter().filter_map(|r| r.number.map(|x| (x, f(r)))).collect();
    let per = |name: &str, f: &dyn Fn(&SweepRow, usize) -> f64| -> Vec<Series> {
        (0..n)
            .map(|k| Series {
                label: format!("{name}{}", k + 1),
                points: points(&|r| f(r, k)),
            })
            .collect()
    };
    let panel = |title: &str, y_label: &str, series: Vec<Series>| Panel {
        title: title.into(),
        x_label: parameter.into(),
        y_label: y_label.into(),
        series,
    };
    Figure {
        title: format!("{title}: metrics against {parameter}"),
        columns: 2,
        panels: vec![
            panel(
                "fundamental frequency",
                "f1 (Hz)",
                vec![Series {
                    label: String::new(),
                    points: points(&|r| r.fundamental_hz),
                }],
            ),
            panel(
                "final angles",
                "θ (rad)",
                per("θ", &|r, k| r.metrics.final_theta_rad[k]),
            ),
            panel(
                "residual vibration peak",
                "max |w| (m)",
                per("tip ", &|r, k| r.metrics.residual[k].peak_m),
            ),
            panel(
                "residual vibration RMS",
                "RMS w (m)",
                per("tip ", &|r, k| r.metrics.residual[k].rms_m),
            ),
        ],
    }
}
