//! The iteration history of an optimization (→ `history.csv`): the solver
//! records every iteration as a typed [`IterationRecord`]; an argmin
//! observer hands each new record to the caller's progress callback.

use std::sync::{Arc, Mutex};

use argmin::core::observers::Observe;
use argmin::core::{Error, KV};

use super::solver::State;
use super::subproblem::ClarabelStatus;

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
    /// Clarabel's status for this iteration's subproblem; `None` at the
    /// start and when the subproblem could not be set up.
    pub subproblem: Option<ClarabelStatus>,
    pub accepted: bool,
    /// Mode tracking: which previous mode each new mode resembles most.
    pub mode_order: String,
}

/// A callback for each iteration as it completes (a progress display).
pub type OnIteration = Arc<dyn Fn(&IterationRecord) + Send + Sync>;

/// The records of one run, shared by the solver (which writes them) and
/// the observer (which reports them).
pub type Records = Arc<Mutex<Vec<IterationRecord>>>;

/// Appends a record.
pub fn push(records: &Records, r: IterationRecord) {
    records.lock().unwrap_or_else(|e| e.into_inner()).push(r);
}

/// Takes all records out.
pub fn take(records: &Records) -> Vec<IterationRecord> {
    std::mem::take(&mut *records.lock().unwrap_or_else(|e| e.into_inner()))
}

/// The observer: calls `on_iteration` with each newest record.
pub struct Progress {
    pub records: Records,
    pub on_iteration: OnIteration,
}

impl Progress {
    fn report(&self) {
        let last = self
            .records
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .last()
            .cloned();
        if let Some(r) = last {
            (self.on_iteration)(&r);
        }
    }
}

impl Observe<State> for Progress {
    fn observe_init(&mut self, _name: &str, _state: &State, _kv: &KV) -> Result<(), Error> {
        self.report();
        Ok(())
    }

    fn observe_iter(&mut self, _state: &State, _kv: &KV) -> Result<(), Error> {
        self.report();
        Ok(())
    }
}
