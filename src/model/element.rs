//! Element integrals of one link element.
//!
//! Inside link k, y(x) = P + x A + Σ N_j(s) w_j with the element's Hermite
//! DOFs w_j, so with u(x) = [1, x, N_1, …, N_4]:
//!
//! ```text
//! mass      m_e = ∫ m(x) u uᵀ dx              (6 × 6, over [P, A, w_e])
//! stiffness k_e = ∫ EI(x) N''ᵀ N'' dx          (4 × 4, over w_e)
//! ```
//!
//! with m = ρA(d), EI = E I(d) of the link's section and d linear from
//! d_a to d_b.

use super::arm::Link;
use super::hermite;
use super::quadrature::GAUSS6;

/// Integrals of one element.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ElementMatrices {
    pub mass: [[f64; 6]; 6],
    pub stiffness: [[f64; 4]; 4],
}

/// The integrals of element `e` of `link`.
pub fn element_matrices(link: &Link, e: usize) -> ElementMatrices {
    let h = link.element_length_m();
    let x_a = e as f64 * h;
    let (d_a, d_b) = (link.diameters_m[e], link.diameters_m[e + 1]);
    let (rho, e, section) = (link.density_kg_m3, link.youngs_modulus_pa, link.section);
    let mut out = ElementMatrices {
        mass: [[0.0; 6]; 6],
        stiffness: [[0.0; 4]; 4],
    };
    for &(s, w) in &GAUSS6 {
        let d = d_a + (d_b - d_a) * s;
        let (m, ei) = (section.mass_per_length(rho, d), section.bending_stiffness(e, d));
        let n = hermite::values(s, h);
        let u = [1.0, x_a + s * h, n[0], n[1], n[2], n[3]];
        let c = hermite::curvatures(s, h);
        let wm = w * h * m;
        let wk = w * h * ei;
        for a in 0..6 {
            for b in 0..6 {
                out.mass[a][b] += wm * u[a] * u[b];
            }
        }
        for a in 0..4 {
            for b in 0..4 {
                out.stiffness[a][b] += wk * c[a] * c[b];
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// For a uniform element the Hermite stiffness is the textbook
    /// EI/h³ [[12, 6h, −12, 6h], …] and the flexural mass block is
    /// mh/420 [[156, 22h, 54, −13h], …] (Przemieniecki 1968).
    #[test]
    fn uniform_element_matches_textbook_matrices() {
        let link = Link::uniform(2.0, 4, 7.0e10, 2700.0, 0.02);
        let h: f64 = 0.5;
        let ei = 7.0e10 * PI * 0.02f64.powi(4) / 64.0;
        let m = 2700.0 * PI * 0.02f64.powi(2) / 4.0;
        let k_ref = [
            [12.0, 6.0 * h, -12.0, 6.0 * h],
            [6.0 * h, 4.0 * h * h, -6.0 * h, 2.0 * h * h],
            [-12.0, -6.0 * h, 12.0, -6.0 * h],
            [6.0 * h, 2.0 * h * h, -6.0 * h, 4.0 * h * h],
        ];
        let m_ref = [
            [156.0, 22.0 * h, 54.0, -13.0 * h],
            [22.0 * h, 4.0 * h * h, 13.0 * h, -3.0 * h * h],
            [54.0, 13.0 * h, 156.0, -22.0 * h],
            [-13.0 * h, -3.0 * h * h, -22.0 * h, 4.0 * h * h],
        ];
        let el = element_matrices(&link, 1);
        for a in 0..4 {
            for b in 0..4 {
                let k = ei / h.powi(3) * k_ref[a][b];
                let mm = m * h / 420.0 * m_ref[a][b];
                // Roundoff of a 6-point sum: 1e-12 relative to the largest entry.
                assert!((el.stiffness[a][b] - k).abs() < 1e-12 * ei / h.powi(3) * 12.0);
                assert!((el.mass[a + 2][b + 2] - mm).abs() < 1e-12 * m * h);
            }
        }
    }
}
