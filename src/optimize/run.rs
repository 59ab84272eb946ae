//! One shape optimization from start to result: the start design, the
//! argmin executor with the SCP solver and the history observer.

use argmin::core::observers::ObserverMode;
use argmin::core::{Executor, State as _, TerminationReason};

use super::design::{Design, OptimizationSettings};
use super::history::{History, IterationRecord};
use super::solver::BoundScp;
use crate::analysis::{ModalBasis, ModalError};
use crate::model::{Arm, Model};

/// Why an optimization could not run or finish.
#[derive(Debug, thiserror::Error)]
pub enum OptimizeError {
    #[error("modal analysis failed: {0}")]
    Modal(#[from] ModalError),
    #[error("the start design cannot meet the mass constraint of link {link} within the diameter bounds")]
    StartInfeasible { link: usize },
    #[error("the optimizer failed: {0}")]
    Solver(String),
}

/// What an optimization found.
#[derive(Debug, Clone)]
pub struct OptimizationOutcome {
    pub initial_arm: Arm,
    pub optimized_arm: Arm,
    /// Designed links (0-based).
    pub links: Vec<usize>,
    pub initial_fundamental_hz: f64,
    pub optimized_fundamental_hz: f64,
    /// Per designed link.
    pub initial_mass_kg: Vec<f64>,
    pub optimized_mass_kg: Vec<f64>,
    pub iterations: u64,
    /// argmin's termination reason, with the convergence test that fired.
    pub termination: String,
    /// Whether it stopped at `max_iterations` (a success with a warning).
    pub hit_max_iterations: bool,
    /// Set when the start design lay outside the bounds and was projected.
    pub start_note: Option<String>,
    pub history: Vec<IterationRecord>,
}

impl OptimizationOutcome {
    pub fn gain(&self) -> f64 {
        self.optimized_fundamental_hz / self.initial_fundamental_hz
    }
}

/// The fundamental frequency (Hz) of an arm.
pub fn fundamental_hz(arm: &Arm) -> Result<f64, ModalError> {
    Ok(ModalBasis::solve(&Model::new(arm.clone()), 1)?.frequencies_hz()[0])
}

/// Maximizes the fundamental frequency of `arm` under `settings`.
pub fn optimize(
    arm: &Arm,
    settings: &OptimizationSettings,
    progress: bool,
) -> Result<OptimizationOutcome, OptimizeError> {
    let design = Design::new(arm.clone(), settings.clone());
    let (lo, hi) = (settings.diameter_min_m, settings.diameter_max_m);
    let mut x0 = design.initial_variables();
    let outside = x0.iter().any(|&v| v < lo || v > hi) || design.bound_violation_m(&x0) > 0.0;
    x0.iter_mut().for_each(|v| *v = v.clamp(lo, hi));
    let start_note = outside
        .then(|| format!("the start design lies outside [{lo}, {hi}] m and was projected into the bounds"));
    design.restore_masses(&mut x0).ok_or_else(|| {
        let link = design.blocks[0].link + 1;
        OptimizeError::StartInfeasible { link }
    })?;
    let initial_fundamental_hz = fundamental_hz(arm)?;
    let initial_mass_kg = settings.links.iter().map(|&k| arm.links[k].mass_kg()).collect();
    let history = History::new(design.mass_targets.clone(), progress);
    let solver = BoundScp::new(settings.move_limit, settings.tolerance);
    let result = Executor::new(design.clone(), solver)
        .configure(|s| s.param(x0).max_iters(settings.max_iterations))
        .add_observer(history.clone(), ObserverMode::Always)
        .run()
        .map_err(|e| OptimizeError::Solver(e.to_string()))?;
    let state = result.state();
    let x = state
        .get_param()
        .cloned()
        .ok_or_else(|| OptimizeError::Solver("no design returned".into()))?;
    let reason = state.get_termination_reason().cloned();
    let hit_max_iterations = matches!(reason, Some(TerminationReason::MaxItersReached));
    let termination = match (&reason, result.solver().convergence()) {
        (Some(TerminationReason::SolverConverged), Some(why)) => format!("Solver converged: {why}"),
        (Some(r), _) => r.text().to_string(),
        (None, _) => "not terminated".to_string(),
    };
    let optimized_arm = design.arm(&x);
    Ok(OptimizationOutcome {
        initial_arm: arm.clone(),
        optimized_fundamental_hz: fundamental_hz(&optimized_arm)?,
        optimized_mass_kg: design.masses(&x),
        optimized_arm,
        links: settings.links.clone(),
        initial_fundamental_hz,
        initial_mass_kg,
        iterations: state.get_iter(),
        termination,
        hit_max_iterations,
        start_note,
        history: history.take(),
    })
}
