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
use super::dofs::{SparseRow, evaluate};
use super::energy::kinetic_energy;
use super::hermite;
use super::quadrature::GAUSS6;

/// A Gauss point of one element, where a gradient's integrand is taken.
struct GaussPoint {
    link: usize,
    element: usize,
    /// Local coordinate in [0, 1] and the element length.
    s: f64,
    h: f64,
    /// Along the link from its root, m.
    x_m: f64,
    /// The diameter there (linear inside the element).
    d: f64,
}

impl GaussPoint {
    /// The deflection w and curvature w'' of the coordinates `v` here.
    fn field(&self, model: &Model, v: &[f64]) -> (f64, f64) {
        let ve = model
            .dofs
            .element_dofs(self.link, self.element)
            .map(|i| i.map_or(0.0, |i| v[i]));
        let (n, c) = (
            hermite::values(self.s, self.h),
            hermite::curvatures(self.s, self.h),
        );
        (
            (0..4).map(|j| n[j] * ve[j]).sum(),
            (0..4).map(|j| c[j] * ve[j]).sum(),
        )
    }
}

/// Σ_e Σ_g w_g h ∂f/∂d at every Gauss point, given by `dfdd`, distributed
/// to the element's nodes by the chain rule of d = d_a (1 − s) + d_b s:
/// `result[k][j]` per link and node.
fn by_node(model: &Model, dfdd: impl Fn(&GaussPoint) -> f64) -> Vec<Vec<f64>> {
    model
        .arm
        .links
        .iter()
        .enumerate()
        .map(|(link, l)| {
            let h = l.element_length_m();
            let mut g = vec![0.0; l.diameters_m.len()];
            for element in 0..l.elements() {
                let (da, db) = (l.diameters_m[element], l.diameters_m[element + 1]);
                for &(s, w) in &GAUSS6 {
                    let point = GaussPoint {
                        link,
                        element,
                        s,
                        h,
                        x_m: (element as f64 + s) * h,
                        d: da + (db - da) * s,
                    };
                    let dd = w * h * dfdd(&point);
                    g[element] += dd * (1.0 - s);
                    g[element + 1] += dd * s;
                }
            }
            g
        })
        .collect()
}

/// dλ/dd for every node of every link: `result[k][j]`.
pub fn eigenvalue_gradient(model: &Model, phi: &[f64], lambda: f64) -> Vec<Vec<f64>> {
    let norm = 2.0 * kinetic_energy(model, phi);
    let kin = &model.kinematics;
    let rows = |r: &[SparseRow]| -> Vec<f64> { r.iter().map(|row| evaluate(row, phi)).collect() };
    let (p, a, axial) = (
        rows(&kin.base_position),
        rows(&kin.base_angle),
        rows(&kin.base_axial),
    );
    let mut g = by_node(model, |pt| {
        let link = &model.arm.links[pt.link];
        let (w, curv) = pt.field(model, phi);
        let y = p[pt.link] + pt.x_m * a[pt.link] + w;
        link.youngs_modulus_pa * link.section.second_moment_derivative_m3(pt.d) * curv * curv
            - lambda
                * link.density_kg_m3
                * link.section.area_derivative_m(pt.d)
                * (y * y + axial[pt.link] * axial[pt.link])
    });
    g.iter_mut().flatten().for_each(|v| *v /= norm);
    g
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
    let rows = |r: &[SparseRow]| -> Vec<f64> { r.iter().map(|row| evaluate(row, a)).collect() };
    let (y0, angle) = (rows(&kin.base_y), rows(&kin.base_angle));
    by_node(model, |pt| {
        let link = &model.arm.links[pt.link];
        let ((wa, curv_a), (_, curv_q)) = (pt.field(model, a), pt.field(model, q));
        let dy = y0[pt.link] + kin.cos_psi[pt.link] * (pt.x_m * angle[pt.link] + wa);
        -g_m_s2 * link.density_kg_m3 * link.section.area_derivative_m(pt.d) * dy
            - link.youngs_modulus_pa * link.section.second_moment_derivative_m3(pt.d) * curv_a * curv_q
    })
}
