//! Derivatives of an eigenvalue and of the link masses with respect to the
//! nodal diameters, element by element (no finite differences).
//!
//! For K φ = λ M φ with φ M-normalized, dλ/dd_j = φᵀ(∂K/∂d_j − λ ∂M/∂d_j)φ.
//! Written through the energies of [`super::energy`] in square-root form,
//! at the Gauss points of the elements that touch node j:
//!
//! ```text
//! dλ/dd_j = Σ_e Σ_g w_g h [ ∂EI/∂d_j (x_g) w''(x_g)² − λ ∂m/∂d_j (x_g) y(x_g)² ] / (φᵀMφ)
//! ```
//!
//! with ∂m/∂d_a = ρπ/2 · d (1 − s), ∂EI/∂d_a = Eπ/16 · d³ (1 − s) at the
//! element's root node (s in place of 1 − s at its tip node). Lumped bodies
//! do not depend on the diameters.

use super::assembly::Model;
use super::dofs::evaluate;
use super::energy::kinetic_energy;
use super::hermite;
use super::quadrature::GAUSS6;

/// dλ/dd for every node of every link: `result[k][j]`.
pub fn eigenvalue_gradient(model: &Model, phi: &[f64], lambda: f64) -> Vec<Vec<f64>> {
    let norm = 2.0 * kinetic_energy(model, phi);
    let kin = &model.kinematics;
    model
        .arm
        .links
        .iter()
        .enumerate()
        .map(|(k, link)| {
            let h = link.element_length_m();
            let (rho, e_mod, section) = (link.density_kg_m3, link.youngs_modulus_pa, link.section);
            let p = evaluate(&kin.base_position[k], phi);
            let a = evaluate(&kin.base_angle[k], phi);
            let axial = evaluate(&kin.base_axial[k], phi);
            let mut g = vec![0.0; link.diameters_m.len()];
            for e in 0..link.elements() {
                let we = model.dofs.element_dofs(k, e).map(|i| i.map_or(0.0, |i| phi[i]));
                let (da, db) = (link.diameters_m[e], link.diameters_m[e + 1]);
                for &(s, w) in &GAUSS6 {
                    let d = da + (db - da) * s;
                    let c = hermite::curvatures(s, h);
                    let n = hermite::values(s, h);
                    let curv: f64 = (0..4).map(|j| c[j] * we[j]).sum();
                    let x = (e as f64 + s) * h;
                    let y = p + x * a + (0..4).map(|j| n[j] * we[j]).sum::<f64>();
                    // ∂(integrand)/∂d at this point, times ∂d/∂d_a = 1 − s, ∂d/∂d_b = s.
                    let dd = w
                        * h
                        * (e_mod * section.second_moment_derivative_m3(d) * curv * curv
                            - lambda * rho * section.area_derivative_m(d) * (y * y + axial * axial));
                    g[e] += dd * (1.0 - s);
                    g[e + 1] += dd * s;
                }
            }
            g.iter_mut().for_each(|v| *v /= norm);
            g
        })
        .collect()
}

/// The derivatives of the static deflection `cᵀq` (K q = F_g) with respect
/// to the nodal diameters, by the adjoint a = K⁻¹ c (K is symmetric):
///
/// ```text
/// d(cᵀq)/dd_j = aᵀ (∂F_g/∂d_j − ∂K/∂d_j q)
///             = Σ_e Σ_g w_g h [ −g ∂m/∂d_j δY_a(x_g) − ∂EI/∂d_j a''(x_g) q''(x_g) ]
/// ```
///
/// with δY_a = Y_k(a) + cos ψ_k (x A_k(a) + w_k(x; a)) the vertical
/// displacement field of a (the same field F_g is the work of, see
/// [`super::gravity_load`]). Servo springs and lumped bodies do not depend
/// on the diameters. `result[k][j]` per link and node.
pub fn static_deflection_gradient(model: &Model, g_m_s2: f64, q: &[f64], a: &[f64]) -> Vec<Vec<f64>> {
    let kin = &model.kinematics;
    model
        .arm
        .links
        .iter()
        .enumerate()
        .map(|(k, link)| {
            let h = link.element_length_m();
            let (rho, e_mod, section) = (link.density_kg_m3, link.youngs_modulus_pa, link.section);
            let (y0, angle, cos) = (
                evaluate(&kin.base_y[k], a),
                evaluate(&kin.base_angle[k], a),
                kin.cos_psi[k],
            );
            let mut grad = vec![0.0; link.diameters_m.len()];
            for e in 0..link.elements() {
                let dofs = model.dofs.element_dofs(k, e);
                let at = |v: &[f64]| dofs.map(|i| i.map_or(0.0, |i| v[i]));
                let (ae, qe) = (at(a), at(q));
                let (da, db) = (link.diameters_m[e], link.diameters_m[e + 1]);
                for &(s, w) in &GAUSS6 {
                    let d = da + (db - da) * s;
                    let c = hermite::curvatures(s, h);
                    let n = hermite::values(s, h);
                    let (curv_a, curv_q): (f64, f64) = (
                        (0..4).map(|j| c[j] * ae[j]).sum(),
                        (0..4).map(|j| c[j] * qe[j]).sum(),
                    );
                    let x = (e as f64 + s) * h;
                    let dy = y0 + cos * (x * angle + (0..4).map(|j| n[j] * ae[j]).sum::<f64>());
                    let dd = w
                        * h
                        * (-g_m_s2 * rho * section.area_derivative_m(d) * dy
                            - e_mod * section.second_moment_derivative_m3(d) * curv_a * curv_q);
                    grad[e] += dd * (1.0 - s);
                    grad[e + 1] += dd * s;
                }
            }
            grad
        })
        .collect()
}
