//! The physical description of a planar serial arm of N flexible links
//! (SPEC §1): geometry and material per link, lumped hub, joint and payload
//! bodies. Everything is in SI units and already valid: the problem layer
//! checks ranges before it builds an [`Arm`].

use std::f64::consts::PI;

/// One Euler–Bernoulli link of circular section, diameter linear between
/// the nodes of its uniform mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    pub length_m: f64,
    pub youngs_modulus_pa: f64,
    pub density_kg_m3: f64,
    /// Nodal diameters, root to tip; `elements + 1` values.
    pub diameters_m: Vec<f64>,
}

impl Link {
    /// A link of constant diameter with `elements` elements.
    pub fn uniform(
        length_m: f64,
        elements: usize,
        youngs_modulus_pa: f64,
        density_kg_m3: f64,
        diameter_m: f64,
    ) -> Self {
        Self {
            length_m,
            youngs_modulus_pa,
            density_kg_m3,
            diameters_m: vec![diameter_m; elements + 1],
        }
    }

    /// The same link with other nodal diameters (as many as before).
    pub fn with_diameters(mut self, diameters_m: Vec<f64>) -> Self {
        debug_assert_eq!(diameters_m.len(), self.diameters_m.len());
        self.diameters_m = diameters_m;
        self
    }

    pub fn elements(&self) -> usize {
        self.diameters_m.len() - 1
    }

    pub fn element_length_m(&self) -> f64 {
        self.length_m / self.elements() as f64
    }

    /// Mass of the link: ρ π/4 ∫ d² dx, exact for d linear per element.
    pub fn mass_kg(&self) -> f64 {
        let h = self.element_length_m();
        self.diameters_m
            .windows(2)
            .map(|d| element_mass_kg(self.density_kg_m3, h, d[0], d[1]))
            .sum()
    }

    /// ∂(mass)/∂(nodal diameter), one value per node.
    pub fn mass_gradient_kg_per_m(&self) -> Vec<f64> {
        let h = self.element_length_m();
        let c = self.density_kg_m3 * PI / 4.0 * h / 3.0;
        let mut g = vec![0.0; self.diameters_m.len()];
        for (e, d) in self.diameters_m.windows(2).enumerate() {
            g[e] += c * (2.0 * d[0] + d[1]);
            g[e + 1] += c * (d[0] + 2.0 * d[1]);
        }
        g
    }
}

/// ρ π/4 ∫₀ʰ d(x)² dx for d linear from `da` to `db`.
fn element_mass_kg(density_kg_m3: f64, h: f64, da: f64, db: f64) -> f64 {
    density_kg_m3 * PI / 4.0 * h * (da * da + da * db + db * db) / 3.0
}

/// A rigid body lumped at a point: translational mass and rotary inertia.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LumpedBody {
    pub mass_kg: f64,
    pub inertia_kg_m2: f64,
}

/// The hub at the root of link 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Hub {
    /// Free to rotate about the pivot, with rotary inertia J_h on θ₁.
    Free { inertia_kg_m2: f64 },
    /// θ₁ fixed: link 1 is a cantilever.
    Clamped,
}

/// A planar serial chain of flexible links.
#[derive(Debug, Clone, PartialEq)]
pub struct Arm {
    pub links: Vec<Link>,
    pub hub: Hub,
    /// Joint k sits at the tip of link k: point mass there, rotor inertia
    /// turning with the base of link k+1. `links.len() - 1` entries.
    pub joints: Vec<LumpedBody>,
    /// At the tip of the last link: point mass, inertia turning with the tip slope.
    pub payload: LumpedBody,
}

impl Arm {
    pub fn total_link_mass_kg(&self) -> f64 {
        self.links.iter().map(Link::mass_kg).sum()
    }

    /// Number of rigid-body modes: one per joint angle, less θ₁ when clamped.
    pub fn rigid_modes(&self) -> usize {
        match self.hub {
            Hub::Free { .. } => self.links.len(),
            Hub::Clamped => self.links.len() - 1,
        }
    }
}
