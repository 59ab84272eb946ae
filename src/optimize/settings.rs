//! `[optimization]` validated (docs/problem-file.md): the objective, the
//! designed links and their parametrization, the bounds, the mass targets,
//! the soft requirements and the solver's knobs; and the checks of settings
//! built in code.

use super::parametrization::Parametrization;
use crate::model::Arm;
use crate::number::Num;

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
    /// Relative step, or relative objective change achieved and predicted
    /// by the step's subproblem, at which to stop. Default 1e-6.
    pub tolerance: f64,
    /// The poses whose lowest fundamental frequency is maximized; empty
    /// means the arm's own pose.
    pub poses_rad: Vec<Vec<f64>>,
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
                "diameter bounds must satisfy 0 < min < max, got [{}, {}]",
                Num(lo),
                Num(hi)
            ));
        }
        if let MassTarget::Max(m) | MassTarget::Equal(m) = &self.mass
            && (m.len() != self.links.len() || m.iter().any(|v| !(v.is_finite() && *v > 0.0)))
        {
            return Err(format!(
                "mass targets need one positive value per designed link, got {m:?}"
            ));
        }
        let elastic = arm.elastic_modes();
        if !(1..=elastic).contains(&self.modes_in_bound) {
            return Err(format!(
                "modes_in_bound must be in 1..={elastic} (the arm's elastic modes), got {}",
                self.modes_in_bound
            ));
        }
        if !(self.move_limit > 0.0 && self.move_limit <= 1.0) {
            return Err(format!(
                "move_limit must be in (0, 1], got {}",
                Num(self.move_limit)
            ));
        }
        if !(self.tolerance > 0.0 && self.tolerance.is_finite()) {
            return Err(format!("tolerance must be > 0, got {}", Num(self.tolerance)));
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
