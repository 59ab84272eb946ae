//! The one integration-test binary: physics oracles, invariants, problem
//! files, and the real binary end to end.

mod bad_input;
mod cli;
mod drives;
mod dynamics;
mod exact;
mod figures;
mod hardening;
mod invariants;
mod modes;
mod nonlinear;
mod optimize;
mod pose;
mod problem_files;
mod scale;
mod sections;
mod statics;
mod studies;
mod sweeps;
