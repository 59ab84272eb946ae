//! Results of a parametric sweep: `sweep.csv` (one row per value) and the
//! plot of the metrics against a numeric swept value. The overlays of the
//! responses are [`super::response_figure`] with one curve per value.

use super::plot::{Axis, Curve, Figure, Panel, Series};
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
    /// The second natural frequency, if the model has one.
    pub second_hz: Option<f64>,
    pub metrics: ResponseMetrics,
    /// For sweeps of optimizations: the design's fundamental frequency
    /// before and after, and their ratio (the metrics are the optimized
    /// design's response).
    pub optimization: Option<SweptOptimization>,
    /// The run's warnings.
    pub warnings: Vec<String>,
}

/// One optimization of a sweep.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct SweptOptimization {
    pub initial_fundamental_hz: f64,
    pub optimized_fundamental_hz: f64,
    pub gain: f64,
}

/// `value, fundamental_hz, second_hz, final_theta1_rad, …, peak_theta1_rad, …,
/// residual_peak_tip1_m, …, residual_rms_tip1_m, …, settling_time_tip1_s,
/// …`, then `tracking_error_maxK_rad` of each actuator with a move; a
/// sweep of optimizations has `initial_fundamental_hz,
/// optimized_fundamental_hz, gain` after `value`; last the run's
/// `warnings` ([`super::warnings_cell`]).
pub fn sweep_table(rows: &[SweepRow]) -> String {
    let n = rows.first().map_or(0, |r| r.metrics.final_theta_rad.len());
    let optimized = rows.first().is_some_and(|r| r.optimization.is_some());
    let mut header = vec!["value".to_string()];
    if optimized {
        header.extend(["initial_fundamental_hz", "optimized_fundamental_hz", "gain"].map(String::from));
    }
    header.extend(["fundamental_hz".to_string(), "second_hz".to_string()]);
    header.extend((1..=n).map(|k| format!("final_theta{k}_rad")));
    header.extend((1..=n).map(|k| format!("peak_theta{k}_rad")));
    header.extend((1..=n).map(|k| format!("residual_peak_tip{k}_m")));
    header.extend((1..=n).map(|k| format!("residual_rms_tip{k}_m")));
    header.extend((1..=n).map(|k| format!("settling_time_tip{k}_s")));
    let tracked: Vec<usize> = rows
        .first()
        .map(|r| {
            (0..r.metrics.tracking_error_rad.len())
                .filter(|&k| r.metrics.tracking_error_rad[k].is_some())
                .collect()
        })
        .unwrap_or_default();
    header.extend(tracked.iter().map(|k| format!("tracking_error_max{}_rad", k + 1)));
    header.push("warnings".into());
    let mut t = Table::new(&header);
    for r in rows {
        let m = &r.metrics;
        let mut row = vec![r.value.clone()];
        if let Some(o) = &r.optimization {
            row.extend([o.initial_fundamental_hz, o.optimized_fundamental_hz, o.gain].map(|x| x.to_string()));
        }
        row.extend([
            r.fundamental_hz.to_string(),
            r.second_hz.map_or(String::new(), |f| f.to_string()),
        ]);
        row.extend(m.final_theta_rad.iter().map(f64::to_string));
        row.extend(m.peak_theta_rad.iter().map(f64::to_string));
        // Empty without a residual window (the run ends before the excitation).
        let cell = |x: Option<f64>| x.map_or(String::new(), |v| v.to_string());
        row.extend(m.residual.iter().map(|x| cell(x.peak_m)));
        row.extend(m.residual.iter().map(|x| cell(x.rms_m)));
        // Empty when the tip has not settled by the end of the run.
        row.extend(
            m.residual
                .iter()
                .map(|x| x.settling_time_s.map_or(String::new(), |v| v.to_string())),
        );
        row.extend(tracked.iter().map(|&k| {
            m.tracking_error_rad
                .get(k)
                .copied()
                .flatten()
                .map_or(String::new(), |e| e.max_rad.to_string())
        }));
        row.push(super::warnings_cell(&r.warnings));
        t.row(&row);
    }
    t.into_string()
}

/// Metrics against the swept value (numeric sweeps), each run a marked point.
pub fn metrics_figure(title: &str, parameter: &str, rows: &[SweepRow]) -> Figure {
    let n = rows.first().map_or(0, |r| r.metrics.final_theta_rad.len());
    let points =
        |f: &dyn Fn(&SweepRow) -> f64| rows.iter().filter_map(|r| r.number.map(|x| (x, f(r)))).collect();
    let per = |name: &str, f: &dyn Fn(&SweepRow, usize) -> f64| -> Vec<Series> {
        (0..n)
            .map(|k| Series {
                label: format!("{name}{}", k + 1),
                curve: Curve::Points(points(&|r| f(r, k))),
            })
            .collect()
    };
    let x = || Axis::new(parameter, unit_of(parameter));
    let panel = |title: &str, y: Axis, series: Vec<Series>| Panel {
        title: title.into(),
        x: x(),
        y,
        series,
        guides: vec![],
    };
    Figure {
        title: format!("{title}: metrics against {parameter}"),
        columns: 2,
        panels: vec![
            panel(
                "fundamental frequency",
                Axis::new("f1", "Hz"),
                vec![Series {
                    label: String::new(),
                    curve: Curve::Points(points(&|r| r.fundamental_hz)),
                }],
            ),
            panel(
                "final angles",
                Axis::new("θ", "rad"),
                per("θ", &|r, k| r.metrics.final_theta_rad[k]),
            ),
            panel(
                "residual vibration peak",
                Axis::new("max |w|", "m"),
                per("tip ", &|r, k| r.metrics.residual[k].peak_m.unwrap_or(f64::NAN)),
            ),
            panel(
                "residual vibration RMS",
                Axis::new("RMS w", "m"),
                per("tip ", &|r, k| r.metrics.residual[k].rms_m.unwrap_or(f64::NAN)),
            ),
        ],
    }
}

/// The SI unit a key's suffix names (`_m` → m, `_nm` → N·m, …); `-` for
/// ratios, counts and text.
pub fn unit_of(key: &str) -> &'static str {
    let last = key.rsplit(['.', '_']).next().unwrap_or("");
    match last {
        "m" => "m",
        "s" => "s",
        "kg" => "kg",
        "m2" => "kg·m²",
        "nm" => "N·m",
        "pa" => "Pa",
        "m3" => "kg/m³",
        "hz" => "Hz",
        "rad" => "rad",
        _ => "-",
    }
}
