//! The generalized force of gravity in the linear model (docs/model.md,
//! "Gravity"): g along −Y of the base frame, at the pose.
//!
//! A point of link k at x moves along Y by δY = Y_k + cos ψ_k (x A_k +
//! w_k(x)), Y_k the base's Y displacement (rows of [`Kinematics`]), so
//! F = −g (Σ_k ∫ m ∂δY/∂q dx + Σ bodies m ∂δY/∂q). The element integrals
//! ∫ m [1, x, N_i] dx are the first row of the element mass matrix.

use super::assembly::Model;
use super::element::element_matrices;

/// F_g, one entry per coordinate, for gravity `g_m_s2` (≥ 0).
pub fn gravity_load(model: &Model, g_m_s2: f64) -> Vec<f64> {
    let kin = &model.kinematics;
    let mut f = vec![0.0; model.len()];
    let mut add = |row: &[(usize, f64)], c: f64| {
        for &(i, v) in row {
            f[i] -= g_m_s2 * c * v;
        }
    };
    for (k, link) in model.arm.links.iter().enumerate() {
        let cos = kin.cos_psi[k];
        for e in 0..link.elements() {
            let first = element_matrices(link, e).mass[0];
            add(&kin.base_y[k], first[0]);
            add(&kin.base_angle[k], cos * first[1]);
            for (j, dof) in model.dofs.element_dofs(k, e).iter().enumerate() {
                if let Some(i) = dof {
                    add(&[(*i, 1.0)], cos * first[2 + j]);
                }
            }
        }
    }
    for (k, joint) in model.arm.joints.iter().enumerate() {
        add(&kin.base_y[k + 1], joint.mass_kg);
    }
    add(&kin.tip_y, model.arm.payload.mass_kg);
    f
}
