//! The design space of a shape optimization: which links are designed, how
//! their diameters are parametrized, the bounds and mass targets; and the
//! evaluation of a design (lowest eigenvalues, masses, their gradients).

use nalgebra::{DMatrix, DVector};

use super::parametrization::Parametrization;
use crate::analysis::{ModalBasis, ModalError};
use crate::model::{Arm, Model, eigenvalue_gradient, gravity_load, static_deflection_gradient};

/// The mass requirement of each designed link.
#[derive(Debug, Clone, PartialEq)]
pub enum MassTarget {
    /// Keep each designed link's mass as given in the problem file.
    Initial,
    /// Stay at or under these masses (kg), one per designed link.
    Max(Vec<f64>),
    /// Reach exactly these masses (kg), one per designed link (a level of
    /// the Pareto front).
    Equal(Vec<f64>),
}

/// What the optimization seeks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Objective {
    /// The largest lowest fundamental frequency at the mass targets.
    MaxFundamental,
    /// The least total mass of the designed links whose lowest fundamental
    /// frequency (over the poses) reaches `fundamental_min_hz`; the mass
    /// split between the links is free.
    MinMass { fundamental_min_hz: f64 },
}

/// `static_tip_deflection_max_m`: a bound on the last tip's static
/// deflection under gravity, at the arm's own pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StaticLimit {
    pub tip_deflection_max_m: f64,
    pub gravity_m_s2: f64,
}

/// `[optimization]` (docs/problem-file.md), validated.
#[derive(Debug, Clone, PartialEq)]
pub struct OptimizationSettings {
    pub objective: Objective,
    /// An optional bound on the last tip's static deflection under gravity.
    pub static_limit: Option<StaticLimit>,
    /// Designed links, 0-based, ascending, unique.
    pub links: Vec<usize>,
    pub parametrization: Parametrization,
    pub diameter_min_m: f64,
    pub diameter_max_m: f64,
    /// The mass requirement of [`Objective::MaxFundamental`] (ignored by
    /// [`Objective::MinMass`], which chooses the masses).
    pub mass: MassTarget,
    /// Lowest elastic modes in the bound formulation. Default 3.
    pub modes_in_bound: usize,
    /// Default 100.
    pub max_iterations: u64,
    /// Largest relative change of a design variable per iteration. Default 0.1.
    pub move_limit: f64,
    /// Relative step and objective change at which to stop. Default 1e-6.
    pub tolerance: f64,
    /// The poses whose lowest fundamental frequency is maximized; empty
    /// means the arm's own pose.
    pub poses_rad: Vec<Vec<f64>>,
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
    /// With a [`StaticLimit`]: the last tip's static deflection (m) and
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

impl OptimizationSettings {
    /// `arm` at each pose to optimize for (its own when none are given).
    pub fn posed(&self, arm: &Arm) -> Vec<Arm> {
        if self.poses_rad.is_empty() {
            return vec![arm.clone()];
        }
        self.poses_rad
            .iter()
            .map(|pose| Arm {
                pose_rad: pose.clone(),
                ..arm.clone()
            })
            .collect()
    }

    /// These settings at Pareto level r: every designed link of `arm` at r
    /// times its mass.
    pub fn at_mass_ratio(&self, arm: &Arm, r: f64) -> Self {
        Self {
            mass: MassTarget::Equal(self.links.iter().map(|&k| r * arm.links[k].mass_kg()).collect()),
            ..self.clone()
        }
    }

    /// Checks settings built in code against the arm they design (the
    /// problem layer gives located errors for the same checks).
    pub fn check(&self, arm: &Arm) -> Result<(), String> {
        let n = arm.links.len();
        if self.links.is_empty() || self.links.iter().any(|&k| k >= n) {
            return Err(format!(
                "links must name 1 to {n} links of the arm, got {:?} (0-based)",
                self.links
            ));
        }
        if self.links.windows(2).any(|w| w[0] >= w[1]) {
            return Err(format!(
                "links must be ascending and unique, got {:?}",
                self.links
            ));
        }
        if let Parametrization::Bspline(k) = self.parametrization {
            for &l in &self.links {
                let nodes = arm.links[l].diameters_m.len();
                if k < 2 || k > nodes {
                    return Err(format!(
                        "bspline = {k} control points on link {} needs 2 to {nodes} (its node count)",
                        l + 1
                    ));
                }
            }
        }
        let (lo, hi) = (self.diameter_min_m, self.diameter_max_m);
        if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && lo < hi) {
            return Err(format!(
                "diameter bounds must satisfy 0 < min < max, got [{lo}, {hi}]"
            ));
        }
        if let MassTarget::Max(m) | MassTarget::Equal(m) = &self.mass
            && (m.len() != self.links.len() || m.iter().any(|v| !(v.is_finite() && *v > 0.0)))
        {
            return Err(format!(
                "mass targets need one positive value per designed link, got {m:?}"
            ));
        }
        if self.modes_in_bound == 0 {
            return Err("modes_in_bound must be ≥ 1".into());
        }
        if !(self.move_limit > 0.0 && self.move_limit <= 1.0) {
            return Err(format!("move_limit must be in (0, 1], got {}", self.move_limit));
        }
        if !(self.tolerance > 0.0 && self.tolerance.is_finite()) {
            return Err(format!("tolerance must be > 0, got {}", self.tolerance));
        }
        if let Some(k) = self.links.iter().find(|&&k| {
            arm.links[k]
                .section
                .wall_m()
                .is_some_and(|w| self.diameter_min_m <= 2.0 * w)
        }) {
            return Err(format!(
                "diameter_min_m must exceed twice link {}'s tube wall",
                k + 1
            ));
        }
        for (i, pose) in self.poses_rad.iter().enumerate() {
            if pose.len() != arm.links.len() || !pose.iter().all(|v| v.is_finite()) {
                return Err(format!(
                    "pose {} must have {} finite angles, got {pose:?}",
                    i + 1,
                    arm.links.len()
                ));
            }
        }
        Ok(())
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
        let mass_targets = match &settings.mass {
            _ if matches!(settings.objective, Objective::MinMass { .. }) => Vec::new(),
            MassTarget::Initial => settings
                .links
                .iter()
                .map(|&k| (base.links[k].mass_kg(), true))
                .collect(),
            MassTarget::Max(m) => m.iter().map(|&m| (m, false)).collect(),
            MassTarget::Equal(m) => m.iter().map(|&m| (m, true)).collect(),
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
    /// met): the frequency target of min-mass, 1 − λ₁/λ*, and the static
    /// deflection limit, |w|/w_max − 1; the larger of the two.
    pub fn soft_violation(&self, eval: &Evaluation) -> f64 {
        let frequency = match self.settings.objective {
            Objective::MinMass { fundamental_min_hz } => {
                let target = (std::f64::consts::TAU * fundamental_min_hz).powi(2);
                1.0 - eval.eigenvalues[0] / target
            }
            Objective::MaxFundamental => 0.0,
        };
        let deflection = match (self.settings.static_limit, &eval.static_deflection) {
            (Some(limit), Some((w, _))) => w.abs() / limit.tip_deflection_max_m - 1.0,
            _ => 0.0,
        };
        frequency.max(deflection).max(0.0)
    }

    /// Brings a design that misses a soft requirement (the frequency
    /// target, the deflection limit) by a little back onto it: Newton
    /// corrections along the requirement's gradient, with the variables
    /// that move a node out through a bound held and, under mass
    /// equalities, each link's mass gradient projected out (then the masses
    /// restored exactly). The subproblem's linearization leaves a step
    /// short of a curved requirement by O(step²); without this the iterates
    /// creep along it on the wrong side. Returns the design's evaluation.
    pub fn restore_requirements(
        &self,
        x: &mut [f64],
        mut eval: Evaluation,
    ) -> Result<Evaluation, ModalError> {
        let (lo, hi) = (self.settings.diameter_min_m, self.settings.diameter_max_m);
        for _ in 0..REQUIREMENT_PASSES {
            let Some((r, g)) = self.worst_requirement(&eval) else {
                break;
            };
            if r <= 0.1 * FEASIBILITY_TOLERANCE {
                break;
            }
            // v = −g without the variables that push a node at a bound
            // outwards and, with mass equalities, without the mass gradient.
            let mut v: Vec<f64> = g.iter().map(|gj| -gj).collect();
            for (i, b) in self.blocks.iter().enumerate() {
                let d = b.diameters(x);
                let range = b.offset..b.offset + b.basis.ncols();
                for (node, &dn) in d.iter().enumerate() {
                    for c in 0..b.basis.ncols() {
                        let out = (dn >= hi * (1.0 - 1e-12) && v[b.offset + c] > 0.0)
                            || (dn <= lo * (1.0 + 1e-12) && v[b.offset + c] < 0.0);
                        if out && b.basis[(node, c)] > 0.0 {
                            v[b.offset + c] = 0.0;
                        }
                    }
                }
                if self.mass_targets.get(i).is_some_and(|t| t.1) {
                    let gm = &eval.mass_gradients[i][range.clone()];
                    let (dot, norm): (f64, f64) = (
                        gm.iter().zip(&v[range.clone()]).map(|(a, b)| a * b).sum(),
                        gm.iter().map(|a| a * a).sum(),
                    );
                    for (vj, gj) in v[range].iter_mut().zip(gm) {
                        *vj -= dot / norm * gj;
                    }
                }
            }
            let slope: f64 = g.iter().zip(&v).map(|(a, b)| a * b).sum();
            if slope >= 0.0 {
                break;
            }
            // r + slope t = −FEASIBILITY_TOLERANCE / 10: just inside.
            let mut t = -(r + 0.1 * FEASIBILITY_TOLERANCE) / slope;
            for b in &self.blocks {
                t = self.within_bounds(b, x, &v[b.offset..b.offset + b.basis.ncols()], t);
            }
            let mut trial = x.to_vec();
            for (xj, vj) in trial.iter_mut().zip(&v) {
                *xj += t * vj;
            }
            if self.restore_masses(&mut trial).is_err() {
                break;
            }
            x.copy_from_slice(&trial);
            eval = self.evaluate(x)?;
        }
        Ok(eval)
    }

    /// The step `t` along the direction `v` of block `b`'s variables,
    /// shortened to the largest |t| that keeps every node of `b` within the
    /// diameter bounds.
    fn within_bounds(&self, b: &Block, x: &[f64], v: &[f64], mut t: f64) -> f64 {
        let (lo, hi) = (self.settings.diameter_min_m, self.settings.diameter_max_m);
        let d = b.diameters(x);
        let u = &b.basis * DVector::from_column_slice(v);
        for (node, &un) in u.iter().enumerate() {
            let rate = t * un;
            if rate > 0.0 {
                t *= ((hi - d[node]) / rate).clamp(0.0, 1.0);
            } else if rate < 0.0 {
                t *= ((lo - d[node]) / rate).clamp(0.0, 1.0);
            }
        }
        t
    }

    /// The most violated soft requirement as (relative violation r, ∇ₓr).
    fn worst_requirement(&self, eval: &Evaluation) -> Option<(f64, Vec<f64>)> {
        let mut worst: Option<(f64, Vec<f64>)> = None;
        if let Objective::MinMass { fundamental_min_hz } = self.settings.objective {
            let target = (std::f64::consts::TAU * fundamental_min_hz).powi(2);
            let g = eval.eigenvalue_gradients[0].iter().map(|v| -v / target).collect();
            worst = Some((1.0 - eval.eigenvalues[0] / target, g));
        }
        if let (Some(limit), Some((w, gw))) = (self.settings.static_limit, &eval.static_deflection) {
            let w_max = limit.tip_deflection_max_m;
            let r = w.abs() / w_max - 1.0;
            if worst.as_ref().is_none_or(|(rf, _)| r > *rf) {
                worst = Some((r, gw.iter().map(|v| w.signum() * v / w_max).collect()));
            }
        }
        worst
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

    /// Restores each mass constraint exactly by 1-D corrections along the
    /// mass gradient, keeping the nodal diameters d = B x within the bounds
    /// (not the variables: a B-spline's control points may lie outside
    /// while its curve stays inside). Each correction solves the quadratic
    /// link mass for the step, shortened where a node would cross a bound;
    /// the next pass holds the variables that move a node already at a
    /// bound in the direction of travel (B ≥ 0 for every parametrization,
    /// so the other variables leave that node where it is). `Err(link)`
    /// (0-based) when the mass of that link cannot be restored.
    pub fn restore_masses(&self, x: &mut [f64]) -> Result<(), usize> {
        let (lo, hi) = (self.settings.diameter_min_m, self.settings.diameter_max_m);
        let at_bound = BOUND_TOLERANCE * hi;
        for (b, &(target, equality)) in self.blocks.iter().zip(&self.mass_targets) {
            let link = || self.base.links[b.link].clone();
            let mass = |x: &[f64]| link().with_diameters(b.diameters(x)).mass_kg();
            for _ in 0..MASS_RESTORE_PASSES {
                let m = mass(x);
                if (m - target).abs() <= MASS_TOLERANCE * target || (!equality && m <= target) {
                    break;
                }
                let up = target > m;
                let d = b.diameters(x);
                let g = b.basis.transpose()
                    * DVector::from_vec(link().with_diameters(d.clone()).mass_gradient_kg_per_m());
                let blocked: Vec<usize> = (0..d.len())
                    .filter(|&node| {
                        if up {
                            d[node] >= hi - at_bound
                        } else {
                            d[node] <= lo + at_bound
                        }
                    })
                    .collect();
                let v: Vec<f64> = (0..b.basis.ncols())
                    .map(|c| {
                        let held = blocked.iter().any(|&node| b.basis[(node, c)] > 0.0);
                        if held { 0.0 } else { g[c] }
                    })
                    .collect();
                let slope: f64 = g.iter().zip(&v).map(|(a, b)| a * b).sum();
                if slope <= 0.0 {
                    return Err(b.link);
                }
                let mut shifted = x.to_vec();
                for (c, vc) in v.iter().enumerate() {
                    shifted[b.offset + c] += vc;
                }
                let curvature = mass(&shifted) - m - slope;
                let t = self.within_bounds(b, x, &v, smallest_root(curvature, slope, m - target));
                for (c, vc) in v.iter().enumerate() {
                    x[b.offset + c] += t * vc;
                }
            }
            let m = mass(x);
            if (m - target).abs() > MASS_TOLERANCE * target && (equality || m > target) {
                return Err(b.link);
            }
        }
        Ok(())
    }
}

/// Relative violation of a soft requirement (frequency target, deflection
/// limit) accepted at an optimum; the solver does not stop on a small step
/// while the design violates one by more.
pub const FEASIBILITY_TOLERANCE: f64 = 1e-6;

/// Newton corrections of [`Design::restore_requirements`] per step.
const REQUIREMENT_PASSES: usize = 4;

/// Relative distance to a diameter bound at which a node counts as on it.
const BOUND_TOLERANCE: f64 = 1e-14;
/// Relative mass error accepted after restoration (the issue asks 1e-9;
/// the quadratic solve reaches roundoff).
const MASS_TOLERANCE: f64 = 1e-12;
/// Corrections per link: each pass may bring one more node to a bound
/// (a pass that reaches the target ends the loop).
const MASS_RESTORE_PASSES: usize = 64;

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Hub, Link, LumpedBody};

    fn design(parametrization: Parametrization) -> Design {
        let arm = Arm {
            links: vec![Link::uniform(1.0, 20, 69e9, 2766.7, 0.01)],
            hub: Hub::Free { inertia_kg_m2: 0.01 },
            joints: vec![],
            payload: LumpedBody::default(),
            drives: vec![],
            pose_rad: Vec::new(),
        };
        let settings = OptimizationSettings {
            objective: Objective::MaxFundamental,
            static_limit: None,
            links: vec![0],
            parametrization,
            diameter_min_m: 0.005,
            diameter_max_m: 0.012,
            mass: MassTarget::Initial,
            modes_in_bound: 2,
            max_iterations: 10,
            move_limit: 0.1,
            tolerance: 1e-6,
            poses_rad: Vec::new(),
        };
        Design::new(arm, settings)
    }

    /// Regression: restoration clamped the variables to the diameter
    /// bounds, which agrees with bounding d = B x only for nodal variables.
    /// A B-spline whose interior control point lies above d_max while its
    /// curve stays below: the mass is restored exactly, no node leaves the
    /// bounds, and the control point is not pulled back to d_max.
    #[test]
    fn issue_restoration_bounds_the_diameters_not_the_variables() {
        let d = design(Parametrization::Bspline(6));
        let b = &d.blocks[0];
        let (lo, hi) = (d.settings.diameter_min_m, d.settings.diameter_max_m);
        let mut x = vec![0.006, 0.008, 0.0122, 0.0122, 0.008, 0.006];
        let peak = b.diameters(&x).into_iter().fold(0.0f64, f64::max);
        assert!(
            peak < hi && x[2] > hi,
            "the start has a control point above d_max, its curve below"
        );
        d.restore_masses(&mut x).unwrap();
        let mass = d.masses(&x)[0];
        let target = d.mass_targets[0].0;
        assert!((mass - target).abs() <= 1e-12 * target, "mass {mass} vs {target}");
        for v in b.diameters(&x) {
            assert!(
                v >= lo - 1e-15 && v <= hi + 1e-15,
                "node diameter {v} outside [{lo}, {hi}]"
            );
        }
        assert!(
            x.iter().any(|&v| v > hi),
            "control points may lie outside the bounds: {x:?}"
        );
    }

    /// Raising the mass with nodes already at d_max moves only the others.
    #[test]
    fn restoration_holds_nodes_at_a_bound() {
        for p in [
            Parametrization::Nodal,
            Parametrization::Linear,
            Parametrization::Bspline(5),
        ] {
            let d = design(p);
            let b = &d.blocks[0];
            let hi = d.settings.diameter_max_m;
            // A start below the target mass, touching d_max at the root.
            let nodes = b.basis.nrows();
            let start: Vec<f64> = (0..nodes)
                .map(|j| hi - 0.006 * j as f64 / (nodes - 1) as f64)
                .collect();
            let mut x = d.settings.parametrization.fit(&start);
            d.restore_masses(&mut x).unwrap();
            let target = d.mass_targets[0].0;
            assert!((d.masses(&x)[0] - target).abs() <= 1e-12 * target, "{p:?}");
            assert!(
                d.bound_violation_m(&x) <= 1e-15,
                "{p:?}: {}",
                d.bound_violation_m(&x)
            );
        }
    }
}
