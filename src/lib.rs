//! flexarm: design of lightweight flexible robot arms.
//!
//! The pipeline, one module per stage, dependencies pointing one way:
//! `problem` (TOML → validated study) → `model` (FE matrices) →
//! `analysis` (modes, dynamics) → `optimize` → `report` (files, plots).
#![deny(clippy::float_cmp)]

pub mod analysis;
pub mod commands;
pub mod model;
pub mod number;
pub mod optimize;
pub mod problem;
pub mod report;
