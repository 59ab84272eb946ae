//! The pieces of subspace iteration (docs/model.md, "Modal analysis"):
//! the shifted factor, exact rigid-mode deflation, M-orthonormalization of
//! dependent columns, Rayleigh–Ritz in the inverse pencil with Rayleigh
//! quotients, and reproducible start vectors. [`super::modal::ModalBasis`]
//! drives them.

use nalgebra::DMatrix;

use super::modal::{ModalError, symmetric_eigen};
use crate::model::{Model, ProfileCholesky, dot, energy_matrices};

/// The first shift, relative to the largest diagonal ratio K_ii/M_ii (an
/// estimate of the top of the spectrum): small enough to converge on the
/// lowest modes in one step, large enough for a well-conditioned factor.
pub(super) const SHIFT_START: f64 = 1e-10;

/// Cholesky factor of K + s M (s > 0, i.e. σ = −s).
pub(super) fn shifted_factor(model: &Model, s: f64) -> Result<ProfileCholesky, ModalError> {
    model
        .stiffness
        .combine(1.0, &model.mass, s)
        .cholesky()
        .ok_or(ModalError::ShiftedStiffnessNotPositiveDefinite { shift: s })
}

/// The rigid modes, M-orthonormal: the unit vectors of the free joint
/// angles span the null space of K exactly.
pub(super) fn rigid_modes(model: &Model) -> Result<DMatrix<f64>, ModalError> {
    let thetas = model.rigid_coordinates();
    let n = model.len();
    let r = DMatrix::from_fn(n, thetas.len(), |i, j| if i == thetas[j] { 1.0 } else { 0.0 });
    let gram = DMatrix::from_fn(thetas.len(), thetas.len(), |a, b| {
        model.mass.get(thetas[a], thetas[b])
    });
    let l = gram
        .cholesky()
        .ok_or(ModalError::RigidMassNotPositiveDefinite)?
        .l();
    let lt_inv = l
        .transpose()
        .try_inverse()
        .ok_or(ModalError::RigidMassNotPositiveDefinite)?;
    Ok(r * lt_inv)
}

/// z ← z − R Rᵀ M z: M-orthogonal to the rigid modes.
pub(super) fn deflate(model: &Model, rigid: &DMatrix<f64>, z: &mut DMatrix<f64>) {
    if rigid.ncols() == 0 {
        return;
    }
    let mr: Vec<Vec<f64>> = (0..rigid.ncols())
        .map(|j| model.mass.mul(rigid.column(j).as_slice()))
        .collect();
    for c in 0..z.ncols() {
        for (j, mrj) in mr.iter().enumerate() {
            let coef: f64 = mrj.iter().zip(z.column(c).iter()).map(|(a, b)| a * b).sum();
            let rj = rigid.column(j).clone_owned();
            let mut col = z.column_mut(c);
            col.axpy(-coef, &rj, 1.0);
        }
    }
}

/// The Ritz values with the lowest `q` replaced by their Ritz vectors'
/// Rayleigh quotients, in square-root form. The p × p eigensolve leaves
/// an absolute error of ~eps·λ_p in every Ritz value, which is relative
/// eps·λ_p/λ_1 for the lowest (1e-7 for a servo mode among 176 columns
/// at 500 elements per link); the Rayleigh quotient of the same vector is
/// accurate to its squared error, far below that.
pub(super) fn rayleigh_quotients(
    model: &Model,
    vectors: &DMatrix<f64>,
    mut values: Vec<f64>,
    q: usize,
) -> Vec<f64> {
    let (kr, mr) = energy_matrices(model, &vectors.columns(0, q).into_owned());
    for (i, v) in values.iter_mut().take(q).enumerate() {
        *v = kr[(i, i)] / mr[(i, i)];
    }
    values
}

/// A column keeps less than this fraction of its M-norm after being made
/// M-orthogonal to the columns before it: it was (numerically) dependent
/// on them, and a fresh start vector takes its place.
const DEPENDENT: f64 = 1e-8;

/// Makes the columns of z M-orthonormal in order (modified Gram–Schmidt
/// in the M inner product, two passes: "twice is enough", Giraud et al.
/// 2005). One inverse iteration amplifies the lowest modes by up to
/// λ_max/λ_1 (1e9 for a servo-held arm at the first, small shift), so the
/// higher columns are dominated by the lowest modes and the plain
/// Rayleigh–Ritz Gram matrix is singular to working precision; after the
/// orthogonalization each column carries the directions that are new in
/// it. A column with nothing new is replaced by a fresh pseudo-random one
/// (`round` varies the seed), deflated against the rigid modes.
pub(super) fn m_orthonormalize(model: &Model, rigid: &DMatrix<f64>, z: &mut DMatrix<f64>, round: usize) {
    let (n, p) = z.shape();
    let mut done: Vec<(Vec<f64>, Vec<f64>)> = Vec::with_capacity(p);
    for j in 0..p {
        let mut col: Vec<f64> = z.column(j).iter().copied().collect();
        for attempt in 0..3 {
            let mut m_col = model.mass.mul(&col);
            let original = dot(&col, &m_col).sqrt();
            for _ in 0..2 {
                for (zi, mzi) in &done {
                    let c = dot(zi, &m_col);
                    col.iter_mut().zip(zi).for_each(|(a, b)| *a -= c * b);
                    m_col.iter_mut().zip(mzi).for_each(|(a, b)| *a -= c * b);
                }
            }
            let norm = dot(&col, &m_col).sqrt();
            if norm > DEPENDENT * original || attempt == 2 {
                col.iter_mut().for_each(|v| *v /= norm);
                m_col.iter_mut().for_each(|v| *v /= norm);
                done.push((col, m_col));
                break;
            }
            let mut fresh = seeded_vectors(n, 1, (round * p + j) as u64 * 3 + attempt as u64 + 1);
            deflate(model, rigid, &mut fresh);
            col = fresh.iter().copied().collect();
        }
    }
    for (j, (col, _)) in done.iter().enumerate() {
        z.set_column(j, &nalgebra::DVector::from_column_slice(col));
    }
}

/// Rayleigh–Ritz on the columns of z: ascending Ritz values and
/// M-orthonormal Ritz vectors, from square-root-form projected matrices.
pub(super) fn ritz(model: &Model, z: &DMatrix<f64>) -> Result<(Vec<f64>, DMatrix<f64>), ModalError> {
    let (kr, mr) = energy_matrices(model, z);
    // Unit M-norm columns first: the columns of z differ in scale by
    // λ_p/λ_1, which would otherwise enter the conditioning of Mr.
    let d: Vec<f64> = (0..mr.nrows()).map(|i| 1.0 / mr[(i, i)].sqrt()).collect();
    let kr = DMatrix::from_fn(kr.nrows(), kr.ncols(), |i, j| kr[(i, j)] * d[i] * d[j]);
    let mr = DMatrix::from_fn(mr.nrows(), mr.ncols(), |i, j| mr[(i, j)] * d[i] * d[j]);
    if !(kr.iter().all(|v| v.is_finite()) && mr.iter().all(|v| v.is_finite())) {
        return Err(ModalError::NonFinite {
            what: "Rayleigh–Ritz matrices",
        });
    }
    // The pencil solved as M_r c = μ K_r c, μ = 1/λ: the eigensolver's
    // absolute error eps·max μ is then small relative to the lowest modes'
    // μ, so their vectors keep full accuracy (in the λ form they carry
    // eps·λ_p/gap, 1e-6 for a servo mode among 90 columns at 500 elements
    // per link, and with them every damper coupling Φ[θ, i]).
    let l = kr.cholesky().ok_or(ModalError::RitzNotPositiveDefinite)?.l();
    let x = l
        .solve_lower_triangular(&mr)
        .ok_or(ModalError::RitzNotPositiveDefinite)?;
    let b = l
        .solve_lower_triangular(&x.transpose())
        .ok_or(ModalError::RitzNotPositiveDefinite)?;
    let b = (&b + b.transpose()) * 0.5;
    let p = b.nrows();
    let eig = symmetric_eigen(b)?;
    let mut order: Vec<usize> = (0..p).collect();
    // Descending μ: ascending λ.
    order.sort_by(|&i, &j| eig.eigenvalues[j].total_cmp(&eig.eigenvalues[i]));
    let mu: Vec<f64> = order.iter().map(|&i| eig.eigenvalues[i]).collect();
    if mu.iter().any(|&m| m.is_nan() || m <= 0.0) {
        return Err(ModalError::RitzNotPositiveDefinite);
    }
    let v = DMatrix::from_fn(p, p, |r, c| eig.eigenvectors[(r, order[c])]);
    let mut c = l
        .transpose()
        .solve_upper_triangular(&v)
        .ok_or(ModalError::RitzNotPositiveDefinite)?;
    // cᵀ K_r c = I, so cᵀ M_r c = μ: M-normalize.
    for (j, m) in mu.iter().enumerate() {
        c.column_mut(j).scale_mut(1.0 / m.sqrt());
    }
    for (i, di) in d.iter().enumerate() {
        c.row_mut(i).scale_mut(*di);
    }
    Ok((mu.iter().map(|m| 1.0 / m).collect(), z * c))
}

/// Deterministic pseudo-random start vectors in [−1, 1] (a 64-bit LCG):
/// reproducible runs, and no structure that could miss a mode.
pub(super) fn start_vectors(n: usize, p: usize) -> DMatrix<f64> {
    seeded_vectors(n, p, 0)
}

/// Pseudo-random vectors in [−1, 1] from the LCG started at `seed`.
pub(super) fn seeded_vectors(n: usize, p: usize, seed: u64) -> DMatrix<f64> {
    let mut state: u64 = 0x9E37_79B9_7F4A_7C15 ^ seed.wrapping_mul(0xD1B5_4A32_D192_ED03);
    DMatrix::from_fn(n, p, |_, _| {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    })
}
