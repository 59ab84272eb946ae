//! Analyses of an assembled [`crate::model::Model`]: modes, and the
//! response to joint torques.

mod damped;
mod metrics;
mod modal;
mod newmark;
mod newmark_direct;
mod response;
mod settings;
mod spectrum;
mod torque;

pub use damped::{DampedMode, damped_modes, damping_matrix, is_damped};
pub use metrics::{MetricsRecorder, Residual, ResponseMetrics};
pub use modal::{DENSE_MAX_DOFS, MAX_RESOLVED_ELEMENTS, MODAL_NEWMARK_MAX_DOFS, ModalBasis, ModalError};
pub use newmark::ModalNewmark;
pub use newmark_direct::DirectNewmark;
pub use response::{
    OwnedSample, Response, Sample, SimulationError, Stepper, excitation_end_s, integrate, simulate,
};
pub use settings::{Newmark, Rayleigh, Simulation};
pub use spectrum::dominant_frequency_hz;
pub use torque::TorqueProfile;
