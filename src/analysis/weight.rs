//! The stiffness of the weight, which the linear model leaves out
//! (docs/model.md, "Range of the linear model"): its gravity is a constant
//! load at the pose, while the real weight's moment changes as the arm
//! turns (the pendulum term: an arm held upright is softened, a hanging
//! one stiffened) and as its links bend under their axial load (P-delta:
//! an upright column buckles). The Hessian of the weight's potential V_g
//! at the pose, projected on the lowest modes (Rayleigh–Ritz), gives the
//! frequencies with it: ω² are the eigenvalues of Λ + Φᵀ ∇²V_g Φ. V_g is
//! the nonlinear model's, exact in the rotations; its second derivatives
//! are central differences.
//!
//! A negative eigenvalue proves that the pose is no stable equilibrium
//! (a direction whose energy falls); a positive lowest one is an upper
//! bound on the true ω₁², exact as the modes span the weight's deflection.

use nalgebra::DMatrix;

use super::modal::ModalBasis;
use super::nonlinear::coordinate_scales;
use crate::model::{Model, Motion, MotionState};

/// Modes the Hessian is projected on: the softening of the lowest modes
/// is what the warnings measure, and the cost is 2 m² potentials.
const PROJECTED_MODES: usize = 8;
/// Largest coordinate change (rad, or link lengths) of a difference step:
/// the truncation error of the second difference is ~ its square relative,
/// the roundoff ~ eps over it squared, both ~1e-8.
const STEP: f64 = 1e-4;

/// The lowest ω² of the linear model with the weight's stiffness, and
/// the linear model's own (rad²/s²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WeightStiffness {
    pub with_weight: f64,
    pub without: f64,
}

/// The lowest eigenvalue of Λ + Φᵀ ∇²V_g Φ over the lowest modes of
/// `basis` under gravity `g_m_s2` (none without gravity or modes).
pub fn weight_stiffness(model: &Model, basis: &ModalBasis, g_m_s2: f64) -> Option<WeightStiffness> {
    let m = basis.eigenvalues.len().min(PROJECTED_MODES);
    if g_m_s2 <= 0.0 || m == 0 {
        return None;
    }
    let n = model.len();
    let motion = Motion::new(model);
    let mut state = MotionState::default();
    let zero = vec![0.0; n];
    let mut potential = |q: &[f64]| {
        motion.evaluate(q, &zero, &zero, g_m_s2, &mut state);
        motion.energy_and_momentum(&state).1
    };
    // Per mode, its column and the step that moves no coordinate by more
    // than STEP of its scale.
    let scale = coordinate_scales(model);
    let columns: Vec<(Vec<f64>, f64)> = (0..m)
        .map(|i| {
            let phi: Vec<f64> = basis.vectors.column(i).iter().copied().collect();
            let size = phi
                .iter()
                .zip(&scale)
                .fold(0.0f64, |s, (p, c)| s.max((p / c).abs()));
            (phi, STEP / size)
        })
        .collect();
    let at = |a: f64, i: usize, b: f64, j: usize| -> Vec<f64> {
        let (pi, hi) = &columns[i];
        let (pj, hj) = &columns[j];
        (0..n).map(|r| a * hi * pi[r] + b * hj * pj[r]).collect()
    };
    let v0 = potential(&zero);
    let mut h = DMatrix::from_diagonal(&nalgebra::DVector::from_iterator(
        m,
        basis.eigenvalues[..m].iter().copied(),
    ));
    for i in 0..m {
        let hi = columns[i].1;
        let second =
            (potential(&at(1.0, i, 0.0, i)) - 2.0 * v0 + potential(&at(-1.0, i, 0.0, i))) / (hi * hi);
        h[(i, i)] += second;
        for j in 0..i {
            let hj = columns[j].1;
            let mixed = (potential(&at(1.0, i, 1.0, j))
                - potential(&at(1.0, i, -1.0, j))
                - potential(&at(-1.0, i, 1.0, j))
                + potential(&at(-1.0, i, -1.0, j)))
                / (4.0 * hi * hj);
            h[(i, j)] += mixed;
            h[(j, i)] += mixed;
        }
    }
    let lowest = h
        .symmetric_eigenvalues()
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    let without = basis.eigenvalues[basis.rigid.min(m - 1)];
    (lowest.is_finite() && without.is_finite()).then_some(WeightStiffness {
        with_weight: lowest,
        without,
    })
}
