//! The finite-element model of the arm (docs/model.md): Hermite cubic elements,
//! exact Gauss quadrature, lumped bodies, global M and K. Knows nothing of
//! problem files.

mod arm;
mod assembly;
mod dofs;
mod dot;
mod drives;
mod element;
mod energy;
mod field;
mod gravity;
mod hermite;
mod motion;
mod profile;
mod quadrature;
mod section;
mod sensitivity;

pub use arm::{Arm, ArmError, Hub, Link, LumpedBody, OUTSIDE_DOUBLE};
pub use assembly::Model;
pub use dofs::{DofMap, Kinematics, SparseRow, evaluate};
pub use dot::dot;
pub use drives::Drive;
pub use element::{ElementMatrices, element_matrices};
pub use energy::{energy_matrices, kinetic_energy, rayleigh_quotient, strain_energy};
pub use field::{Deflection, StressPoint, curvature, deflection, stress_rows};
pub use gravity::gravity_load;
pub use motion::{Frame, Inertia, Motion, MotionState};
pub use profile::{ProfileCholesky, ProfileMatrix};
pub use quadrature::GAUSS6;
pub use section::Section;
pub use sensitivity::{eigenvalue_gradient, static_deflection_gradient};
