//! Results of a shape optimization: the `optimization` block of the
//! summary, `history.csv`, `shape.svg`.

use serde::Serialize;

use super::plot::{Axis, Curve, Figure, Guide, Panel, Series};
use super::table::Table;
use crate::analysis::ResponseMetrics;
use crate::optimize::{
    IterationRecord, Objective, OptimizationOutcome, OptimizationSettings, ParetoPoint, status_name,
};

/// Responses of the initial and the optimized design.
#[derive(Debug, Clone, Serialize)]
pub struct Comparison {
    pub initial: ResponseMetrics,
    pub optimized: ResponseMetrics,
}

/// `summary.json` → `optimization`.
#[derive(Debug, Clone, Serialize)]
pub struct OptimizationSummary {
    /// `max-fundamental` or `min-mass`.
    pub objective: &'static str,
    /// min-mass: the frequency the lowest fundamental must reach.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fundamental_min_hz: Option<f64>,
    /// With `static_tip_deflection_max_m`: the last tip's static deflection
    /// under gravity, initial and optimized, and the limit.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub static_tip_deflection_m: Option<StaticDeflection>,
    /// A requirement the optimized design misses (the run exits 1).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub unmet: Option<String>,
    /// Designed links, 1-based.
    pub links: Vec<usize>,
    pub initial_fundamental_hz: f64,
    pub optimized_fundamental_hz: f64,
    pub gain: f64,
    pub initial_mass_kg: Vec<f64>,
    pub optimized_mass_kg: Vec<f64>,
    pub iterations: u64,
    pub termination: String,
    /// Set when the subproblem solver failed (the run exits 1).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub solver_failure: Option<String>,
    /// Present when the run stopped at `max_iterations`, or the start was projected.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
    /// Optimized nodal diameters, one list per designed link.
    pub diameters_m: Vec<Vec<f64>>,
    pub comparison: Comparison,
}

/// The deflection block of a constrained optimization.
#[derive(Debug, Clone, Serialize)]
pub struct StaticDeflection {
    pub initial: f64,
    pub optimized: f64,
    pub max: f64,
}

impl OptimizationSummary {
    pub fn new(out: &OptimizationOutcome, settings: &OptimizationSettings, comparison: Comparison) -> Self {
        let mut warnings = Vec::new();
        if out.hit_max_iterations {
            warnings.push(format!(
                "stopped at max_iterations = {} before converging",
                out.iterations
            ));
        }
        warnings.extend(out.start_note.clone());
        Self {
            objective: match out.objective {
                Objective::MaxFundamental => "max-fundamental",
                Objective::MinMass { .. } => "min-mass",
            },
            fundamental_min_hz: match out.objective {
                Objective::MinMass { fundamental_min_hz } => Some(fundamental_min_hz),
                Objective::MaxFundamental => None,
            },
            static_tip_deflection_m: out.static_tip_deflection_m.zip(settings.static_limit).map(
                |((initial, optimized), limit)| StaticDeflection {
                    initial,
                    optimized,
                    max: limit.tip_deflection_max_m,
                },
            ),
            unmet: out.unmet.clone(),
            links: out.links.iter().map(|k| k + 1).collect(),
            initial_fundamental_hz: out.initial_fundamental_hz,
            optimized_fundamental_hz: out.optimized_fundamental_hz,
            gain: out.gain(),
            initial_mass_kg: out.initial_mass_kg.clone(),
            optimized_mass_kg: out.optimized_mass_kg.clone(),
            iterations: out.iterations,
            termination: out.termination.clone(),
            solver_failure: out.solver_failure.clone(),
            warnings,
            diameters_m: out
                .links
                .iter()
                .map(|&k| out.optimized_arm.links[k].diameters_m.clone())
                .collect(),
            comparison,
        }
    }
}

/// `profile.csv`: the optimized shape as a table for CAD, `link, x_m,
/// outer_diameter_m` at every node of every designed link (links
/// 1-based; the diameter is linear between nodes).
pub fn profile_table(out: &OptimizationOutcome) -> String {
    let mut t = Table::new(&["link", "x_m", "outer_diameter_m"]);
    for &k in &out.links {
        let link = &out.optimized_arm.links[k];
        let h = link.element_length_m();
        for (j, d) in link.diameters_m.iter().enumerate() {
            // `{:?}` of an f64 is its shortest round-trip form.
            t.row(&[
                (k + 1).to_string(),
                format!("{:?}", j as f64 * h),
                format!("{d:?}"),
            ]);
        }
    }
    t.into_string()
}

/// `iteration, f1_hz, …, fm_hz, mass1_kg, …, max_violation, move_limit,
/// step_norm, subproblem, accepted, mode_order`.
pub fn history_table(records: &[IterationRecord]) -> String {
    let modes = records.first().map_or(0, |r| r.frequencies_hz.len());
    let links = records.first().map_or(0, |r| r.masses_kg.len());
    let mut header = vec!["iteration".to_string()];
    header.extend((1..=modes).map(|i| format!("f{i}_hz")));
    header.extend((1..=links).map(|k| format!("mass{k}_kg")));
    header.extend(
        [
            "max_violation",
            "move_limit",
            "step_norm",
            "subproblem",
            "accepted",
            "mode_order",
        ]
        .map(String::from),
    );
    let mut t = Table::new(&header);
    for r in records {
        let mut row = vec![r.iteration.to_string()];
        row.extend(r.frequencies_hz.iter().map(f64::to_string));
        row.extend(r.masses_kg.iter().map(f64::to_string));
        row.extend([
            r.mass_violation.to_string(),
            r.move_limit.to_string(),
            r.step_norm.to_string(),
            r.subproblem
                .map_or(if r.iteration == 0 { "start" } else { "not set up" }, status_name)
                .to_string(),
            r.accepted.to_string(),
            r.mode_order.clone(),
        ]);
        t.row(&row);
    }
    t.into_string()
}

/// Diameter along each designed link, initial vs optimized, with the
/// diameter bounds `(min, max)` of the optimization.
pub fn shape_figure(title: &str, out: &OptimizationOutcome, bounds_m: (f64, f64)) -> Figure {
    let panels = out
        .links
        .iter()
        .map(|&k| {
            let curve = |label: &str, d: &[f64], length: f64| {
                Series::line(
                    label,
                    d.iter()
                        .enumerate()
                        .map(|(j, &v)| (length * j as f64 / (d.len() - 1) as f64, v))
                        .collect(),
                )
            };
            let (a, b) = (&out.initial_arm.links[k], &out.optimized_arm.links[k]);
            let bound = |value: f64, label: &str| Guide {
                vertical: false,
                value,
                label: label.into(),
            };
            Panel {
                title: format!("link {}", k + 1),
                x: Axis::new("position along the link x", "m"),
                y: Axis::new("diameter d", "m"),
                series: vec![
                    curve("initial", &a.diameters_m, a.length_m),
                    curve("optimized", &b.diameters_m, b.length_m),
                ],
                guides: vec![
                    bound(bounds_m.0, "diameter_min_m"),
                    bound(bounds_m.1, "diameter_max_m"),
                ],
            }
        })
        .collect();
    Figure {
        title: format!(
            "{title}: link shape, f1 {:.4} → {:.4} Hz (×{:.4})",
            out.initial_fundamental_hz,
            out.optimized_fundamental_hz,
            out.gain()
        ),
        columns: out.links.len().clamp(1, 3),
        panels,
    }
}

/// `pareto.csv`: `mass_kg, mass_ratio, fundamental_hz, iterations, termination`.
pub fn pareto_table(front: &[ParetoPoint]) -> String {
    let mut t = Table::new(&[
        "mass_kg",
        "mass_ratio",
        "fundamental_hz",
        "iterations",
        "termination",
    ]);
    for p in front {
        t.row(&[
            p.mass_kg.to_string(),
            p.mass_ratio.to_string(),
            p.fundamental_hz.to_string(),
            p.iterations.to_string(),
            p.termination.clone(),
        ]);
    }
    t.into_string()
}

/// `pareto.svg`: the best fundamental frequency against the designed mass.
pub fn pareto_figure(title: &str, front: &[ParetoPoint]) -> Figure {
    let points: Vec<(f64, f64)> = front.iter().map(|p| (p.mass_kg, p.fundamental_hz)).collect();
    Figure {
        title: format!("{title}: Pareto front"),
        columns: 1,
        panels: vec![Panel {
            title: "best fundamental frequency against link mass".into(),
            x: Axis::new("designed mass", "kg"),
            y: Axis::new("f1", "Hz"),
            series: vec![Series {
                label: String::new(),
                curve: Curve::Points(points),
            }],
            guides: vec![],
        }],
    }
}
