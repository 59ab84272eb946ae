//! The design space of a shape optimization: which links are designed, how
//! their diameters are parametrized, the bounds and mass targets; and the
//! evaluation of a design (lowest eigenvalues, masses, their gradients).

use nalgebra::{DMatrix, DVector};

use super::parametrization::Parametrization;
use crate::analysis::{ModalBasis, ModalError};
use crate::model::{Arm, Model, eigenvalue_gradient};

/// The mass requirement of each designed link.
#[derive(Debug, Clone, PartialEq)]
pub enum MassTarget {
    /// Keep each designed link's mass as given in the problem file.
    Initial,
    /// Stay at or under these masses (kg), one per designed link.
    Max(Vec<f64>),
}

/// `[optimization]` (SPEC §3), validated.
#[derive(Debug, Clone, PartialEq)]
pub struct OptimizationSettings {
    /// Designed links, 0-based, ascending, unique.
    pub links: Vec<usize>,
    pub parametrization: Parametrization,
    pub diameter_min_m: f64,
    pub diameter_max_m: f64,
    pub mass: MassTarget,
    /// Lowest elastic modes in the bound formulation. Default 3.
    pub modes_in_bound: usize,
    /// Default 100.
    pub max_iterations: u64,
    /// Largest relative change of a design variable per iteration. Default 0.1.
    pub move_limit: f64,
    /// Relative step and objective change at which to stop. Default 1e-6.
    pub tolerance: f64,
}

/// One designed link: its variables are `x[offset .. offset + basis.ncols()]`.
#[derive(Debug, Clone)]
pub struct Block {
    pub link: usize,
    pub basis: DMatrix<f64>,
    pub offset: usize,
}

impl Block {
    pub fn variables<'a>(&self, x: &'a [f64]) -> &'a [f64] {
        &x[self.offset..self.offset + self.basis.ncols()]
    }

    /// Nodal diameters B x of this link.
    pub fn diameters(&self, x: &[f64]) -> Vec<f64> {
        (&self.basis * DVector::from_column_slice(self.variables(x)))
            .iter()
            .copied()
            .collect()
    }
}

/// The design space over a base arm.
#[derive(Debug, Clone)]
pub struct Design {
    pub base: Arm,
    pub settings: OptimizationSettings,
    pub blocks: Vec<Block>,
    /// Mass target per designed link (kg) and whether it is an equality.
    pub mass_targets: Vec<(f64, bool)>,
    pub len: usize,
}

/// A design evaluated: what the optimizer needs at a point.
#[derive(Debug, Clone)]
pub struct Evaluation {
    /// λ of the lowest `modes_in_bound` elastic modes, ascending.
    pub eigenvalues: Vec<f64>,
    /// ∇ₓλ_i, one row per mode.
    pub eigenvalue_gradients: Vec<Vec<f64>>,
    /// Their M-normalized shapes (for mode tracking).
    pub shapes: Vec<Vec<f64>>,
    /// Mass of each designed link, kg.
    pub masses: Vec<f64>,
    /// ∇ₓ of each designed link's mass.
    pub mass_gradients: Vec<Vec<f64>>,
}

impl Evaluation {
    pub fn fundamental_hz(&self) -> f64 {
        self.eigenvalues[0].max(0.0).sqrt() / std::f64::consts::TAU
    }

    pub fn frequencies_hz(&self) -> Vec<f64> {
        self.eigenvalues
            .iter()
            .map(|l| l.max(0.0).sqrt() / std::f64::consts::TAU)
            .collect()
    }
}

impl Design {
    pub fn new(base: Arm, settings: OptimizationSettings) -> Self {
        let mut offset = 0;
        let blocks: Vec<Block> = settings
            .links
            .iter()
            .map(|&link| {
                let basis = settings.parametrization.basis(base.links[link].elements());
                let b = Block { link, basis, offset };
                offset += b.basis.ncols();
                b
            })
            .collect();
        let mass_targets = match &settings.mass {
            MassTarget::Initial => settings
                .links
                .iter()
                .map(|&k| (base.links[k].mass_kg(), true))
                .collect(),
            MassTarget::Max(m) => m.iter().map(|&m| (m, false)).collect(),
        };
        Self {
            base,
            settings,
            blocks,
            mass_targets,
            len: offset,
        }
    }

    /// The variables that best represent the base arm (least squares).
    pub fn initial_variables(&self) -> Vec<f64> {
        let mut x = vec![0.0; self.len];
        for b in &self.blocks {
            let fit = self
                .settings
                .parametrization
                .fit(&self.base.links[b.link].diameters_m);
            x[b.offset..b.offset + fit.len()].copy_from_slice(&fit);
        }
        x
    }

    /// The arm with the designed links' diameters set from `x`.
    pub fn arm(&self, x: &[f64]) -> Arm {
        let mut arm = self.base.clone();
        for b in &self.blocks {
            arm.links[b.link].diameters_m = b.diameters(x);
        }
        arm
    }

    /// Mass of each designed link at `x`.
    pub fn masses(&self, x: &[f64]) -> Vec<f64> {
        let arm = self.arm(x);
        self.blocks.iter().map(|b| arm.links[b.link].mass_kg()).collect()
    }

    /// Largest violation of the nodal bounds, m (0 when inside).
    pub fn bound_violation_m(&self, x: &[f64]) -> f64 {
        let (lo, hi) = (self.settings.diameter_min_m, self.settings.diameter_max_m);
        self.blocks
            .iter()
            .flat_map(|b| b.diameters(x))
            .fold(0.0f64, |v, d| v.max(lo - d).max(d - hi))
    }

    /// Eigenvalues, masses and their gradients at `x`.
    pub fn evaluate(&self, x: &[f64]) -> Result<Evaluation, ModalError> {
        let model = Model::new(self.arm(x));
        let basis = ModalBasis::solve(&model, self.settings.modes_in_bound)?;
        let m = self.settings.modes_in_bound;
        let mut eigenvalues = Vec::with_capacity(m);
        let mut eigenvalue_gradients = Vec::with_capacity(m);
        let mut shapes = Vec::with_capacity(m);
        for i in 0..m {
            let lambda = basis.eigenvalues[basis.rigid + i];
            let phi: Vec<f64> = basis.elastic_shape(i).iter().copied().collect();
            let by_node = eigenvalue_gradient(&model, &phi, lambda);
            eigenvalue_gradients.push(self.chain(|b| by_node[b.link].clone()));
            eigenvalues.push(lambda);
            shapes.push(phi);
        }
        let masses = self
            .blocks
            .iter()
            .map(|b| model.arm.links[b.link].mass_kg())
            .collect();
        let mass_gradients = self
            .blocks
            .iter()
            .map(|b| {
                let g = model.arm.links[b.link].mass_gradient_kg_per_m();
                self.chain(|other| {
                    if other.link == b.link {
                        g.clone()
                    } else {
                        vec![0.0; other.basis.nrows()]
                    }
                })
            })
            .collect();
        Ok(Evaluation {
            eigenvalues,
            eigenvalue_gradients,
            shapes,
            masses,
            mass_gradients,
        })
    }

    /// ∇ₓ = Bᵀ ∇_d, block by block, from a nodal gradient per block.
    fn chain(&self, nodal: impl Fn(&Block) -> Vec<f64>) -> Vec<f64> {
        let mut g = vec![0.0; self.len];
        for b in &self.blocks {
            let gx = b.basis.transpose() * DVector::from_vec(nodal(b));
            g[b.offset..b.offset + gx.len()].copy_from_slice(gx.as_slice());
        }
        g
    }

    /// Restores each mass constraint exactly by a 1-D correction along the
    /// mass gradient (variables at a bound in the direction of travel held
    /// fixed): link mass is quadratic in x, so each correction solves a
    /// quadratic. `None` when the mass cannot be restored within the bounds.
    pub fn restore_masses(&self, x: &mut [f64]) -> Option<()> {
        let (lo, hi) = (self.settings.diameter_min_m, self.settings.diameter_max_m);
        for (i, b) in self.blocks.iter().enumerate() {
            let (target, equality) = self.mass_targets[i];
            let mass = |x: &[f64]| {
                self.base.links[b.link]
                    .clone()
                    .with_diameters(b.diameters(x))
                    .mass_kg()
            };
            for _ in 0..MASS_RESTORE_PASSES {
                let m = mass(x);
                if (m - target).abs() <= MASS_TOLERANCE * target || (!equality && m <= target) {
                    break;
                }
                let up = target > m;
                let g = self.chain(|other| {
                    if other.link == b.link {
                        self.base.links[b.link]
                            .clone()
                            .with_diameters(b.diameters(x))
                            .mass_gradient_kg_per_m()
                    } else {
                        vec![0.0; other.basis.nrows()]
                    }
                });
                let v: Vec<f64> = (0..self.len)
                    .map(|j| {
                        let stuck = if up { x[j] >= hi } else { x[j] <= lo };
                        if stuck { 0.0 } else { g[j] }
                    })
                    .collect();
                let slope: f64 = g.iter().zip(&v).map(|(a, b)| a * b).sum();
                if slope <= 0.0 {
                    return None;
                }
                let shifted: Vec<f64> = x.iter().zip(&v).map(|(a, b)| a + b).collect();
                let curvature = mass(&shifted) - m - slope;
                let t = smallest_root(curvature, slope, m - target);
                for j in b.offset..b.offset + b.basis.ncols() {
                    x[j] = (x[j] + t * v[j]).clamp(lo, hi);
                }
            }
            let m = mass(x);
            if (m - target).abs() > MASS_TOLERANCE * target && (equality || m > target) {
                return None;
            }
        }
        Some(())
    }
}

/// Relative mass error accepted after restoration (the issue asks 1e-9;
/// the quadratic solve reaches roundoff).
const MASS_TOLERANCE: f64 = 1e-12;
/// Corrections per link: each pass may clamp variables at a bound.
const MASS_RESTORE_PASSES: usize = 8;

/// The root of a t² + b t + c = 0 nearest to 0 (b ≠ 0).
fn smallest_root(a: f64, b: f64, c: f64) -> f64 {
    if a.abs() < 1e-14 * b.abs() {
        return -c / b;
    }
    let disc = (b * b - 4.0 * a * c).max(0.0).sqrt();
    // Numerically stable form of the small root.
    let q = -0.5 * (b + b.signum() * disc);
    c / q
}
