//! The optimizer as an argmin [`Solver`] (the only file that implements
//! it): sequential convex programming with a bound formulation.
//!
//! Each iteration linearizes the lowest eigenvalues and the link masses at
//! the current design, solves the subproblem of [`super::subproblem`]
//! within a move limit, restores the mass constraints exactly, and
//! evaluates the trial design. The step is accepted only if the true
//! fundamental frequency rises and the design is feasible; the move limit
//! grows after an accepted step whose gain matches the prediction and
//! shrinks after a rejected one. It stops when the accepted step or the
//! relative objective change falls below the tolerance, when the move
//! limit does, or at `max_iterations`.

use argmin::core::{
    CostFunction, Error, IterState, KV, KvValue, Problem, Solver, State as _, TerminationReason,
    TerminationStatus,
};

use super::design::{Design, Evaluation};
use super::subproblem;

/// argmin's state: design variables as `Vec<f64>` (argmin-math does not
/// follow nalgebra 0.35), cost = −f₁ in Hz.
pub type State = IterState<Vec<f64>, (), (), (), (), f64>;

impl CostFunction for Design {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, x: &Self::Param) -> Result<f64, Error> {
        Ok(-self.evaluate(x)?.fundamental_hz())
    }
}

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
    /// Set when a convergence test passes, read by `terminate`.
    converged: Option<String>,
}

impl BoundScp {
    pub fn new(move_limit: f64, tolerance: f64) -> Self {
        Self {
            max_move: move_limit,
            move_limit,
            tolerance,
            current: None,
            converged: None,
        }
    }

    /// The evaluation at the current design.
    pub fn current(&self) -> Option<&Evaluation> {
        self.current.as_ref()
    }

    /// Why it converged, when it did.
    pub fn convergence(&self) -> Option<&str> {
        self.converged.as_deref()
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

fn record(
    kv: &mut KV,
    eval: &Evaluation,
    move_limit: f64,
    step: f64,
    status: &str,
    accepted: bool,
    order: &str,
) {
    for (i, f) in eval.frequencies_hz().iter().enumerate() {
        kv.insert(format!("f{}_hz", i + 1), KvValue::Float(*f));
    }
    for (k, m) in eval.masses.iter().enumerate() {
        kv.insert(format!("mass{}_kg", k + 1), KvValue::Float(*m));
    }
    kv.insert("move_limit", KvValue::Float(move_limit));
    kv.insert("step_norm", KvValue::Float(step));
    kv.insert("subproblem", KvValue::Str(status.to_string()));
    kv.insert("accepted", KvValue::Bool(accepted));
    kv.insert("mode_order", KvValue::Str(order.to_string()));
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
        let cost = -eval.fundamental_hz();
        let mut kv = KV::new();
        let order = (1..=eval.eigenvalues.len())
            .map(|i| i.to_string())
            .collect::<Vec<_>>()
            .join(" ");
        record(&mut kv, &eval, self.move_limit, 0.0, "start", true, &order);
        self.current = Some(eval);
        Ok((state.cost(cost), Some(kv)))
    }

    fn next_iter(
        &mut self,
        problem: &mut Problem<Design>,
        mut state: State,
    ) -> Result<(State, Option<KV>), Error> {
        let x = state.take_param().expect("the state holds the design");
        let current = self.current.clone().expect("init evaluated the design");
        let f0 = current.fundamental_hz();
        let mut kv = KV::new();
        let lp = problem.problem("subproblem", |d| {
            Ok(subproblem::solve(d, &x, &current, self.move_limit))
        });
        let step = match lp? {
            Ok(step) => step,
            Err(e) => {
                // No step at this move limit: shrink it and stay.
                self.move_limit *= SHRINK;
                record(
                    &mut kv,
                    &current,
                    self.move_limit,
                    0.0,
                    &e.to_string(),
                    false,
                    "-",
                );
                self.check_move_limit();
                return Ok((state.param(x).cost(-f0), Some(kv)));
            }
        };
        let mut trial: Vec<f64> = x.iter().zip(&step.delta).map(|(a, b)| a + b).collect();
        let rel_step = step
            .delta
            .iter()
            .zip(&x)
            .fold(0.0f64, |m, (d, v)| m.max((d / v).abs()));
        let restored = problem.problem("restore", |d| Ok(d.restore_masses(&mut trial)))?;
        let evaluated = match restored {
            Some(()) if problem.problem("bounds", |d| Ok(d.bound_violation_m(&trial)))? <= BOUND_SLACK_M => {
                Some(problem.problem("evaluate", |d| Ok(d.evaluate(&trial)?))?)
            }
            _ => None,
        };
        let Some(eval) = evaluated.filter(|e| e.fundamental_hz() > f0) else {
            self.move_limit *= SHRINK;
            record(
                &mut kv,
                &current,
                self.move_limit,
                rel_step,
                step.status,
                false,
                "-",
            );
            self.check_move_limit();
            return Ok((state.param(x).cost(-f0), Some(kv)));
        };
        let f1 = eval.fundamental_hz();
        let predicted = (step.bound * current.eigenvalues[0]).max(0.0).sqrt() / std::f64::consts::TAU - f0;
        if f1 - f0 >= GOOD_RATIO * predicted {
            self.move_limit = (self.move_limit * GROW).min(self.max_move);
        }
        let order = tracked_order(&current, &eval);
        record(
            &mut kv,
            &eval,
            self.move_limit,
            rel_step,
            step.status,
            true,
            &order,
        );
        let change = (f1 - f0) / f0;
        if rel_step < self.tolerance {
            self.converged = Some(format!(
                "relative step {rel_step:.3e} < tolerance {:e}",
                self.tolerance
            ));
        } else if change < self.tolerance {
            self.converged = Some(format!(
                "relative objective change {change:.3e} < tolerance {:e}",
                self.tolerance
            ));
        }
        self.current = Some(eval);
        Ok((state.param(trial).cost(-f1), Some(kv)))
    }

    fn terminate(&mut self, _state: &State) -> TerminationStatus {
        if self.converged.is_some() {
            TerminationStatus::Terminated(TerminationReason::SolverConverged)
        } else {
            TerminationStatus::NotTerminated
        }
    }
}

/// Nodal bounds may be exceeded by roundoff of B x, never more.
const BOUND_SLACK_M: f64 = 1e-15;

impl BoundScp {
    fn check_move_limit(&mut self) {
        if self.move_limit < self.tolerance {
            self.converged = Some(format!(
                "move limit {:.3e} < tolerance {:e}",
                self.move_limit, self.tolerance
            ));
        }
    }
}
