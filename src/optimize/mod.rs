//! Shape optimization (docs/problem-file.md, `[optimization]`): maximize the fundamental
//! frequency over the diameters of the designed links at fixed (or
//! bounded) link mass, by sequential convex programming driven by argmin
//! (`solver.rs`) with Clarabel subproblems (`subproblem.rs`).

mod design;
mod history;
mod parametrization;
mod pareto;
mod restore;
mod run;
mod settings;
mod solver;
mod subproblem;

pub use design::{Block, Design, Evaluation, FEASIBILITY_TOLERANCE};
pub use history::{IterationRecord, OnIteration};
pub use parametrization::Parametrization;
pub use pareto::{ParetoLevels, ParetoPoint, pareto};
pub use run::{OptimizationOutcome, OptimizeError, fundamental_hz, optimize, worst_fundamental_hz};
pub use settings::{MassTarget, Objective, OptimizationSettings, StaticLimit};
pub use solver::{BoundScp, Stop};
pub use subproblem::{
    ClarabelStatus, PENALTY, Step, SubproblemError, solve as solve_subproblem, status_name,
};
