//! The displacement field of a configuration q at a point of a link:
//! w_k(x) (flexural, moving frame) and y_k(x) = P_k + x A_k + w_k(x)
//! (absolute lateral, linearized).

use super::assembly::Model;
use super::dofs::{SparseRow, evaluate};
use super::hermite;

/// Deflection at one point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Deflection {
    /// Flexural deflection in the link's moving frame, m.
    pub w_m: f64,
    /// Absolute lateral position (Y), m.
    pub y_m: f64,
}

/// The field of `q` at `x_m` ∈ [0, L_k] along link `k`.
pub fn deflection(model: &Model, q: &[f64], k: usize, x_m: f64) -> Deflection {
    let link = &model.arm.links[k];
    let h = link.element_length_m();
    let e = ((x_m / h).floor() as usize).min(link.elements() - 1);
    let s = (x_m / h - e as f64).clamp(0.0, 1.0);
    let n = hermite::values(s, h);
    let dofs = model.dofs.element_dofs(k, e);
    let w_m: f64 = (0..4).map(|j| dofs[j].map_or(0.0, |i| n[j] * q[i])).sum();
    let kin = &model.kinematics;
    let y_m = evaluate(&kin.base_position[k], q) + x_m * evaluate(&kin.base_angle[k], q) + w_m;
    Deflection { w_m, y_m }
}

/// The curvature w_k''(x) of `q` in element `e` of link `k` at local
/// coordinate `s` ∈ [0, 1] (linear inside an element, discontinuous
/// between elements: the Hermite elements are C¹).
pub fn curvature(model: &Model, q: &[f64], k: usize, e: usize, s: f64) -> f64 {
    let c = hermite::curvatures(s, model.arm.links[k].element_length_m());
    let dofs = model.dofs.element_dofs(k, e);
    (0..4).map(|j| dofs[j].map_or(0.0, |i| c[j] * q[i])).sum()
}

/// A point where the bending stress is sampled: one end of one element
/// (interior nodes twice: w'' jumps between elements).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StressPoint {
    /// 0-based link.
    pub link: usize,
    pub x_m: f64,
}

/// The outer-fibre bending stress σ = M c / I = E c w'' (c = d/2, the
/// outer radius, for solid rods and tubes alike) at both ends of every
/// element, as rows over q, with where each row is.
pub fn stress_rows(model: &Model) -> (Vec<StressPoint>, Vec<SparseRow>) {
    let mut points = Vec::new();
    let mut rows = Vec::new();
    for (k, link) in model.arm.links.iter().enumerate() {
        let h = link.element_length_m();
        for e in 0..link.elements() {
            let dofs = model.dofs.element_dofs(k, e);
            for (s, node) in [(0.0, e), (1.0, e + 1)] {
                let scale = link.youngs_modulus_pa * 0.5 * link.diameters_m[node];
                let c = hermite::curvatures(s, h);
                rows.push(
                    (0..4)
                        .filter_map(|j| dofs[j].map(|i| (i, scale * c[j])))
                        .collect(),
                );
                points.push(StressPoint {
                    link: k,
                    x_m: node as f64 * h,
                });
            }
        }
    }
    (points, rows)
}
