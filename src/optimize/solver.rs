//! The optimizer as an argmin [`Solver`] (the only file that implements
//! it): sequential convex programming with a bound formulation.
//!
//! Each iteration linearizes the lowest eigenvalues, the link masses and
//! the static deflection at the current design, solves the subproblem of
//! [`super::subproblem`] within a move limit, restores the mass
//! constraints exactly (max-fundamental), and evaluates the trial design.
//! The step is accepted only if it lowers the merit, the objective plus
//! [`PENALTY`] times the summed violations of the soft requirements (a
//! frequency target, a deflection limit): for max-fundamental without a
//! deflection limit, only if the true fundamental frequency rises. A run
//! whose move limit collapses short of a requirement goes on once at
//! [`PENALTY_UNREACHABLE`], so that it returns the design that misses it
//! least. The move limit
//! grows after an accepted step whose gain matches the prediction and
//! shrinks after a rejected one. It stops when the accepted step falls
//! below the tolerance, or the relative merit change does together with
//! the change the subproblem predicted for that step (a small gain the
//! subproblem did not expect is a step cut short by the linearization,
//! not an optimum); when the move limit falls below the tolerance; or at
//! `max_iterations`.

use argmin::core::{Error, IterState, KV, Problem, Solver, State as _, TerminationReason, TerminationStatus};

use super::design::{Design, Evaluation, FEASIBILITY_TOLERANCE};
use super::history::{self, IterationRecord, Records};
use super::settings::Objective;
use super::subproblem::{self, ClarabelStatus, PENALTY, PENALTY_UNREACHABLE, Step};

/// argmin's state: design variables as `Vec<f64>` (argmin-math does not
/// follow nalgebra 0.35); the cost is the solver's merit.
pub type State = IterState<Vec<f64>, (), (), (), (), f64>;

/// Move limit growth after a good step and shrink after a rejected one.
const GROW: f64 = 1.5;
const SHRINK: f64 = 0.5;
/// A step is "good" when the true gain reaches this share of the predicted.
const GOOD_RATIO: f64 = 0.5;

/// Sequential convex programming on a [`Design`].
#[derive(Debug, Clone)]
pub struct BoundScp {
    /// The largest move limit (the problem file's `move_limit`).
    max_move: f64,
    /// The current move limit.
    pub move_limit: f64,
    tolerance: f64,
    current: Option<Evaluation>,
    /// Set when a stopping test passes, read by `terminate`.
    stop: Option<Stop>,
    /// Subproblems that failed since the last one that was solved.
    failures_in_a_row: u64,
    /// The last failure's reason, for the termination message.
    last_failure: Option<String>,
    /// Every iteration, typed.
    pub records: Records,
    /// The start's fundamental frequency (Hz) and designed mass (kg): the
    /// merit's scales.
    scale: (f64, f64),
    /// The weight of the soft requirements' violation in the merit and of
    /// their slack in the subproblem.
    penalty: f64,
}

/// Why the solver stops.
#[derive(Debug, Clone, PartialEq)]
pub enum Stop {
    /// A convergence test passed (which one, in words).
    Converged(String),
    /// The subproblem solver failed until the move limit collapsed: no
    /// step was ever found, which is a solver failure, not an optimum.
    SubproblemsFailed(String),
}

impl BoundScp {
    pub fn new(move_limit: f64, tolerance: f64) -> Self {
        Self {
            max_move: move_limit,
            move_limit,
            tolerance,
            current: None,
            stop: None,
            failures_in_a_row: 0,
            last_failure: None,
            records: Records::default(),
            scale: (1.0, 1.0),
            penalty: PENALTY,
        }
    }

    /// The objective in units of the start's plus the penalty times the
    /// violation of the soft requirements: lower is better.
    fn merit(&self, design: &Design, eval: &Evaluation) -> f64 {
        let objective = match design.settings.objective {
            Objective::MaxFundamental => -eval.fundamental_hz() / self.scale.0,
            Objective::MinMass { .. } => eval.total_mass_kg() / self.scale.1,
        };
        objective + self.penalty * design.soft_violation(eval)
    }

    /// The merit the subproblem predicts after `step` from `eval`.
    fn predicted_merit(&self, design: &Design, eval: &Evaluation, step: &Step) -> f64 {
        let objective = match design.settings.objective {
            Objective::MaxFundamental => {
                -(step.bound * eval.eigenvalues[0]).max(0.0).sqrt() / std::f64::consts::TAU / self.scale.0
            }
            Objective::MinMass { .. } => eval.total_mass_kg() * (1.0 + step.bound) / self.scale.1,
        };
        objective + self.penalty * step.slack
    }

    /// The evaluation at the current design.
    pub fn current(&self) -> Option<&Evaluation> {
        self.current.as_ref()
    }

    /// Why it stopped, when a test of its own fired.
    pub fn stop(&self) -> Option<&Stop> {
        self.stop.as_ref()
    }
}

/// Mode order of `new` against `old` by the largest |φ_newᵀ φ_old| /
/// (‖φ_new‖ ‖φ_old‖): "1 2 3" when no two modes swapped.
fn tracked_order(old: &Evaluation, new: &Evaluation) -> String {
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    new.shapes
        .iter()
        .map(|s| {
            let best = (0..old.shapes.len())
                .max_by(|&i, &j| {
                    let c = |k: usize| {
                        dot(s, &old.shapes[k]).powi(2) / (dot(s, s) * dot(&old.shapes[k], &old.shapes[k]))
                    };
                    c(i).total_cmp(&c(j))
                })
                .unwrap_or(0);
            (best + 1).to_string()
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// What one iteration leaves in the history.
struct Outcome<'a> {
    eval: &'a Evaluation,
    step: f64,
    status: Option<ClarabelStatus>,
    accepted: bool,
    order: String,
}

impl BoundScp {
    fn record(&self, design: &Design, iteration: u64, o: Outcome<'_>) {
        let mass_violation = o
            .eval
            .masses
            .iter()
            .zip(&design.mass_targets)
            .map(|(m, (t, eq))| {
                if *eq {
                    (m - t).abs() / t
                } else {
                    ((m - t) / t).max(0.0)
                }
            })
            .fold(design.worst_violation(o.eval), f64::max);
        history::push(
            &self.records,
            IterationRecord {
                iteration,
                frequencies_hz: o.eval.frequencies_hz(),
                masses_kg: o.eval.masses.clone(),
                mass_violation,
                move_limit: self.move_limit,
                step_norm: o.step,
                subproblem: o.status,
                accepted: o.accepted,
                mode_order: o.order,
            },
        );
    }
}

impl Solver<Design, State> for BoundScp {
    fn name(&self) -> &str {
        "bound-formulation SCP (Clarabel subproblems)"
    }

    fn init(&mut self, problem: &mut Problem<Design>, state: State) -> Result<(State, Option<KV>), Error> {
        let x = state
            .get_param()
            .ok_or_else(|| argmin::core::ArgminError::NotInitialized {
                text: "the initial design".into(),
            })?;
        let eval = problem.problem("evaluate", |d| Ok(d.evaluate(x)?))?;
        self.scale = (eval.fundamental_hz(), eval.total_mass_kg());
        let cost = problem
            .problem
            .as_ref()
            .map_or(-eval.fundamental_hz(), |d| self.merit(d, &eval));
        let order = (1..=eval.eigenvalues.len())
            .map(|i| i.to_string())
            .collect::<Vec<_>>()
            .join(" ");
        let design = problem.problem.as_ref();
        if let Some(d) = design {
            self.record(
                d,
                0,
                Outcome {
                    eval: &eval,
                    step: 0.0,
                    status: None,
                    accepted: true,
                    order,
                },
            );
        }
        self.current = Some(eval);
        Ok((state.cost(cost), None))
    }

    fn next_iter(
        &mut self,
        problem: &mut Problem<Design>,
        mut state: State,
    ) -> Result<(State, Option<KV>), Error> {
        let iteration = state.get_iter() + 1;
        let (Some(x), Some(current)) = (state.take_param(), self.current.clone()) else {
            return Err(argmin::core::ArgminError::NotInitialized {
                text: "the design and its evaluation".into(),
            }
            .into());
        };
        let Some(design) = problem.problem.clone() else {
            return Err(argmin::core::ArgminError::NotInitialized {
                text: "the design space".into(),
            }
            .into());
        };
        let m0 = self.merit(&design, &current);
        let missed = design.misses_requirement(&current);
        let rejected = |solver: &mut Self, step: f64, status: Option<ClarabelStatus>| {
            solver.move_limit *= SHRINK;
            solver.record(
                &design,
                iteration,
                Outcome {
                    eval: &current,
                    step,
                    status,
                    accepted: false,
                    order: "-".into(),
                },
            );
            solver.check_move_limit(missed);
        };
        let lp = problem.problem("subproblem", |d| {
            Ok(subproblem::solve(d, &x, &current, self.move_limit, self.penalty))
        })?;
        let step = match lp {
            Ok(step) => {
                self.failures_in_a_row = 0;
                step
            }
            Err(e) => {
                // No step at this move limit: shrink it and stay.
                self.failures_in_a_row += 1;
                self.last_failure = Some(e.to_string());
                rejected(self, 0.0, e.status());
                return Ok((state.param(x).cost(m0), None));
            }
        };
        let mut trial: Vec<f64> = x.iter().zip(&step.delta).map(|(a, b)| a + b).collect();
        let rel_step = step
            .delta
            .iter()
            .zip(&x)
            .fold(0.0f64, |m, (d, v)| m.max((d / v).abs()));
        design.clamp_to_bounds(&mut trial);
        let restored = design.restore_masses(&mut trial).is_ok();
        let evaluated = if restored && design.bound_violation_m(&trial) <= BOUND_SLACK_M {
            let eval = problem.problem("evaluate", |d| Ok(d.evaluate(&trial)?))?;
            // The corrections take back the linearization's O(step²) miss
            // of a requirement the subproblem expected to meet; one it
            // expected to miss (out of reach at this move limit) is left
            // to the merit, or they would drag the trial to the bounds.
            Some(
                if design.misses_requirement(&eval) && step.slack <= FEASIBILITY_TOLERANCE {
                    problem.problem("restore", |d| Ok(d.restore_requirements(&mut trial, eval)?))?
                } else {
                    eval
                },
            )
        } else {
            None
        };
        let Some(eval) = evaluated.filter(|e| self.merit(&design, e) < m0) else {
            rejected(self, rel_step, Some(step.status));
            return Ok((state.param(x).cost(m0), None));
        };
        let m1 = self.merit(&design, &eval);
        let predicted = m0 - self.predicted_merit(&design, &current, &step);
        if m0 - m1 >= GOOD_RATIO * predicted {
            self.move_limit = (self.move_limit * GROW).min(self.max_move);
        }
        let order = tracked_order(&current, &eval);
        self.record(
            &design,
            iteration,
            Outcome {
                eval: &eval,
                step: rel_step,
                status: Some(step.status),
                accepted: true,
                order,
            },
        );
        let change = (m0 - m1) / m0.abs();
        // What the subproblem expected of this step: a small change it did
        // not expect is a step cut short by the linearization's error (a
        // poor model of the merit at this move limit), not an optimum.
        let expected = predicted / m0.abs();
        if design.misses_requirement(&eval) {
            // Small steps towards a requirement not yet met are progress.
        } else if rel_step < self.tolerance {
            self.stop = Some(Stop::Converged(format!(
                "relative step {rel_step:.3e} < tolerance {:e}",
                self.tolerance
            )));
        } else if change < self.tolerance && expected < self.tolerance {
            self.stop = Some(Stop::Converged(format!(
                "relative objective change {change:.3e} (predicted {expected:.3e}) < tolerance {:e}",
                self.tolerance
            )));
        }
        self.current = Some(eval);
        Ok((state.param(trial).cost(m1), None))
    }

    fn terminate(&mut self, _state: &State) -> TerminationStatus {
        match &self.stop {
            Some(Stop::Converged(_)) => TerminationStatus::Terminated(TerminationReason::SolverConverged),
            Some(Stop::SubproblemsFailed(why)) => {
                TerminationStatus::Terminated(TerminationReason::SolverExit(why.clone()))
            }
            None => TerminationStatus::NotTerminated,
        }
    }
}

/// Nodal bounds may be exceeded by roundoff of B x, never more.
const BOUND_SLACK_M: f64 = 1e-15;

impl BoundScp {
    /// A collapsed move limit ends the run: converged when steps were
    /// found but none improved (no improving step nearby), a solver failure
    /// when it collapsed on failed subproblems (at a feasible design Δ = 0
    /// is always feasible, so a sound subproblem never fails). Collapsed on
    /// steps that were solved but not taken while a soft requirement is
    /// `missed`, the run goes on once from here at the full move limit with
    /// [`PENALTY_UNREACHABLE`], which makes its end the design that misses
    /// the requirement least.
    fn check_move_limit(&mut self, missed: bool) {
        if self.move_limit >= self.tolerance {
            return;
        }
        if missed && self.failures_in_a_row == 0 && self.penalty < PENALTY_UNREACHABLE {
            self.penalty = PENALTY_UNREACHABLE;
            self.move_limit = self.max_move;
            return;
        }
        let collapsed = format!(
            "move limit {:.3e} < tolerance {:e}",
            self.move_limit, self.tolerance
        );
        self.stop = Some(if self.failures_in_a_row > 0 {
            Stop::SubproblemsFailed(format!(
                "the subproblems failed ({} in a row; last: {}) until the {collapsed}",
                self.failures_in_a_row,
                self.last_failure.as_deref().unwrap_or("unknown")
            ))
        } else {
            Stop::Converged(collapsed)
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Regression: with every Clarabel call failing, the move limit
    /// collapsed and the run reported "converged" (exit 0). A collapse on
    /// failed subproblems is argmin's `SolverExit`; one on rejected (solved
    /// but not improving) steps is convergence.
    #[test]
    fn issue_a_move_limit_collapsed_by_failures_is_a_solver_exit() {
        let mut failed = BoundScp::new(0.1, 1e-6);
        failed.failures_in_a_row = 18;
        failed.last_failure =
            Some("the subproblem solver stopped without a solution (Clarabel: numerical error)".into());
        failed.move_limit = 1e-7;
        failed.check_move_limit(false);
        match failed.terminate(&State::new()) {
            TerminationStatus::Terminated(TerminationReason::SolverExit(why)) => {
                assert!(
                    why.contains("18 in a row") && why.contains("numerical error"),
                    "{why}"
                )
            }
            other => panic!("{other:?}"),
        }
        let mut rejected = BoundScp::new(0.1, 1e-6);
        rejected.move_limit = 1e-7;
        rejected.check_move_limit(false);
        assert_eq!(
            rejected.terminate(&State::new()),
            TerminationStatus::Terminated(TerminationReason::SolverConverged)
        );
        let mut running = BoundScp::new(0.1, 1e-6);
        running.check_move_limit(false);
        assert_eq!(running.terminate(&State::new()), TerminationStatus::NotTerminated);
    }

    /// A collapse while a requirement is missed goes on once, from the
    /// full move limit at the larger penalty; the next collapse ends it.
    #[test]
    fn a_collapse_short_of_a_requirement_raises_the_penalty_once() {
        let mut missing = BoundScp::new(0.1, 1e-6);
        missing.move_limit = 1e-7;
        missing.check_move_limit(true);
        assert_eq!(missing.terminate(&State::new()), TerminationStatus::NotTerminated);
        assert_eq!((missing.penalty, missing.move_limit), (PENALTY_UNREACHABLE, 0.1));
        missing.move_limit = 1e-7;
        missing.check_move_limit(true);
        assert_eq!(
            missing.terminate(&State::new()),
            TerminationStatus::Terminated(TerminationReason::SolverConverged)
        );
    }
}
