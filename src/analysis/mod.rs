//! Analyses of an assembled [`crate::model::Model`]: modes, and the
//! response to joint torques.

mod metrics;
mod modal;
mod newmark;
mod settings;
mod spectrum;
mod torque;

pub use metrics::{Residual, ResponseMetrics};
pub use modal::{ModalBasis, ModalError};
pub use newmark::{ModalNewmark, PROGRESS_EVERY, Response, simulate};
pub use settings::{Newmark, Rayleigh, Simulation};
pub use spectrum::dominant_frequency_hz;
pub use torque::TorqueProfile;
