//! Results of `flexarm static`: `deflection.csv`, the `static` block of
//! `summary.json` and the deflection and stress figure.

use serde::Serialize;

use crate::analysis::Statics;

use super::plot::{Axis, Figure, Panel, Series};
use super::table::Table;

/// `deflection.csv`: `link, x_m, w_m, slope_rad, moment_nm, stress_pa`
/// at both ends of every element (links 1-based).
pub fn deflection_table(s: &Statics) -> String {
    let mut t = Table::new(&["link", "x_m", "w_m", "slope_rad", "moment_nm", "stress_pa"]);
    for p in &s.points {
        let numbers = [p.x_m, p.w_m, p.slope_rad, p.moment_nm, p.stress_pa];
        let mut cells = vec![(p.link + 1).to_string()];
        // `{:?}` of an f64 is its shortest round-trip form.
        cells.extend(numbers.iter().map(|v| format!("{v:?}")));
        t.row(&cells);
    }
    t.into_string()
}

/// The largest |σ| of one link.
#[derive(Debug, Clone, Serialize)]
pub struct PeakStress {
    /// 1-based.
    pub link: usize,
    /// Signed like the moment (see `deflection.csv`).
    pub stress_pa: f64,
    pub x_m: f64,
    /// yield strength / |σ|, where the link's yield strength is given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub safety_factor: Option<f64>,
}

/// The `static` block of `summary.json`.
#[derive(Debug, Clone, Serialize)]
pub struct StaticSummary {
    pub gravity_m_s2: f64,
    /// w_k(L_k) in each link's frame.
    pub tip_deflection_m: Vec<f64>,
    /// θ_k at equilibrium: a servo's sag, 0 for locked or clamped ones.
    pub theta_rad: Vec<f64>,
    pub peak_stress: Vec<PeakStress>,
}

impl StaticSummary {
    /// `yield_pa[k]`: link k's yield strength, if given.
    pub fn new(s: &Statics, gravity_m_s2: f64, yield_pa: &[Option<f64>]) -> Self {
        let links = s.tip_deflection_m.len();
        Self {
            gravity_m_s2,
            tip_deflection_m: s.tip_deflection_m.clone(),
            theta_rad: s.theta_rad.clone(),
            peak_stress: (0..links)
                .filter_map(|k| s.peak_stress(k))
                .map(|p| PeakStress {
                    link: p.link + 1,
                    stress_pa: p.stress_pa,
                    x_m: p.x_m,
                    safety_factor: yield_pa
                        .get(p.link)
                        .copied()
                        .flatten()
                        .map(|y| y / p.stress_pa.abs()),
                })
                .collect(),
        }
    }
}

/// Deflection w and stress σ along each link.
pub fn statics_figure(title: &str, s: &Statics) -> Figure {
    let links = s.tip_deflection_m.len();
    let series = |value: fn(&crate::analysis::StaticPoint) -> f64| -> Vec<Series> {
        (0..links)
            .map(|k| {
                Series::line(
                    format!("link {}", k + 1),
                    s.points
                        .iter()
                        .filter(|p| p.link == k)
                        .map(|p| (p.x_m, value(p)))
                        .collect(),
                )
            })
            .collect()
    };
    let x = || Axis::new("position along the link x", "m");
    Figure {
        title: format!("{title}: static equilibrium under gravity"),
        columns: 2,
        panels: vec![
            Panel {
                title: "deflection in each link's frame".into(),
                x: x(),
                y: Axis::new("w", "m"),
                series: series(|p| p.w_m),
                guides: vec![],
            },
            Panel {
                title: "bending stress at the outer fibre".into(),
                x: x(),
                y: Axis::new("σ", "Pa"),
                series: series(|p| p.stress_pa),
                guides: vec![],
            },
        ],
    }
}
