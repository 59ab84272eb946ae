//! The design space of a shape optimization: which links are designed and
//! how their diameters are parametrized (over the settings of
//! `settings.rs`); the evaluation of a design (lowest eigenvalues, masses,
//! the static deflection, their gradients) and how far it misses its soft
//! requirements. Restoring a design onto its constraints is `restore.rs`.

use nalgebra::{DMatrix, DVector};

use super::parametrization::Parametrization;
use super::settings::{MassTarget, Objective, OptimizationSettings};
use crate::analysis::{ModalBasis, ModalError};
use crate::model::{Arm, Model, eigenvalue_gradient, gravity_load, static_deflection_gradient};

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
    /// With a [`StaticLimit`](super::StaticLimit): the last tip's static deflection (m) and
    /// its gradient (the adjoint).
    pub static_deflection: Option<(f64, Vec<f64>)>,
}

impl Evaluation {
    /// The designed links' total mass, kg.
    pub fn total_mass_kg(&self) -> f64 {
        self.masses.iter().sum()
    }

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
    /// The design space of settings that [`OptimizationSettings::check`] accepts.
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
        // min-mass chooses the masses: no per-link target.
        let mass_targets = match (&settings.objective, &settings.mass) {
            (Objective::MinMass { .. }, _) => Vec::new(),
            (_, MassTarget::Initial) => settings
                .links
                .iter()
                .map(|&k| (base.links[k].mass_kg(), true))
                .collect(),
            (_, MassTarget::Max(m)) => m.iter().map(|&m| (m, false)).collect(),
            (_, MassTarget::Equal(m)) => m.iter().map(|&m| (m, true)).collect(),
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

    /// The relative violation of the soft requirements at `eval` (0 when
    /// met): the sum of [`Self::frequency_violation`] and
    /// [`Self::deflection_violation`] (an ℓ1 penalty: each counts, so one
    /// out of reach does not make the other free).
    pub fn soft_violation(&self, eval: &Evaluation) -> f64 {
        self.frequency_violation(eval) + self.deflection_violation(eval)
    }

    /// The larger of [`Self::frequency_violation`] and
    /// [`Self::deflection_violation`].
    pub fn worst_violation(&self, eval: &Evaluation) -> f64 {
        self.frequency_violation(eval)
            .max(self.deflection_violation(eval))
    }

    /// Whether `eval` misses a soft requirement by more than
    /// [`FEASIBILITY_TOLERANCE`] (each tested on its own).
    pub fn misses_requirement(&self, eval: &Evaluation) -> bool {
        self.worst_violation(eval) > FEASIBILITY_TOLERANCE
    }

    /// How far `eval` falls short of min-mass's frequency target, 1 − λ₁/λ*
    /// (0 when it is met, or when the objective has none).
    pub fn frequency_violation(&self, eval: &Evaluation) -> f64 {
        match self.settings.objective {
            Objective::MinMass { fundamental_min_hz } => {
                let target = (std::f64::consts::TAU * fundamental_min_hz).powi(2);
                (1.0 - eval.eigenvalues[0] / target).max(0.0)
            }
            Objective::MaxFundamental => 0.0,
        }
    }

    /// How far `eval` exceeds the static deflection limit, |w|/w_max − 1
    /// (0 when it holds, or when there is none).
    pub fn deflection_violation(&self, eval: &Evaluation) -> f64 {
        match (self.settings.static_limit, &eval.static_deflection) {
            (Some(limit), Some((w, _))) => (w.abs() / limit.tip_deflection_max_m - 1.0).max(0.0),
            _ => 0.0,
        }
    }

    /// Clamps the variables into the diameter bounds where that keeps every
    /// node within them exactly: for the nodal and linear
    /// parametrizations, whose variables are nodal diameters (the linear
    /// one's interior nodes lie between its root and tip). The subproblem
    /// meets its bound rows only to Clarabel's tolerance, so a step that
    /// holds a node at a bound may overshoot it by ~1e-12 m; such steps were
    /// rejected, and a run whose optimum lies on the bounds stalled short of
    /// it (5 % of the frequency on the seed-like arm of the tests). A
    /// B-spline's control points may lie outside while its curve stays
    /// inside, so they are left to the bound check.
    pub fn clamp_to_bounds(&self, x: &mut [f64]) {
        if matches!(self.settings.parametrization, Parametrization::Bspline(_)) {
            return;
        }
        let (lo, hi) = (self.settings.diameter_min_m, self.settings.diameter_max_m);
        x.iter_mut().for_each(|v| *v = v.clamp(lo, hi));
    }

    /// Largest violation of the nodal bounds, m (0 when inside).
    pub fn bound_violation_m(&self, x: &[f64]) -> f64 {
        let (lo, hi) = (self.settings.diameter_min_m, self.settings.diameter_max_m);
        self.blocks
            .iter()
            .flat_map(|b| b.diameters(x))
            .fold(0.0f64, |v, d| v.max(lo - d).max(d - hi))
    }

    /// Eigenvalues, masses and their gradients at `x`: the lowest
    /// `modes_in_bound` modes at every pose of `poses_rad`, together in
    /// ascending order (so `eigenvalues[0]` is the lowest fundamental over
    /// the poses).
    pub fn evaluate(&self, x: &[f64]) -> Result<Evaluation, ModalError> {
        let arm = self.arm(x);
        let m = self.settings.modes_in_bound;
        let mut modes: Vec<(f64, Vec<f64>, Vec<f64>)> = Vec::new();
        for posed in self.settings.posed(&arm) {
            let model = Model::new(posed);
            let basis = ModalBasis::solve(&model, m)?;
            for i in 0..m {
                let lambda = basis.eigenvalues[basis.rigid + i];
                let phi: Vec<f64> = basis.elastic_shape(i).iter().copied().collect();
                let by_node = eigenvalue_gradient(&model, &phi, lambda);
                modes.push((lambda, self.chain(|b| by_node[b.link].clone()), phi));
            }
        }
        modes.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut eigenvalues = Vec::with_capacity(modes.len());
        let mut eigenvalue_gradients = Vec::with_capacity(modes.len());
        let mut shapes = Vec::with_capacity(modes.len());
        for (lambda, gradient, phi) in modes {
            eigenvalues.push(lambda);
            eigenvalue_gradients.push(gradient);
            shapes.push(phi);
        }
        let model = Model::new(arm);
        let static_deflection = match self.settings.static_limit {
            None => None,
            Some(limit) => Some(self.static_deflection(&model, limit.gravity_m_s2)?),
        };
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
            static_deflection,
        })
    }

    /// The last tip's deflection under gravity `g` and its gradient: one
    /// factorization of K, the state and the adjoint solve.
    fn static_deflection(&self, model: &Model, g: f64) -> Result<(f64, Vec<f64>), ModalError> {
        let factor = model.stiffness.cholesky().ok_or(ModalError::NonFinite {
            what: "static deflection (the stiffness matrix is singular: every drive must hold the arm)",
        })?;
        let q = factor.solve(&gravity_load(model, g));
        let tip = model.dofs.tip_deflection(model.arm.links.len() - 1);
        let mut c = vec![0.0; model.len()];
        c[tip] = 1.0;
        let a = factor.solve(&c);
        let by_node = static_deflection_gradient(model, g, &q, &a);
        Ok((q[tip], self.chain(|b| by_node[b.link].clone())))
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
}

/// Relative violation of a soft requirement (frequency target, deflection
/// limit) accepted at an optimum; the solver does not stop on a small step
/// while the design violates one by more.
pub const FEASIBILITY_TOLERANCE: f64 = 1e-6;
