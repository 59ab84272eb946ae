//! Damped modes: the eigenvalues s of M s² + C s + K = 0 with C = αM + βK
//! plus the servo dampers — non-proportional damping, so the undamped
//! modes do not diagonalize C and the damped modes come from a first-order
//! (state-space) form, solved densely (real Schur form). In the undamped
//! modal coordinates q = Φη (Φᵀ M Φ = I, Φᵀ K Φ = Ω²) with x = (Ωη, η̇):
//!
//! ```text
//! ẋ = A x,   A = [ 0  Ω ; −Ω  −ΦᵀCΦ ]
//! ```
//!
//! which has the eigenvalues of M s² + C s + K (the rigid displacements,
//! Ω = 0, only drop out as zero rows) but entries of size ω_max, not ω_max²
//! as in [0 I; −M⁻¹K −M⁻¹C], and is nearly normal for light damping: its
//! low eigenvalues keep ~1e-12 relative accuracy where the plain form,
//! non-normal with a spread of ω_max², loses several digits. Each oscillatory pair s = −ζω ± iω√(1−ζ²)
//! gives a natural frequency ω = |s| and a damping ratio ζ = −Re s / |s|;
//! real (overdamped) eigenvalues and the rigid modes (s = 0, or s = −α for
//! mass-proportional damping) carry no oscillation and are left out.

use nalgebra::DMatrix;

use super::modal::{DENSE_MAX_DOFS, ModalBasis, ModalError};
use super::settings::Rayleigh;
use crate::model::Model;

/// One damped mode.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct DampedMode {
    /// |s| / 2π, Hz.
    pub natural_hz: f64,
    /// Im s / 2π: the frequency the free vibration oscillates at, Hz.
    pub damped_hz: f64,
    /// ζ = −Re s / |s|.
    pub damping_ratio: f64,
}

/// Whether the model has any damping (Rayleigh or servo).
pub fn is_damped(model: &Model, rayleigh: &Rayleigh) -> bool {
    rayleigh.alpha > 0.0 || rayleigh.beta > 0.0 || !model.servo_damping().is_empty()
}

/// The damping matrix C = αM + βK + Σ k_d e_k e_kᵀ, dense.
pub fn damping_matrix(model: &Model, rayleigh: &Rayleigh) -> DMatrix<f64> {
    let mut c = model.mass.to_dense() * rayleigh.alpha + model.stiffness.to_dense() * rayleigh.beta;
    for (i, kd) in model.servo_damping() {
        c[(i, i)] += kd;
    }
    c
}

/// The oscillatory damped modes, ascending in natural frequency; `None`
/// for models beyond [`DENSE_MAX_DOFS`] (the dense state-space solve is
/// O(n³) in twice the unknowns).
pub fn damped_modes(model: &Model, rayleigh: &Rayleigh) -> Result<Option<Vec<DampedMode>>, ModalError> {
    let n = model.len();
    if n > DENSE_MAX_DOFS {
        return Ok(None);
    }
    let basis = ModalBasis::dense(model)?;
    let phi = &basis.vectors;
    let c = phi.transpose() * damping_matrix(model, rayleigh) * phi;
    let omega: Vec<f64> = basis.eigenvalues.iter().map(|l| l.max(0.0).sqrt()).collect();
    let mut a = DMatrix::zeros(2 * n, 2 * n);
    for i in 0..n {
        a[(i, n + i)] = omega[i];
        a[(n + i, i)] = -omega[i];
        for j in 0..n {
            a[(n + i, n + j)] = -c[(i, j)];
        }
    }
    if !a.iter().all(|v| v.is_finite()) {
        return Err(ModalError::NonFinite {
            what: "state-space matrix entries",
        });
    }
    let eigenvalues = a.complex_eigenvalues();
    if !eigenvalues.iter().all(|s| s.re.is_finite() && s.im.is_finite()) {
        return Err(ModalError::NonFinite {
            what: "damped eigenvalues",
        });
    }
    // Oscillatory: Im s clearly above roundoff of the largest |s|.
    let scale = eigenvalues.iter().fold(0.0f64, |m, s| m.max(s.norm()));
    let mut modes: Vec<DampedMode> = eigenvalues
        .iter()
        .filter(|s| s.im > OSCILLATORY * scale)
        .map(|s| DampedMode {
            natural_hz: s.norm() / std::f64::consts::TAU,
            damped_hz: s.im / std::f64::consts::TAU,
            damping_ratio: -s.re / s.norm(),
        })
        .collect();
    modes.sort_by(|a, b| a.natural_hz.total_cmp(&b.natural_hz));
    Ok(Some(modes))
}

/// Smallest Im s / max |s| counted as an oscillation: far above the
/// roundoff of the Schur form (~1e-15), far below any mode of interest.
const OSCILLATORY: f64 = 1e-10;
