//! Analyses of an assembled [`crate::model::Model`]: modes, and the
//! response to joint torques.

mod modal;

pub use modal::{ModalBasis, ModalError};
