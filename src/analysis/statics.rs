//! Static equilibrium under gravity with the drives holding (docs/model.md,
//! "Statics"): K q = F_g at the pose, servos as torsional springs, locked
//! joints rigid. Along every link: deflection, slope, bending moment
//! M = EI w'' and stress σ = M c / I = E c w'' with c the outer radius, at
//! both ends of every element (w'' is linear inside an element and jumps
//! between elements).

use crate::model::{Model, curvature, gravity_load};

/// Why there is no static equilibrium.
#[derive(Debug, thiserror::Error)]
pub enum StaticError {
    #[error("the stiffness matrix is singular: a free drive cannot hold the arm (make it servo or locked)")]
    Unheld,
    #[error("the static solution is not finite (the model's numbers overflow double precision)")]
    NonFinite,
}

/// The state at one end of one element.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StaticPoint {
    /// 0-based link.
    pub link: usize,
    pub x_m: f64,
    /// Deflection in the link's frame, m.
    pub w_m: f64,
    pub slope_rad: f64,
    /// M = EI w'' (positive where the link curves towards +w).
    pub moment_nm: f64,
    /// σ = M c / I at the outer fibre, signed like M (positive: the +w
    /// side is in compression).
    pub stress_pa: f64,
}

/// The equilibrium and what it means for the arm.
#[derive(Debug, Clone, PartialEq)]
pub struct Statics {
    /// The coordinates at equilibrium.
    pub q: Vec<f64>,
    /// Along every link, element ends in order (interior nodes twice).
    pub points: Vec<StaticPoint>,
    /// w_k(L_k), one per link.
    pub tip_deflection_m: Vec<f64>,
    /// θ_k: a servo's sag (0 where the coordinate is locked or removed).
    pub theta_rad: Vec<f64>,
}

impl Statics {
    /// The point of largest |σ| on `link`.
    pub fn peak_stress(&self, link: usize) -> Option<&StaticPoint> {
        self.points
            .iter()
            .filter(|p| p.link == link)
            .max_by(|a, b| a.stress_pa.abs().total_cmp(&b.stress_pa.abs()))
    }
}

/// The equilibrium of `model` under gravity `g_m_s2` along −Y, its drives
/// holding by their springs and brakes alone.
pub fn solve_statics(model: &Model, g_m_s2: f64) -> Result<Statics, StaticError> {
    solve_statics_under(model, &gravity_load(model, g_m_s2))
}

/// The equilibrium K q = f of `model` under the constant load `f` over q:
/// F_g, or [`super::Loads::static_load`], which adds the weight the servos
/// with feed-forward hold.
pub fn solve_statics_under(model: &Model, f: &[f64]) -> Result<Statics, StaticError> {
    let factor = model.stiffness.cholesky().ok_or(StaticError::Unheld)?;
    let q = factor.solve(f);
    if !q.iter().all(|v| v.is_finite()) {
        return Err(StaticError::NonFinite);
    }
    let mut points = Vec::new();
    for (k, link) in model.arm.links.iter().enumerate() {
        let h = link.element_length_m();
        let node = |j: usize| -> (f64, f64) {
            match j {
                0 => (0.0, 0.0),
                _ => {
                    let i = model.dofs.first_nodal[k] + 2 * (j - 1);
                    (q[i], q[i + 1])
                }
            }
        };
        for e in 0..link.elements() {
            for (s, j) in [(0.0, e), (1.0, e + 1)] {
                let d = link.diameters_m[j];
                let kappa = curvature(model, &q, k, e, s);
                let (w_m, slope_rad) = node(j);
                points.push(StaticPoint {
                    link: k,
                    x_m: j as f64 * h,
                    w_m,
                    slope_rad,
                    moment_nm: link.section.bending_stiffness(link.youngs_modulus_pa, d) * kappa,
                    stress_pa: link.youngs_modulus_pa * 0.5 * d * kappa,
                });
            }
        }
    }
    let tip_deflection_m = (0..model.arm.links.len())
        .map(|k| q[model.dofs.tip_deflection(k)])
        .collect();
    let theta_rad = model.dofs.theta.iter().map(|t| t.map_or(0.0, |i| q[i])).collect();
    Ok(Statics {
        q,
        points,
        tip_deflection_m,
        theta_rad,
    })
}
