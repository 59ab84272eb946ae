//! The physical description of a planar serial arm of N flexible links
//! (docs/model.md): geometry and material per link, lumped hub, joint and payload
//! bodies. Everything is in SI units. The problem layer checks ranges with
//! located errors before it builds an [`Arm`]; an arm built in code is
//! checked by [`Arm::validate`] (called by `Model::try_new`).

use super::drives::Drive;
use super::section::Section;
use crate::number::{Num, plain};

/// One Euler–Bernoulli link of circular section (solid or a tube), outer
/// diameter linear between the nodes of its uniform mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    pub length_m: f64,
    pub youngs_modulus_pa: f64,
    pub density_kg_m3: f64,
    /// Nodal (outer) diameters, root to tip; `elements + 1` values.
    pub diameters_m: Vec<f64>,
    pub section: Section,
    /// The material's yield strength, Pa, when known (safety factors).
    pub yield_strength_pa: Option<f64>,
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
            section: Section::Solid,
            yield_strength_pa: None,
        }
    }

    /// The same link as a tube of constant `wall_m`.
    pub fn tube(mut self, wall_m: f64) -> Self {
        self.section = Section::Tube { wall_m };
        self
    }

    /// The same link with other nodal diameters (as many as before).
    /// This link (material, section, length) made uniform at its root
    /// diameter on `elements` elements: a mesh study's refinement.
    pub fn uniform_on(&self, elements: usize) -> Self {
        Self {
            diameters_m: vec![self.diameters_m[0]; elements + 1],
            ..self.clone()
        }
    }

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

    /// Mass of the link: ρ ∫ A(d) dx, exact for d linear per element.
    pub fn mass_kg(&self) -> f64 {
        let h = self.element_length_m();
        self.diameters_m
            .windows(2)
            .map(|d| self.density_kg_m3 * self.section.element_volume_m3(h, d[0], d[1]).0)
            .sum()
    }

    /// The first number of this link's model that leaves the normal range
    /// of double precision ([`OUTSIDE_DOUBLE`]), in words ("a mass per
    /// length of 0 kg/m at d = 1e-300 m"): the mass per length and bending
    /// stiffness at each node, then the scales of the matrices at the
    /// extremes of those, with h the element length: the element stiffness
    /// (EI/h³ largest, EI/h smallest), the mass (ρA·L³ of the rigid
    /// rotation largest, ρA·h³ of the slopes smallest) and the squared
    /// frequencies EI/(ρA·h⁴) and EI/(ρA·L⁴). Beyond it M or K is singular
    /// or not finite, whatever the solver.
    pub fn out_of_range(&self) -> Option<String> {
        let (rho, e) = (self.density_kg_m3, self.youngs_modulus_pa);
        let per_length = |d: f64| self.section.mass_per_length(rho, d);
        let bending = |d: f64| self.section.bending_stiffness(e, d);
        for &d in &self.diameters_m {
            for (what, value, unit) in [
                ("mass per length", per_length(d), "kg/m"),
                ("bending stiffness EI", bending(d), "N·m²"),
            ] {
                if !value.is_normal() {
                    return Some(format!("a {what} of {} {unit} at d = {} m", Num(value), Num(d)));
                }
            }
        }
        let extremes = |f: &dyn Fn(f64) -> f64| {
            self.diameters_m
                .iter()
                .map(|&d| f(d))
                .fold((f64::INFINITY, 0.0f64), |(lo, hi), v| (lo.min(v), hi.max(v)))
        };
        let (ra_min, ra_max) = extremes(&per_length);
        let (ei_min, ei_max) = extremes(&bending);
        let (l, h) = (self.length_m, self.element_length_m());
        [
            ("EI/h³ (element stiffness)", ei_max / h.powi(3)),
            ("EI/h (element stiffness)", ei_min / h),
            ("ρA·L³ (rotary inertia)", ra_max * l.powi(3)),
            ("ρA·h³ (element mass)", ra_min * h.powi(3)),
            (
                "EI/(ρA·h⁴) (highest frequency², 1/s²)",
                ei_max / ra_min / h.powi(4),
            ),
            (
                "EI/(ρA·L⁴) (lowest frequency², 1/s²)",
                ei_min / ra_max / l.powi(4),
            ),
        ]
        .into_iter()
        .find(|(_, v)| !v.is_normal())
        .map(|(what, value)| format!("{what} = {}", Num(value)))
    }

    /// ∂(mass)/∂(nodal diameter), one value per node.
    pub fn mass_gradient_kg_per_m(&self) -> Vec<f64> {
        let h = self.element_length_m();
        let mut g = vec![0.0; self.diameters_m.len()];
        for (e, d) in self.diameters_m.windows(2).enumerate() {
            let (_, [ga, gb]) = self.section.element_volume_m3(h, d[0], d[1]);
            g[e] += self.density_kg_m3 * ga;
            g[e + 1] += self.density_kg_m3 * gb;
        }
        g
    }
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
    /// One drive per actuator (hub, then each joint); empty means every
    /// actuator is free (the seed's arm).
    pub drives: Vec<Drive>,
    /// The configuration the model is linearized about, θ_1 … θ_N (rad);
    /// empty means the straight arm (all zero).
    pub pose_rad: Vec<f64>,
}

/// Where a number of the model cannot be computed with (normal doubles).
pub const OUTSIDE_DOUBLE: &str = "outside the normal range of double precision (2.2e-308 to 1.8e308)";

/// A link, joint or payload heavier than this is almost certainly a unit
/// slip, kg.
pub const PLAUSIBLE_LINK_MASS_KG: f64 = 1000.0;
/// Beyond this diameter-to-length ratio a link is no slender beam.
pub const PLAUSIBLE_SLENDERNESS: f64 = 0.2;
/// Below this diameter-to-length ratio a link is a wire (a 1 m link of
/// 0.1 mm): real links lie between 1e-3 and 0.1.
pub const PLAUSIBLE_THINNESS: f64 = 1e-4;
/// A free hub's inertia beyond this multiple of the links' m L² holds θ₁
/// all but still: the seed's hub is 0.005 of it, a motor reflected
/// through a 1000:1 gear on the seed's links about 60, the seed's hub
/// with its radius in mm typed as m 5000.
pub const PLAUSIBLE_HUB_INERTIA_RATIO: f64 = 1e3;
/// Young's moduli of engineering materials, from soft elastomers and
/// foams (~1e5 Pa) to diamond (~1.2e12 Pa), Pa: outside, a unit slip.
pub const PLAUSIBLE_MODULUS_PA: [f64; 2] = [1e5, 2e12];
/// Densities of structural solids, from stiff foams (~100 kg/m³) to
/// osmium (22 590 kg/m³), kg/m³: outside, a unit slip.
pub const PLAUSIBLE_DENSITY_KG_M3: [f64; 2] = [100.0, 25_000.0];

impl Arm {
    /// The links' lengths, base to tip (m).
    pub fn lengths_m(&self) -> Vec<f64> {
        self.links.iter().map(|l| l.length_m).collect()
    }

    /// Legal inputs that are almost certainly mistakes (a unit slip, a
    /// link too thick for beam theory), one sentence each.
    pub fn implausible(&self) -> Vec<String> {
        let mut warnings = Vec::new();
        for (k, l) in self.links.iter().enumerate() {
            let [e_lo, e_hi] = PLAUSIBLE_MODULUS_PA;
            if !(e_lo..=e_hi).contains(&l.youngs_modulus_pa) {
                warnings.push(format!(
                    "link {}: youngs_modulus_pa = {} Pa is outside the range of engineering materials \
                     ({e_lo:e} to {e_hi:e} Pa; aluminium 69e9): a unit slip (GPa typed as Pa)?",
                    k + 1,
                    Num(l.youngs_modulus_pa)
                ));
            }
            let [rho_lo, rho_hi] = PLAUSIBLE_DENSITY_KG_M3;
            if !(rho_lo..=rho_hi).contains(&l.density_kg_m3) {
                warnings.push(format!(
                    "link {}: density_kg_m3 = {} kg/m³ is outside the range of structural solids \
                     ({rho_lo} to {rho_hi} kg/m³; aluminium 2700): a unit slip (g/cm³ typed as kg/m³)?",
                    k + 1,
                    Num(l.density_kg_m3)
                ));
            }
            let mass = l.mass_kg();
            if mass > PLAUSIBLE_LINK_MASS_KG {
                warnings.push(format!(
                    "link {} weighs {} kg, more than a tonne: a unit slip (mm typed as m)?",
                    k + 1,
                    plain(mass, 4)
                ));
            }
            let thinnest = l.diameters_m.iter().copied().fold(f64::INFINITY, f64::min);
            if thinnest < PLAUSIBLE_THINNESS * l.length_m {
                warnings.push(format!(
                    "link {} is thinner than a ten-thousandth of its length (d = {} m, L = {} m): \
                     a wire with next to no bending stiffness, or a unit slip?",
                    k + 1,
                    Num(thinnest),
                    Num(l.length_m)
                ));
            }
            let thickest = l.diameters_m.iter().copied().fold(0.0, f64::max);
            if thickest > PLAUSIBLE_SLENDERNESS * l.length_m {
                warnings.push(format!(
                    "link {} is thicker than a fifth of its length (d = {} m, L = {} m): \
                     Euler–Bernoulli theory leaves out the shear and rotary inertia that matter there",
                    k + 1,
                    Num(thickest),
                    Num(l.length_m)
                ));
            }
        }
        if let Hub::Free { inertia_kg_m2 } = self.hub {
            let length: f64 = self.links.iter().map(|l| l.length_m).sum();
            let links = self.total_link_mass_kg() * length * length;
            if inertia_kg_m2 > PLAUSIBLE_HUB_INERTIA_RATIO * links {
                warnings.push(format!(
                    "the hub's inertia ({} kg·m²) is over a thousand times the links' scale about it \
                     (m L² = {} kg·m²): it holds θ₁ all but as a clamp would; a unit slip in radius_m (mm typed as m)? [hub] clamped = true models a fixed hub",
                    plain(inertia_kg_m2, 4),
                    plain(links, 4)
                ));
            }
        }
        // Mass ratios make a heavy link's joints and payload heavy too: its
        // warning says why.
        let heavy_links = self.links.iter().any(|l| l.mass_kg() > PLAUSIBLE_LINK_MASS_KG);
        let lumped = self
            .joints
            .iter()
            .enumerate()
            .map(|(k, j)| (format!("joint {}", k + 1), j));
        for (name, body) in lumped.chain([("the payload".to_string(), &self.payload)]) {
            if body.mass_kg > PLAUSIBLE_LINK_MASS_KG && !heavy_links {
                warnings.push(format!(
                    "{name} weighs {} kg, more than a tonne: a unit slip (g typed as kg)?",
                    plain(body.mass_kg, 4)
                ));
            }
        }
        warnings
    }

    /// The pose angle of actuator k (0 for the straight arm).
    pub fn pose(&self, k: usize) -> f64 {
        self.pose_rad.get(k).copied().unwrap_or(0.0)
    }

    pub fn total_link_mass_kg(&self) -> f64 {
        self.links.iter().map(Link::mass_kg).sum()
    }

    /// The drive of actuator k (0 = hub).
    pub fn drive(&self, k: usize) -> Drive {
        self.drives.get(k).copied().unwrap_or_default()
    }

    /// Whether θ_k is a coordinate: not for a clamped hub or a locked drive.
    pub fn moves(&self, k: usize) -> bool {
        !(k == 0 && self.hub == Hub::Clamped) && self.drive(k) != Drive::Locked
    }

    /// Number of rigid-body modes: one per free actuator.
    pub fn rigid_modes(&self) -> usize {
        (0..self.links.len())
            .filter(|&k| self.moves(k) && self.drive(k) == Drive::Free)
            .count()
    }

    /// Number of elastic modes: every coordinate but the rigid rotations
    /// carries one (a clamped hub or a locked drive has no coordinate).
    pub fn elastic_modes(&self) -> usize {
        super::DofMap::new(self).len - self.rigid_modes()
    }
}

/// What is wrong with an arm built in code.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ArmError {
    #[error("an arm needs at least one link")]
    NoLinks,
    #[error("link {link}: {what} must be a finite number > 0, got {}", Num(*.value))]
    NotPositive {
        link: usize,
        what: &'static str,
        value: f64,
    },
    #[error("link {link}: needs at least 2 nodal diameters (one element), got {nodes}")]
    NoElements { link: usize, nodes: usize },
    #[error("link {link}: nodal diameter {node} must be a finite number > 0, got {}", Num(*.value))]
    Diameter { link: usize, node: usize, value: f64 },
    #[error("needs {expected} joints (one between each two links), got {found}")]
    Joints { expected: usize, found: usize },
    #[error("{body}: {what} must be a finite number ≥ 0, got {}", Num(*.value))]
    Lumped {
        body: String,
        what: &'static str,
        value: f64,
    },
    #[error("needs {expected} drives (one per actuator) or none, got {found}")]
    Drives { expected: usize, found: usize },
    #[error(
        "link {link}: the tube wall must be finite, > 0 and less than half the diameter at every node; wall {} m, diameter {} m at node {node}",
        Num(*.wall),
        Num(*.diameter)
    )]
    Wall {
        link: usize,
        node: usize,
        wall: f64,
        diameter: f64,
    },
    #[error("link {link}: gives {what}, {OUTSIDE_DOUBLE}: use other units")]
    OutOfRange { link: usize, what: String },
    #[error("needs {expected} pose angles (one per actuator) or none, got {found}")]
    Pose { expected: usize, found: usize },
    #[error("pose angle {actuator} must be a finite number, got {}", Num(*.value))]
    PoseAngle { actuator: usize, value: f64 },
    #[error(
        "drive {actuator}: servo gains must be finite, k_p > 0 and k_d ≥ 0, got k_p = {}, k_d = {}",
        Num(*.stiffness),
        Num(*.damping)
    )]
    Gains {
        actuator: usize,
        stiffness: f64,
        damping: f64,
    },
}

impl Arm {
    /// Checks what the model relies on; 1-based link, node and joint numbers.
    pub fn validate(&self) -> Result<(), ArmError> {
        if self.links.is_empty() {
            return Err(ArmError::NoLinks);
        }
        let positive = |x: f64| x.is_finite() && x > 0.0;
        let nonnegative = |x: f64| x.is_finite() && x >= 0.0;
        for (k, l) in self.links.iter().enumerate() {
            let link = k + 1;
            for (what, value) in [
                ("length_m", l.length_m),
                ("youngs_modulus_pa", l.youngs_modulus_pa),
                ("density_kg_m3", l.density_kg_m3),
            ] {
                if !positive(value) {
                    return Err(ArmError::NotPositive { link, what, value });
                }
            }
            if l.diameters_m.len() < 2 {
                return Err(ArmError::NoElements {
                    link,
                    nodes: l.diameters_m.len(),
                });
            }
            if let Some((node, &value)) = l.diameters_m.iter().enumerate().find(|(_, d)| !positive(**d)) {
                return Err(ArmError::Diameter {
                    link,
                    node: node + 1,
                    value,
                });
            }
            if let Some(wall) = l.section.wall_m() {
                let thin = |d: f64| positive(wall) && 2.0 * wall < d;
                if let Some((node, &diameter)) = l.diameters_m.iter().enumerate().find(|(_, d)| !thin(**d)) {
                    return Err(ArmError::Wall {
                        link,
                        node: node + 1,
                        wall,
                        diameter,
                    });
                }
            }
            if let Some(what) = l.out_of_range() {
                return Err(ArmError::OutOfRange { link, what });
            }
        }
        if self.joints.len() + 1 != self.links.len() {
            return Err(ArmError::Joints {
                expected: self.links.len() - 1,
                found: self.joints.len(),
            });
        }
        if !self.pose_rad.is_empty() && self.pose_rad.len() != self.links.len() {
            return Err(ArmError::Pose {
                expected: self.links.len(),
                found: self.pose_rad.len(),
            });
        }
        if let Some((k, &value)) = self.pose_rad.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(ArmError::PoseAngle {
                actuator: k + 1,
                value,
            });
        }
        if !self.drives.is_empty() && self.drives.len() != self.links.len() {
            return Err(ArmError::Drives {
                expected: self.links.len(),
                found: self.drives.len(),
            });
        }
        for (k, d) in self.drives.iter().enumerate() {
            let (kp, kd) = (d.stiffness_nm_rad(), d.damping_nms_rad());
            if matches!(d, Drive::Servo { .. })
                && !(kp.is_finite() && kp > 0.0 && kd.is_finite() && kd >= 0.0)
            {
                return Err(ArmError::Gains {
                    actuator: k + 1,
                    stiffness: kp,
                    damping: kd,
                });
            }
        }
        let mut bodies: Vec<(String, LumpedBody)> = self
            .joints
            .iter()
            .enumerate()
            .map(|(k, j)| (format!("joint {}", k + 1), *j))
            .collect();
        bodies.push(("payload".into(), self.payload));
        if let Hub::Free { inertia_kg_m2 } = self.hub {
            bodies.push((
                "hub".into(),
                LumpedBody {
                    mass_kg: 0.0,
                    inertia_kg_m2,
                },
            ));
        }
        for (body, b) in bodies {
            for (what, value) in [("mass_kg", b.mass_kg), ("inertia_kg_m2", b.inertia_kg_m2)] {
                if !nonnegative(value) {
                    return Err(ArmError::Lumped { body, what, value });
                }
            }
        }
        Ok(())
    }
}
