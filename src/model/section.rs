//! Cross-sections of a link (docs/model.md, "Sections"): a solid circular
//! rod or a tube of constant wall, both described by the outer diameter d
//! (the design variable).
//!
//! ```text
//! solid  A = π d²/4,                I = π d⁴/64
//! tube   A = π (d² − (d−2t)²)/4,    I = π (d⁴ − (d−2t)⁴)/64     (= π t (d − t) for A)
//! ```

use std::f64::consts::PI;

/// The cross-section along a link.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub enum Section {
    #[default]
    Solid,
    /// A hollow circular tube with constant wall thickness (m).
    Tube { wall_m: f64 },
}

impl Section {
    /// Inner diameter at outer diameter `d` (0 for a solid rod).
    fn inner(self, d: f64) -> f64 {
        match self {
            Section::Solid => 0.0,
            Section::Tube { wall_m } => d - 2.0 * wall_m,
        }
    }

    /// Area A(d), m².
    pub fn area_m2(self, d: f64) -> f64 {
        match self {
            Section::Solid => PI / 4.0 * d * d,
            Section::Tube { wall_m } => PI * wall_m * (d - wall_m),
        }
    }

    /// dA/dd, m.
    pub fn area_derivative_m(self, d: f64) -> f64 {
        match self {
            Section::Solid => PI / 2.0 * d,
            Section::Tube { wall_m } => PI * wall_m,
        }
    }

    /// Mass per length ρA(d), kg/m; for the solid rod in the order
    /// (ρπ/4)·d·d, the rounding the fine-mesh accuracy was measured with.
    pub fn mass_per_length(self, density_kg_m3: f64, d: f64) -> f64 {
        match self {
            Section::Solid => density_kg_m3 * PI / 4.0 * d * d,
            Section::Tube { .. } => density_kg_m3 * self.area_m2(d),
        }
    }

    /// Bending stiffness E I(d), N·m²; for the solid rod (Eπ/64)·d⁴.
    pub fn bending_stiffness(self, youngs_modulus_pa: f64, d: f64) -> f64 {
        match self {
            Section::Solid => youngs_modulus_pa * PI / 64.0 * d.powi(4),
            Section::Tube { .. } => youngs_modulus_pa * self.second_moment_m4(d),
        }
    }

    /// Second moment of area I(d), m⁴.
    pub fn second_moment_m4(self, d: f64) -> f64 {
        PI / 64.0 * (d.powi(4) - self.inner(d).powi(4))
    }

    /// dI/dd, m³ (the wall is fixed: d(inner)/dd = 1).
    pub fn second_moment_derivative_m3(self, d: f64) -> f64 {
        PI / 16.0 * (d.powi(3) - self.inner(d).powi(3))
    }

    /// ∫₀ʰ A(d(x)) dx for d linear from `da` to `db`, exact (A is at most
    /// quadratic in d), and its derivatives in `da` and `db`.
    pub fn element_volume_m3(self, h: f64, da: f64, db: f64) -> (f64, [f64; 2]) {
        match self {
            Section::Solid => (
                PI / 4.0 * h * (da * da + da * db + db * db) / 3.0,
                [
                    PI / 4.0 * h * (2.0 * da + db) / 3.0,
                    PI / 4.0 * h * (da + 2.0 * db) / 3.0,
                ],
            ),
            Section::Tube { wall_m } => (
                PI * wall_m * h * (0.5 * (da + db) - wall_m),
                [0.5 * PI * wall_m * h; 2],
            ),
        }
    }

    /// The wall, if any.
    pub fn wall_m(self) -> Option<f64> {
        match self {
            Section::Solid => None,
            Section::Tube { wall_m } => Some(wall_m),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The tube's closed forms against the difference of two solid rods,
    /// its derivatives against central differences, and its element
    /// volume against 6-point Gauss quadrature of A along the element.
    #[test]
    fn tube_properties_are_the_difference_of_two_rods() {
        let (d, t) = (0.03, 0.002);
        let tube = Section::Tube { wall_m: t };
        let solid = Section::Solid;
        let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
        assert!(rel(tube.area_m2(d), solid.area_m2(d) - solid.area_m2(d - 2.0 * t)) < 1e-14);
        assert!(
            rel(
                tube.second_moment_m4(d),
                solid.second_moment_m4(d) - solid.second_moment_m4(d - 2.0 * t)
            ) < 1e-13
        );
        let h = 1e-6;
        for s in [solid, tube] {
            let fd_a = (s.area_m2(d + h) - s.area_m2(d - h)) / (2.0 * h);
            let fd_i = (s.second_moment_m4(d + h) - s.second_moment_m4(d - h)) / (2.0 * h);
            assert!(rel(s.area_derivative_m(d), fd_a) < 1e-8);
            assert!(rel(s.second_moment_derivative_m3(d), fd_i) < 1e-8);
            let (da, db, len) = (0.03, 0.022, 0.1);
            let (v, g) = s.element_volume_m3(len, da, db);
            let quad: f64 = crate::model::quadrature::GAUSS6
                .iter()
                .map(|&(x, w)| w * len * s.area_m2(da + (db - da) * x))
                .sum();
            assert!(rel(v, quad) < 1e-14);
            let fd =
                (s.element_volume_m3(len, da + h, db).0 - s.element_volume_m3(len, da - h, db).0) / (2.0 * h);
            assert!(rel(g[0], fd) < 1e-8);
        }
    }
}
