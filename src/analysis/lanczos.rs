//! The lowest modes by shift-invert Lanczos (docs/model.md, "Modal
//! analysis"; Ericsson & Ruhe, *Math. Comp.* 35 (1980); Parlett, *The
//! Symmetric Eigenvalue Problem*, ch. 13): the Krylov space of
//! Op = s (K + sM)⁻¹ M, which is self-adjoint in the M inner product, with
//! s > 0 tiny (relative to the top of the spectrum) so the factor is
//! positive definite despite the rigid modes. Op's eigenvalues s/(λ + s)
//! lie in (0, 1] whatever the units (no under- or overflow of the vectors'
//! norms), and fall off as fast as the beam's λ grow, so the lowest modes
//! converge in a few steps more than are wanted.
//!
//! The Ritz vectors come from T, whose entries carry the solves' roundoff
//! (relative eps·cond(K + sM)): on the models this path takes
//! ([`super::modal::DENSE_MAX_DOFS`] unknowns at most) the frequencies
//! agree with the dense solve to 1e-15, but at 1000 elements per link f₁
//! is off the exact solution by 1.3e-8, where subspace iteration with
//! square-root Rayleigh–Ritz keeps 1e-12. The rigid
//! modes (the joint-angle unit vectors) are deflated M-orthogonally after
//! every solve, and every Lanczos vector is reorthogonalized against all
//! before it (classical Gram–Schmidt, twice), so the tridiagonal T's Ritz
//! values carry no spurious copies and their residual estimates are exact.
//!
//! Each step costs one profile solve, one profile product and the
//! reorthogonalization, O(n · steps). Six modes of the seed arm take 17
//! steps, and the whole solve about 60 µs with its verification, against
//! 130 µs for the dense QR of the whole pencil. T's eigenpairs, found at
//! each convergence test (steps 12, 13 and 17 for the seed arm), take
//! about an eighth of a `modes` variant's time (QL sampled with perf,
//! before it gave the vectors too): its rotations wait on each one's
//! square root and divisions in turn.

use nalgebra::{DMatrix, DMatrixView, DVector};

use super::modal::ModalError;
use super::subspace::{SHIFT_START, rigid_modes, seeded_vectors, shifted_factor};
use super::tridiagonal;
use crate::model::{Model, dot};

/// Relative residual of a wanted Ritz pair of Op, |β_m s_mi| / θ_i, at
/// which it is accepted. The Ritz vector's error is this over the relative
/// gap (≥ 0.1 for beam modes), and its Rayleigh quotient's error the
/// square; the roundoff floor of the estimate is ~eps·λ_i/λ_1, 1e-13 for
/// the sixth mode of the seed arm.
const TOLERANCE: f64 = 1e-10;
/// Relative residual at which the first unwanted Ritz value is trusted as
/// the place to count eigenvalues for the Sturm check: it then lies within
/// 1e-4 of an eigenvalue, far closer than beam eigenvalues lie together.
const NEXT_TOLERANCE: f64 = 1e-4;
/// Most steps between convergence tests.
const MAX_SKIP: usize = 4;
/// A new Lanczos vector keeping less than this fraction of its norm after
/// reorthogonalization lies in the space already built (an invariant
/// subspace): it is replaced by a fresh pseudo-random vector, and T splits.
const BREAKDOWN: f64 = 1e-10;

/// Converged eigenpairs: the rigid modes, the wanted `q` elastic ones
/// (M-orthonormal vectors as columns of an n × q matrix; their eigenvalues
/// are the caller's Rayleigh quotients) and where the next eigenvalue lies
/// (its Ritz estimate), if the space holds one.
pub(super) struct Lanczos {
    pub rigid: DMatrix<f64>,
    pub vectors: DMatrix<f64>,
    pub next: Option<f64>,
}

/// The lowest `q` elastic eigenpairs of `model` (q ≤ n − rigid).
pub(super) fn lowest(model: &Model, q: usize) -> Result<Lanczos, ModalError> {
    let n = model.len();
    let rigid = rigid_modes(model)?;
    let r = rigid.ncols();
    let dimension = n - r;
    let q = q.clamp(1, dimension);
    let top = model
        .stiffness
        .to_diagonal()
        .iter()
        .zip(model.mass.to_diagonal())
        .map(|(k, m)| k / m)
        .fold(0.0f64, f64::max);
    let m_rigid: Vec<Vec<f64>> = (0..r)
        .map(|j| model.mass.mul(rigid.column(j).as_slice()))
        .collect();
    // The rigid modes are nonzero on the free joint angles only.
    let angles = model.rigid_coordinates();
    let deflate = |w: &mut [f64]| {
        for (j, mr) in m_rigid.iter().enumerate() {
            let c = dot(mr, w);
            for &i in &angles {
                w[i] -= c * rigid[(i, j)];
            }
        }
    };
    let (mut work, mut coefficients) = (Vec::new(), Vec::new());
    let shift = SHIFT_START * top;
    let factor = shifted_factor(model, shift)?;
    // Lanczos vectors (columns of Q) and M times each, column-major, sized
    // for the steps convergence takes (17 for six modes of the seed arm).
    let room = (2 * q + 8).min(dimension);
    let mut basis: Vec<f64> = Vec::with_capacity(n * (room + 1));
    let mut m_basis: Vec<f64> = Vec::with_capacity(n * (room + 1));
    let (mut alpha, mut beta) = (Vec::with_capacity(room), Vec::with_capacity(room));
    coefficients.reserve(room);
    let (mut w, mut mw) = (DVector::zeros(n), vec![0.0; n]);
    let mut fresh = 0u64;
    let mut push_start = |basis: &mut Vec<f64>, m_basis: &mut Vec<f64>, work: &mut Vec<f64>| {
        // A pseudo-random start, deflated, M-orthonormal to what is built.
        let mut c = Vec::new();
        for _ in 0..4 {
            let mut v = DVector::from_iterator(n, seeded_vectors(n, 1, fresh).iter().copied());
            fresh += 1;
            deflate(v.as_mut_slice());
            reorthogonalize(v.as_mut_slice(), basis, m_basis, &mut c);
            deflate(v.as_mut_slice());
            let mut mv = vec![0.0; n];
            model.mass.mul_into(v.as_slice(), &mut mv, work);
            let norm = dot(v.as_slice(), &mv).sqrt();
            if norm.is_finite() && norm > 0.0 {
                basis.extend(v.iter().map(|x| x / norm));
                m_basis.extend(mv.iter().map(|x| x / norm));
                return true;
            }
        }
        false
    };
    if !push_start(&mut basis, &mut m_basis, &mut work) {
        return Err(ModalError::NonFinite {
            what: "Lanczos start vectors",
        });
    }
    // The step of the next convergence test, and the last test's
    // (step, q-th residual).
    let mut check = 2 * q;
    let mut last_check: Option<(usize, f64)> = None;
    for j in 0..dimension {
        let mqj = &m_basis[j * n..(j + 1) * n];
        factor.solve_into(mqj, w.as_mut_slice(), &mut work);
        w *= shift;
        deflate(w.as_mut_slice());
        let a = dot(mqj, w.as_slice());
        if !a.is_finite() {
            return Err(ModalError::NonFinite {
                what: "Lanczos vectors",
            });
        }
        alpha.push(a);
        reorthogonalize(w.as_mut_slice(), &basis, &m_basis, &mut coefficients);
        deflate(w.as_mut_slice());
        model.mass.mul_into(w.as_slice(), &mut mw, &mut work);
        let b = dot(w.as_slice(), &mw).sqrt();
        // ‖Op q_j‖_M² = α_j² + β_{j-1}² + β_j² in exact arithmetic.
        let before = (a * a + beta.last().map_or(0.0, |p: &f64| p * p) + b * b).sqrt();
        let steps = j + 1;
        let exhausted = steps == dimension;
        // NaN counts as a breakdown.
        let broke = b.is_nan() || b <= BREAKDOWN * before;
        if steps >= check || exhausted || broke {
            let b_last = if broke || exhausted { 0.0 } else { b };
            match converged(&alpha, &beta, b_last, q, exhausted) {
                Ok(done) => return Ok(finish(done, &basis, n, rigid.clone(), shift)),
                Err(relative) => check = steps + skip(relative, &mut last_check, steps),
            }
        }
        if exhausted {
            break;
        }
        if broke {
            beta.push(0.0);
            if !push_start(&mut basis, &mut m_basis, &mut work) {
                break;
            }
        } else {
            beta.push(b);
            basis.extend(w.iter().map(|x| x / b));
            m_basis.extend(mw.iter().map(|x| x / b));
        }
    }
    Err(ModalError::NotConverged {
        solver: "Lanczos iteration",
        iterations: dimension,
    })
}

/// The wanted Ritz vectors of T (θ descending, unit eigenvectors of T, as
/// the columns of an m × q matrix) and the next Ritz value.
struct Converged {
    s: DMatrix<f64>,
    next: Option<f64>,
}

/// T's wanted eigenpairs if the lowest `q` modes (largest θ) have
/// converged, with the (q+1)-th to [`NEXT_TOLERANCE`] when T has one;
/// otherwise the relative residual of the q-th, the last to converge,
/// which is tested first (NaN if T's eigenvalues could not be found).
fn converged(alpha: &[f64], beta: &[f64], b_last: f64, q: usize, exhausted: bool) -> Result<Converged, f64> {
    let m = alpha.len();
    let wanted = q.min(m);
    if wanted < q && !exhausted {
        return Err(f64::INFINITY);
    }
    let pairs = tridiagonal::eigenpairs(alpha, beta).ok_or(f64::NAN)?;
    // The relative residual |β_m s_mi| / θ_i of T's i-th largest pair.
    let relative = |i: usize| {
        let theta = pairs.values[i];
        if theta > 0.0 {
            (b_last * pairs.last(i)).abs() / theta
        } else {
            f64::INFINITY
        }
    };
    for i in std::iter::once(wanted - 1).chain(0..wanted - 1) {
        let r = relative(i);
        if r.is_nan() || r > TOLERANCE {
            return Err(r);
        }
    }
    let mut next = None;
    if let Some(&theta) = pairs.values.get(wanted).filter(|&&t| t > 0.0) {
        let r = relative(wanted);
        if r.is_nan() || r > NEXT_TOLERANCE {
            return Err(r);
        }
        next = Some(theta);
    }
    Ok(Converged {
        s: DMatrix::from_fn(m, wanted, |i, c| pairs.vector(c)[i]),
        next,
    })
}

/// Ritz vectors Q s_i, and the next eigenvalue's estimate λ = s (1 − θ)/θ.
fn finish(done: Converged, basis: &[f64], n: usize, rigid: DMatrix<f64>, shift: f64) -> Lanczos {
    let m = basis.len() / n;
    let q = DMatrixView::from_slice(basis, n, m);
    Lanczos {
        rigid,
        vectors: q * done.s,
        next: done.next.map(|t| shift * (1.0 - t) / t),
    }
}

/// Steps until the next convergence test, from the q-th residual's rate of
/// decrease since the last test: the steps that rate predicts, rounded up,
/// 1 to [`MAX_SKIP`]. Near convergence the rate is steady (0.01–0.04 per
/// step for the sixth mode of the seed arm), so the test lands on the step
/// that converges or the one after: a step past convergence costs less
/// than a test that comes one step short (about two steps). The seed arm's
/// six modes are tested at steps 12, 13 and 17 (rounding down: 12, 13, 16
/// and 17; 5 % of the solve).
fn skip(relative: f64, last: &mut Option<(usize, f64)>, steps: usize) -> usize {
    let predicted = match *last {
        Some((at, previous)) if relative < previous && relative.is_finite() => {
            let rate = (relative / previous).powf(1.0 / (steps - at) as f64);
            (TOLERANCE / relative).ln() / rate.ln()
        }
        _ => 0.0,
    };
    *last = Some((steps, relative));
    (predicted.ceil() as usize).clamp(1, MAX_SKIP)
}

/// w ← w − Q (MQ)ᵀ w, twice (classical Gram–Schmidt in the M inner
/// product: "twice is enough", Giraud et al. 2005); `c` is scratch.
fn reorthogonalize(w: &mut [f64], basis: &[f64], m_basis: &[f64], c: &mut Vec<f64>) {
    let n = w.len();
    for _ in 0..2 {
        c.clear();
        c.extend(m_basis.chunks_exact(n).map(|mq| dot(mq, w)));
        for (q, &ck) in basis.chunks_exact(n).zip(c.iter()) {
            w.iter_mut().zip(q).for_each(|(a, b)| *a -= ck * b);
        }
    }
}
