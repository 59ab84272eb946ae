//! Analyses of an assembled [`crate::model::Model`]: modes, and the
//! response to joint torques.

mod actuation;
mod anderson;
mod damped;
mod lanczos;
mod metrics;
mod modal;
mod moves;
mod newmark;
mod newmark_direct;
mod nonlinear;
mod range;
mod response;
mod rows;
mod settings;
mod spectrum;
mod statics;
mod stress;
mod subspace;
mod torque;
mod tridiagonal;
mod weight;

pub use actuation::{Actuation, ActuatorInputs, Loads};
pub use damped::{
    DampedMode, PROJECTED_MIN_MODES, PROJECTED_MODES_PER_MODE, PROJECTED_TOLERANCE, damped_modes,
    damping_matrix, is_damped, proportional_eigenvalues, schur_eigenvalues, state_space_modes,
};
pub use metrics::{
    DEFAULT_SETTLE_BAND_M, MetricsRecorder, RESIDUAL_NOISE, Residual, ResponseMetrics, StressPeak,
    TrackingError,
};
pub use modal::{DENSE_MAX_DOFS, MAX_RESOLVED_ELEMENTS, MODAL_NEWMARK_MAX_DOFS, ModalBasis, ModalError};
pub use moves::{MAX_ANGLE_RAD, Move, MoveShape};
pub use newmark::ModalNewmark;
pub use newmark_direct::DirectNewmark;
pub use nonlinear::{
    NEWTON_FLOOR, NEWTON_MAX_ITERATIONS, NEWTON_TOLERANCE, NewtonNewmark, TANGENT_REFRESH_RAD,
    integrate_nonlinear, settled_tips_m,
};
pub use range::{
    DEFLECTION_RANGE, JOINT_RANGE_RAD, WEIGHT_RANGE, deflection_warnings, linear_range_warnings,
    resolution_warnings, weight_warnings,
};
pub use response::{
    OwnedSample, Response, Sample, SimulationError, Stepper, excitation_end_s, integrate, simulate,
    simulate_driven,
};
pub use settings::{Equations, MAX_STEPS, Newmark, Rayleigh, Simulation};
pub use spectrum::{Prepared as PreparedSpectrum, dominant_frequency_hz};
pub use statics::{StaticError, StaticPoint, Statics, solve_statics, solve_statics_under};
pub use stress::{PeakStress, StressMax};
pub use torque::{MAX_TORQUE_NM, TorqueProfile};
pub use weight::{WeightStiffness, weight_stiffness};
