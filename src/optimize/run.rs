//! One shape optimization from start to result: the start design, the
//! argmin executor with the SCP solver and the history observer.

use argmin::core::observers::ObserverMode;
use argmin::core::{Executor, State as _, TerminationReason};

use super::design::{Design, Evaluation, FEASIBILITY_TOLERANCE};
use super::history::{self, IterationRecord, OnIteration, Progress};
use super::settings::{Objective, OptimizationSettings};
use super::solver::{BoundScp, Stop};
use crate::analysis::{ModalBasis, ModalError};
use crate::model::{Arm, Model};
use crate::number::{Num, plain};

/// Why an optimization could not run or finish.
#[derive(Debug, thiserror::Error)]
pub enum OptimizeError {
    #[error("modal analysis failed")]
    Modal(#[from] ModalError),
    #[error("the start design cannot meet the mass constraint of link {link} within the diameter bounds")]
    StartInfeasible { link: usize },
    #[error("the optimizer failed: {0}")]
    Solver(String),
    #[error("invalid arm")]
    Arm(#[from] crate::model::ArmError),
    #[error("invalid optimization settings: {0}")]
    Settings(String),
}

/// What an optimization found.
#[derive(Debug, Clone)]
pub struct OptimizationOutcome {
    pub initial_arm: Arm,
    pub optimized_arm: Arm,
    /// Designed links (0-based).
    pub links: Vec<usize>,
    /// The lowest fundamental frequency over the optimized poses.
    pub initial_fundamental_hz: f64,
    pub optimized_fundamental_hz: f64,
    /// Per designed link.
    pub initial_mass_kg: Vec<f64>,
    pub optimized_mass_kg: Vec<f64>,
    pub iterations: u64,
    /// argmin's termination reason, with the test that fired.
    pub termination: String,
    /// Set when the solver failed (argmin's `SolverExit`): the run found
    /// no step because the subproblem solver failed; exit 1.
    pub solver_failure: Option<String>,
    /// Whether it stopped at `max_iterations` (a success with a warning).
    pub hit_max_iterations: bool,
    /// Set when the start design lay outside the bounds and was projected.
    pub start_note: Option<String>,
    pub history: Vec<IterationRecord>,
    pub objective: Objective,
    /// With a static deflection limit: the last tip's deflection under
    /// gravity at the start and at the optimum, m.
    pub static_tip_deflection_m: Option<(f64, f64)>,
    /// A requirement the returned design misses (the frequency target of
    /// min-mass, the deflection limit): no design within the bounds met it
    /// nearby; exit 1.
    pub unmet: Option<String>,
}

impl OptimizationOutcome {
    /// Why the run counts as failed (exit 1): the subproblem solver failed,
    /// or the design misses a requirement.
    pub fn failure(&self) -> Option<&String> {
        self.solver_failure.as_ref().or(self.unmet.as_ref())
    }

    pub fn gain(&self) -> f64 {
        self.optimized_fundamental_hz / self.initial_fundamental_hz
    }
}

/// What the design at `end` misses, in words (`None` when it meets every
/// requirement to [`FEASIBILITY_TOLERANCE`]). The same tests as the
/// solver's ([`Design::misses_requirement`]), so a failed run always says why.
fn unmet(design: &Design, end: &Evaluation) -> Option<String> {
    let settings = &design.settings;
    let mut missed = Vec::new();
    if let Objective::MinMass { fundamental_min_hz } = settings.objective
        && design.frequency_violation(end) > FEASIBILITY_TOLERANCE
    {
        missed.push(format!(
            "fundamental_min_hz = {} Hz is not reached (best {} Hz)",
            Num(fundamental_min_hz),
            plain(end.fundamental_hz(), 7)
        ));
    }
    if let (Some(limit), Some((w, _))) = (settings.static_limit, &end.static_deflection)
        && design.deflection_violation(end) > FEASIBILITY_TOLERANCE
    {
        missed.push(format!(
            "static_tip_deflection_max_m = {} m is exceeded ({} m)",
            Num(limit.tip_deflection_max_m),
            plain(*w, 7)
        ));
    }
    (!missed.is_empty()).then(|| {
        format!(
            "{} within the diameter bounds: the returned design is the closest the optimizer found",
            missed.join(" and ")
        )
    })
}

/// The lowest fundamental frequency (Hz) of `arm` over the poses of
/// `settings` (its own pose when they give none).
pub fn worst_fundamental_hz(arm: &Arm, settings: &OptimizationSettings) -> Result<f64, ModalError> {
    settings
        .posed(arm)
        .iter()
        .map(fundamental_hz)
        .try_fold(f64::INFINITY, |m, f| Ok(m.min(f?)))
}

/// The fundamental frequency (Hz) of an arm.
pub fn fundamental_hz(arm: &Arm) -> Result<f64, ModalError> {
    let f = ModalBasis::solve(&Model::new(arm.clone()), 1)?.frequencies_hz();
    f.first().copied().ok_or(ModalError::NonFinite {
        what: "natural frequencies (the model has no elastic mode)",
    })
}

/// Optimizes `arm` under `settings` (the largest fundamental frequency, or
/// the least mass that reaches a frequency); `on_iteration` sees each
/// iteration as it completes.
pub fn optimize(
    arm: &Arm,
    settings: &OptimizationSettings,
    on_iteration: Option<OnIteration>,
) -> Result<OptimizationOutcome, OptimizeError> {
    arm.validate()?;
    settings.check(arm).map_err(OptimizeError::Settings)?;
    let design = Design::new(arm.clone(), settings.clone());
    let (lo, hi) = (settings.diameter_min_m, settings.diameter_max_m);
    let mut x0 = design.initial_variables();
    let outside = x0.iter().any(|&v| v < lo || v > hi) || design.bound_violation_m(&x0) > 0.0;
    // Each parametrization's basis is nonnegative with rows summing to 1,
    // so variables inside the bounds give diameters inside them.
    x0.iter_mut().for_each(|v| *v = v.clamp(lo, hi));
    let start_note = outside.then(|| {
        format!(
            "the start design lies outside [{}, {}] m and was projected into the bounds",
            Num(lo),
            Num(hi)
        )
    });
    design
        .restore_masses(&mut x0)
        .map_err(|link| OptimizeError::StartInfeasible { link: link + 1 })?;
    let initial_fundamental_hz = worst_fundamental_hz(arm, settings)?;
    let x0_start = x0.clone();
    let initial_mass_kg = settings.links.iter().map(|&k| arm.links[k].mass_kg()).collect();
    let solver = BoundScp::new(settings.move_limit, settings.tolerance);
    let records = solver.records.clone();
    let mut executor =
        Executor::new(design.clone(), solver).configure(|s| s.param(x0).max_iters(settings.max_iterations));
    if let Some(on_iteration) = on_iteration {
        executor = executor.add_observer(
            Progress {
                records: records.clone(),
                on_iteration,
            },
            ObserverMode::Always,
        );
    }
    let result = executor.run().map_err(|e| OptimizeError::Solver(e.to_string()))?;
    let state = result.state();
    let x = state
        .get_param()
        .cloned()
        .ok_or_else(|| OptimizeError::Solver("no design returned".into()))?;
    let reason = state.get_termination_reason().cloned();
    let hit_max_iterations = matches!(reason, Some(TerminationReason::MaxItersReached));
    let termination = match (&reason, result.solver().stop()) {
        (Some(TerminationReason::SolverConverged), Some(Stop::Converged(why))) => {
            format!("Solver converged: {why}")
        }
        (Some(TerminationReason::SolverExit(why)), _) => format!("Solver exit: {why}"),
        (Some(r), _) => r.text().to_string(),
        (None, _) => "not terminated".to_string(),
    };
    let solver_failure = match &reason {
        Some(TerminationReason::SolverExit(why)) => Some(why.clone()),
        _ => None,
    };
    let optimized_arm = design.arm(&x);
    let (start, end) = (design.evaluate(&x0_start)?, design.evaluate(&x)?);
    let static_tip_deflection_m = match (&start.static_deflection, &end.static_deflection) {
        (Some((a, _)), Some((b, _))) => Some((*a, *b)),
        _ => None,
    };
    // Stopped by the iteration limit, the design may still be on its way.
    let unmet = unmet(&design, &end).map(|why| {
        if hit_max_iterations {
            format!(
                "{why} in max_iterations = {} iterations; more may get closer",
                settings.max_iterations
            )
        } else {
            why
        }
    });
    Ok(OptimizationOutcome {
        objective: settings.objective,
        static_tip_deflection_m,
        unmet,
        initial_arm: arm.clone(),
        optimized_fundamental_hz: worst_fundamental_hz(&optimized_arm, settings)?,
        optimized_mass_kg: design.masses(&x),
        optimized_arm,
        links: settings.links.clone(),
        initial_fundamental_hz,
        initial_mass_kg,
        iterations: state.get_iter(),
        termination,
        solver_failure,
        hit_max_iterations,
        start_note,
        history: history::take(&records),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Hub, Link, LumpedBody};
    use crate::optimize::{MassTarget, Parametrization, StaticLimit};

    /// A min-mass cantilever design for 25 Hz with a 1 mm deflection limit.
    fn design() -> Design {
        let arm = Arm {
            links: vec![Link::uniform(1.0, 4, 69e9, 2766.7, 0.01)],
            hub: Hub::Clamped,
            joints: vec![],
            payload: LumpedBody::default(),
            drives: vec![],
            pose_rad: Vec::new(),
        };
        let settings = OptimizationSettings {
            objective: Objective::MinMass {
                fundamental_min_hz: 25.0,
            },
            static_limit: Some(StaticLimit {
                tip_deflection_max_m: 1e-3,
                gravity_m_s2: 9.81,
            }),
            links: vec![0],
            parametrization: Parametrization::Nodal,
            diameter_min_m: 0.005,
            diameter_max_m: 0.02,
            mass: MassTarget::Initial,
            modes_in_bound: 1,
            max_iterations: 10,
            move_limit: 0.1,
            tolerance: 1e-6,
            poses_rad: Vec::new(),
        };
        Design::new(arm, settings)
    }

    fn evaluation(lambda: f64, w: f64) -> Evaluation {
        Evaluation {
            eigenvalues: vec![lambda],
            eigenvalue_gradients: vec![vec![0.0; 5]],
            shapes: vec![vec![]],
            masses: vec![0.2],
            mass_gradients: vec![vec![0.0; 5]],
            static_deflection: Some((w, vec![0.0; 5])),
        }
    }

    /// Regression (adversarial run): λ₁ short of λ* by 1.5e-6 relative is
    /// f short of 25 Hz by only 7.5e-7, which the message tested in Hz
    /// against the tolerance while the solver tests λ: the run failed with
    /// an empty reason. Every violation the solver sees is now named, and
    /// one below the tolerance is none.
    #[test]
    fn a_failed_design_says_which_requirement_it_misses() {
        let d = design();
        let target = (std::f64::consts::TAU * 25.0).powi(2);
        let short = evaluation(target * (1.0 - 1.5e-6), -1e-3);
        assert!(d.misses_requirement(&short));
        let why = unmet(&d, &short).expect("the solver counts it as failed");
        assert!(
            why.starts_with("fundamental_min_hz = 25 Hz is not reached (best 24.99998 Hz) within"),
            "{why}"
        );
        let sags = evaluation(target, -1e-3 * (1.0 + 2e-6));
        let why = unmet(&d, &sags).expect("the solver counts it as failed");
        assert!(
            why.starts_with("static_tip_deflection_max_m = 0.001 m is exceeded (-0.001000002 m) within"),
            "{why}"
        );
        let met = evaluation(target * (1.0 - 0.5e-6), 1e-3 * (1.0 + 0.5e-6));
        assert!(!d.misses_requirement(&met));
        assert_eq!(unmet(&d, &met), None);
    }
}
