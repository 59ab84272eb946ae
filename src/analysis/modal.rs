//! Modal analysis: K φ = λ M φ, λ = ω², for M symmetric positive definite.
//!
//! Dense path: M = L Lᵀ (Cholesky), the standard symmetric problem
//! (L⁻¹ K L⁻ᵀ) v = λ v, φ = L⁻ᵀ v, so that Φᵀ M Φ = I and Φᵀ K Φ = Λ.
//! The rigid-body eigenvalues (one per free joint angle) are removed by
//! count, not by a threshold, and set to exactly zero. Each elastic
//! eigenvalue is then re-evaluated as the Rayleigh quotient of its vector in
//! square-root form ([`rayleigh_quotient`]): the quotient's error is the
//! square of the vector's, so it removes the roundoff of the reduced dense
//! problem (about eps · λ_max / λ relative), which grows as h⁻⁴.

use nalgebra::{DMatrix, SymmetricEigen};

use crate::model::{Model, rayleigh_quotient};

/// Failures of the eigen solver.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModalError {
    #[error("the mass matrix is not positive definite (Cholesky failed)")]
    MassNotPositiveDefinite,
    #[error("the symmetric eigensolver did not converge in {iterations} iterations")]
    NotConverged { iterations: usize },
}

/// The full modal basis of a model: every eigenpair, ascending.
#[derive(Debug, Clone)]
pub struct ModalBasis {
    /// λ_i = ω_i², ascending; the first `rigid` are exactly 0.
    pub eigenvalues: Vec<f64>,
    /// M-normalized eigenvectors, one column per eigenvalue.
    pub vectors: DMatrix<f64>,
    /// Number of rigid-body modes.
    pub rigid: usize,
}

/// Sweeps allowed to the symmetric QR iteration, per unknown. It converges
/// in a few sweeps per eigenvalue; this bound only stops a runaway.
const EIGEN_SWEEPS_PER_DOF: usize = 60;

impl ModalBasis {
    /// Solves the generalized problem of `model` densely.
    pub fn dense(model: &Model) -> Result<Self, ModalError> {
        let n = model.len();
        let chol = model
            .mass
            .clone()
            .cholesky()
            .ok_or(ModalError::MassNotPositiveDefinite)?;
        let l = chol.l();
        let lt = l.transpose();
        let x = l
            .solve_lower_triangular(&model.stiffness)
            .ok_or(ModalError::MassNotPositiveDefinite)?;
        let a = l
            .solve_lower_triangular(&x.transpose())
            .ok_or(ModalError::MassNotPositiveDefinite)?;
        let a = (&a + a.transpose()) * 0.5;
        let iterations = EIGEN_SWEEPS_PER_DOF * n.max(1);
        let eig = SymmetricEigen::try_new(a, f64::EPSILON, iterations)
            .ok_or(ModalError::NotConverged { iterations })?;
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&i, &j| eig.eigenvalues[i].total_cmp(&eig.eigenvalues[j]));
        let rigid = model.arm.rigid_modes();
        let v = DMatrix::from_fn(n, n, |r, c| eig.eigenvectors[(r, order[c])]);
        let vectors = lt
            .solve_upper_triangular(&v)
            .ok_or(ModalError::MassNotPositiveDefinite)?;
        let eigenvalues = (0..n)
            .map(|c| {
                if c < rigid {
                    0.0
                } else {
                    rayleigh_quotient(model, vectors.column(c).as_slice())
                }
            })
            .collect();
        Ok(Self {
            eigenvalues,
            vectors,
            rigid,
        })
    }

    /// Natural circular frequencies ω (rad/s), nonzero ones, ascending.
    pub fn omega_rad_s(&self) -> Vec<f64> {
        self.eigenvalues[self.rigid..]
            .iter()
            .map(|&l| l.max(0.0).sqrt())
            .collect()
    }

    /// Natural frequencies f = ω / 2π (Hz), nonzero ones, ascending.
    pub fn frequencies_hz(&self) -> Vec<f64> {
        self.omega_rad_s()
            .into_iter()
            .map(|w| w / std::f64::consts::TAU)
            .collect()
    }

    /// The M-normalized shape of elastic mode `i` (0 = fundamental).
    pub fn elastic_shape(&self, i: usize) -> nalgebra::DVectorView<'_, f64> {
        self.vectors.column(self.rigid + i)
    }
}
