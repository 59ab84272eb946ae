//! Damped modes: the eigenvalues s of M s² + C s + K = 0 with C = αM + βK
//! plus the servo dampers — non-proportional damping, so the undamped
//! modes do not diagonalize C and the damped modes come from a first-order
//! (state-space) form, solved densely (real Schur form): on the complete
//! modal basis for small models, on a converged projection for large ones. In the undamped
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

use nalgebra::{Complex, DMatrix};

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

/// The oscillatory damped modes, ascending in natural frequency, at least
/// the lowest `count` of them.
///
/// Up to [`DENSE_MAX_DOFS`] unknowns: all of them, from the complete modal
/// basis. Larger models: projected on the lowest m undamped modes plus the
/// residual static response to each servo damper
/// ([`ModalBasis::with_static_correction`]; without it a point damper
/// couples to every mode and the projection converges only as the basis
/// becomes complete: ζ still 0.5 % off with 140 of 160 modes), m doubled
/// until the lowest `count` damped eigenvalues change by less than
/// [`PROJECTED_TOLERANCE`]; `None` if that takes more than
/// [`PROJECTED_MODES_PER_MODE`] × `count` modes.
pub fn damped_modes(
    model: &Model,
    rayleigh: &Rayleigh,
    count: usize,
) -> Result<Option<Vec<DampedMode>>, ModalError> {
    let n = model.len();
    if n <= DENSE_MAX_DOFS {
        return state_space_modes(model, &ModalBasis::dense(model)?, rayleigh).map(Some);
    }
    let dampers: Vec<usize> = model.servo_damping().iter().map(|&(dof, _)| dof).collect();
    let elastic = n - model.rigid_coordinates().len();
    let count = count.max(1);
    let mut m = (2 * count).max(count + 16).min(elastic);
    let mut previous: Option<Vec<DampedMode>> = None;
    loop {
        let basis = ModalBasis::lowest(model, m)?;
        // Without servo dampers C is proportional: the modes need no correction.
        let basis = if m < elastic && !dampers.is_empty() {
            basis.with_static_correction(model, &dampers)?
        } else {
            basis
        };
        let modes = state_space_modes(model, &basis, rayleigh)?;
        // As many as asked for, or all the oscillatory ones there are.
        let wanted = count.min(modes.len());
        let converged = previous.as_ref().is_some_and(|before| {
            before.len() >= wanted && (0..wanted).all(|i| same_eigenvalue(&modes[i], &before[i]))
        });
        // The complete basis is exact.
        if converged || m == elastic {
            return Ok(Some(modes));
        }
        let most = (PROJECTED_MODES_PER_MODE * count).max(PROJECTED_MIN_MODES);
        if m >= most {
            return Ok(None);
        }
        previous = Some(modes);
        m = (2 * m).min(elastic).min(most);
    }
}

/// Change |Δs| / |s| of a damped eigenvalue between two projections at
/// which it counts as converged (ζ then to ~1e-8/ζ relative). Measured on
/// the servo-held seed arm: the lowest 20 agree to 9e-9 between 80 and 160
/// modes at 400 elements per link, to 4e-10 for the lowest 6 at 500.
/// Larger bases do not help: the dense state-space solve's roundoff grows
/// with the largest ω it holds (1e-7 at 500 modes there).
pub const PROJECTED_TOLERANCE: f64 = 1e-8;
/// The projection basis is allowed this many undamped modes per wanted
/// damped mode, and at least [`PROJECTED_MIN_MODES`].
pub const PROJECTED_MODES_PER_MODE: usize = 8;
pub const PROJECTED_MIN_MODES: usize = 64;
/// QR sweeps the real Schur iteration may take per row of the state-space
/// matrix (at least 10 rows' worth). Light damping needs 2–4 per row; an
/// extreme one converges slowly or never: the seed arm's 84-row form took
/// 10⁴–10⁵ sweeps (0.1 s) with α = 1e8 and never deflated with α = 1e9,
/// where the iteration without a limit ran forever. Beyond the limit (a
/// few seconds at 160 rows) the damped modes are not reported.
const SCHUR_ITERATIONS_PER_ROW: usize = 2000;

fn same_eigenvalue(a: &DampedMode, b: &DampedMode) -> bool {
    let s = |d: &DampedMode| {
        let w = d.natural_hz;
        (-d.damping_ratio * w, d.damped_hz)
    };
    let ((ar, ai), (br, bi)) = (s(a), s(b));
    (ar - br).hypot(ai - bi) <= PROJECTED_TOLERANCE * a.natural_hz
}

/// The oscillatory damped modes of the state-space form on `basis` (all
/// of it: the model's complete basis, or its lowest modes), ascending.
/// Φᵀ C Φ = α I + β Ω² + U Uᵀ with U = √k_d Φ[θ, :] of each servo damper,
/// from the basis' own eigenvalues rather than a product with the dense C.
/// Without servo dampers C is proportional and the form splits into one
/// 2 × 2 block per mode, solved in closed form ([`proportional_eigenvalues`]);
/// with them, densely ([`schur_eigenvalues`]).
pub fn state_space_modes(
    model: &Model,
    basis: &ModalBasis,
    rayleigh: &Rayleigh,
) -> Result<Vec<DampedMode>, ModalError> {
    let eigenvalues = if model.servo_damping().is_empty() {
        proportional_eigenvalues(basis, rayleigh)
    } else {
        schur_eigenvalues(model, basis, rayleigh)?
    };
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
    Ok(modes)
}

/// The roots of s² + c_i s + ω_i² = 0, c_i = α + β ω_i², of every mode of
/// `basis`. Underdamped (c < 2ω): s = −c/2 ± iω√(1 − q²), q = c/2ω, so
/// |s| = ω. Otherwise two real roots: −(c/2)(1 + √(1 − r²)), r = 2ω/c, and
/// ω² over it (their product), which keeps the small root's digits. The
/// ratios keep every intermediate finite for any finite c and ω.
pub fn proportional_eigenvalues(basis: &ModalBasis, rayleigh: &Rayleigh) -> Vec<Complex<f64>> {
    let mut out = Vec::with_capacity(2 * basis.eigenvalues.len());
    for &l in &basis.eigenvalues {
        let w2 = l.max(0.0);
        let w = w2.sqrt();
        let c = rayleigh.alpha + rayleigh.beta * w2;
        if c < 2.0 * w {
            let q = c / (2.0 * w);
            let im = w * ((1.0 - q) * (1.0 + q)).sqrt();
            out.extend([Complex::new(-0.5 * c, im), Complex::new(-0.5 * c, -im)]);
        } else if c > 0.0 {
            let r = 2.0 * w / c;
            let large = -0.5 * c * (1.0 + ((1.0 - r) * (1.0 + r)).sqrt());
            out.extend([Complex::new(large, 0.0), Complex::new(w2 / large, 0.0)]);
        } else {
            // c = ω = 0: an undamped rigid mode.
            out.extend([Complex::new(0.0, 0.0), Complex::new(0.0, 0.0)]);
        }
    }
    out
}

/// The eigenvalues of the state-space matrix on `basis` (any damping), from
/// its real Schur form, within 2000 QR sweeps per row (`NotConverged` beyond).
pub fn schur_eigenvalues(
    model: &Model,
    basis: &ModalBasis,
    rayleigh: &Rayleigh,
) -> Result<Vec<Complex<f64>>, ModalError> {
    let phi = &basis.vectors;
    let n = basis.eigenvalues.len();
    let omega: Vec<f64> = basis.eigenvalues.iter().map(|l| l.max(0.0).sqrt()).collect();
    let mut c = DMatrix::zeros(n, n);
    for i in 0..n {
        c[(i, i)] = rayleigh.alpha + rayleigh.beta * basis.eigenvalues[i].max(0.0);
    }
    for (dof, kd) in model.servo_damping() {
        for i in 0..n {
            for j in 0..n {
                c[(i, j)] += kd * phi[(dof, i)] * phi[(dof, j)];
            }
        }
    }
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
    let iterations = SCHUR_ITERATIONS_PER_ROW * a.nrows().max(10);
    let schur = nalgebra::Schur::try_new(a, f64::EPSILON, iterations).ok_or(ModalError::NotConverged {
        solver: "real Schur (QR) iteration on the damped modes' state-space matrix",
        iterations,
    })?;
    Ok(schur.complex_eigenvalues().iter().copied().collect())
}

/// Smallest Im s / max |s| counted as an oscillation: far above the
/// roundoff of the Schur form (~1e-15), far below any mode of interest.
const OSCILLATORY: f64 = 1e-10;
