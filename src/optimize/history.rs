//! An argmin observer that records every iteration (→ `history.csv`) and
//! reports progress on stderr.

use std::sync::{Arc, Mutex};

use argmin::core::observers::Observe;
use argmin::core::{Error, KV, State as _};

use super::solver::State;

/// One iteration as recorded.
#[derive(Debug, Clone, PartialEq)]
pub struct IterationRecord {
    pub iteration: u64,
    /// f_1..f_m of the design after the iteration (the current one when rejected).
    pub frequencies_hz: Vec<f64>,
    /// Mass of each designed link.
    pub masses_kg: Vec<f64>,
    /// Largest relative violation of the mass constraints.
    pub mass_violation: f64,
    pub move_limit: f64,
    /// Largest relative change of a design variable proposed by the subproblem.
    pub step_norm: f64,
    pub subproblem: String,
    pub accepted: bool,
    /// Mode tracking: which previous mode each new mode resembles most.
    pub mode_order: String,
}

/// Shared record of the run; cloned into the executor.
#[derive(Debug, Clone, Default)]
pub struct History {
    pub records: Arc<Mutex<Vec<IterationRecord>>>,
    targets: Vec<(f64, bool)>,
    progress: bool,
}

impl History {
    pub fn new(targets: Vec<(f64, bool)>, progress: bool) -> Self {
        Self {
            records: Arc::default(),
            targets,
            progress,
        }
    }

    pub fn take(&self) -> Vec<IterationRecord> {
        std::mem::take(&mut *self.records.lock().expect("no observer panicked"))
    }

    fn push(&self, iteration: u64, kv: &KV) {
        let float = |k: &str| kv.get(k).and_then(|v| v.get_float());
        let frequencies_hz: Vec<f64> = (1..).map_while(|i| float(&format!("f{i}_hz"))).collect();
        let masses_kg: Vec<f64> = (1..).map_while(|i| float(&format!("mass{i}_kg"))).collect();
        let mass_violation = masses_kg
            .iter()
            .zip(&self.targets)
            .map(|(m, (t, eq))| {
                if *eq {
                    (m - t).abs() / t
                } else {
                    ((m - t) / t).max(0.0)
                }
            })
            .fold(0.0, f64::max);
        let r = IterationRecord {
            iteration,
            frequencies_hz,
            masses_kg,
            mass_violation,
            move_limit: float("move_limit").unwrap_or(0.0),
            step_norm: float("step_norm").unwrap_or(0.0),
            subproblem: kv.get("subproblem").map(|v| v.as_string()).unwrap_or_default(),
            accepted: kv.get("accepted").and_then(|v| v.get_bool()).unwrap_or(false),
            mode_order: kv.get("mode_order").map(|v| v.as_string()).unwrap_or_default(),
        };
        if self.progress {
            eprintln!(
                "iteration {:>3}: f1 = {:.6} Hz, move limit {:.2e}, {}{}",
                r.iteration,
                r.frequencies_hz.first().copied().unwrap_or(f64::NAN),
                r.move_limit,
                r.subproblem,
                if r.accepted { "" } else { ", rejected" }
            );
        }
        self.records.lock().expect("no observer panicked").push(r);
    }
}

impl Observe<State> for History {
    fn observe_init(&mut self, _name: &str, state: &State, kv: &KV) -> Result<(), Error> {
        self.push(state.get_iter(), kv);
        Ok(())
    }

    fn observe_iter(&mut self, state: &State, kv: &KV) -> Result<(), Error> {
        // argmin counts iterations from 0 and increments after observing.
        self.push(state.get_iter() + 1, kv);
        Ok(())
    }
}
