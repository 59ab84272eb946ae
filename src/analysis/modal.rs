//! Modal analysis: K φ = λ M φ, λ = ω², for M symmetric positive definite.
//!
//! Three paths, chosen by size and by what is wanted:
//! - dense (every eigenpair, needed by modal Newmark): M = L Lᵀ, the
//!   standard problem (L⁻¹ K L⁻ᵀ) v = λ v, φ = L⁻ᵀ v, so Φᵀ M Φ = I;
//! - Lanczos (the lowest few of a small model, [`ModalBasis::solve`]):
//!   shift-invert Lanczos on the profile factor (`lanczos.rs`);
//! - sparse (the lowest few of a large model): subspace iteration with the fill-free profile
//!   Cholesky of K − σM (σ < 0, so it is positive definite despite the
//!   rigid modes) and Rayleigh–Ritz (Bathe, *Finite Element Procedures*,
//!   §11.6). The rigid modes are known exactly — the unit vectors of the
//!   joint angles, since w is measured in moving frames — and are deflated
//!   M-orthogonally at every step.
//!
//! The rigid eigenvalues are removed by count, not by threshold, and set to
//! exactly zero. Elastic eigenvalues are Rayleigh quotients in square-root
//! form ([`rayleigh_quotient`], [`energy_matrices`]): the quotient's error
//! is the square of the vector's, which removes the roundoff that the
//! pencil's spectral spread (~1e13 at 1000 elements per link) puts into
//! any factorization-based eigenvalue.

use nalgebra::{DMatrix, SymmetricEigen};

use super::lanczos;
use super::subspace::{
    SHIFT_START, deflate, m_orthonormalize, rayleigh_quotients, rigid_modes, ritz, shifted_factor,
    start_vectors,
};
use crate::model::{Model, rayleigh_quotient};
use crate::number::plain;

/// Failures of the eigen solver, one per matrix or test that failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModalError {
    #[error("the mass matrix M is not positive definite (its Cholesky factorization failed)")]
    MassNotPositiveDefinite,
    #[error(
        "the shifted stiffness K + {}·M is not positive definite (its profile Cholesky factorization failed)",
        plain(*.shift, 7)
    )]
    ShiftedStiffnessNotPositiveDefinite { shift: f64 },
    #[error("the mass matrix of the rigid modes (M over the joint angles) is not positive definite")]
    RigidMassNotPositiveDefinite,
    #[error(
        "the Rayleigh–Ritz matrices of the iteration subspace are not positive definite (its vectors became dependent)"
    )]
    RitzNotPositiveDefinite,
    #[error("the {solver} did not converge in {iterations} iterations")]
    NotConverged { solver: &'static str, iterations: usize },
    #[error("the {what} are not finite (the model's numbers overflow double precision)")]
    NonFinite { what: &'static str },
    #[error("mode {mode} is not an eigenpair: backward error {error:e} > {tolerance:e}")]
    Residual { mode: usize, error: f64, tolerance: f64 },
    #[error(
        "the Sturm sequence check counts {counted} eigenvalues below {} Hz where the solver found {found}: a mode was missed",
        plain(*.bound_hz, 7)
    )]
    MissedMode {
        counted: usize,
        found: usize,
        bound_hz: f64,
    },
    #[error(
        "link {link} has {elements} elements, more than the {limit} per link at which double precision still resolves the lowest frequencies (measured: 1e-4 relative error at 4000); use fewer elements"
    )]
    TooFine {
        link: usize,
        elements: usize,
        limit: usize,
    },
    #[error(
        "the Sturm sequence check at {} Hz is inconclusive (a zero pivot in the LDLᵀ factorization of K − σM)",
        plain(*.bound_hz, 7)
    )]
    SturmInconclusive { bound_hz: f64 },
    /// K is positive definite off the rigid modes, so an elastic
    /// eigenvalue is positive; one that is not is a rigid motion that the
    /// solver could not tell apart (M's conditioning beyond double precision).
    #[error(
        "mode {mode} has eigenvalue {} ≤ 0: double precision cannot tell it from a rigid motion (the masses or stiffnesses are too far apart)",
        plain(*.lambda, 7)
    )]
    NotElastic { mode: usize, lambda: f64 },
}

/// Eigenpairs of a model, ascending: all of them (dense) or the lowest.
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
/// Largest model whose modes are solved densely when all are wanted, and
/// by Lanczos when the lowest few are: the measured crossover of the dense
/// path with subspace iteration (0.9 ms dense vs 0.7 ms sparse at 82 DOFs;
/// 38 ms vs 3.6 ms at 322). Lanczos is faster than both at any size (70 µs
/// against 130 µs dense and 590 µs subspace for six modes of the seed arm),
/// but beyond this its Ritz vectors, taken from T, lose accuracy to the
/// solves' roundoff (1e-8 in f₁ at 1000 elements per link), which subspace
/// iteration's square-root Rayleigh–Ritz keeps at 1e-12.
pub const DENSE_MAX_DOFS: usize = 80;
/// Largest model given a complete basis for modal Newmark: up to here a
/// dense solve plus O(n) modal steps beats the sparse solve plus profile
/// solves per step over a few thousand steps (at 322 DOFs and 40 000 steps:
/// ~0.12 s against ~0.45 s).
pub const MODAL_NEWMARK_MAX_DOFS: usize = 500;
/// Subspace iterations allowed; convergence takes 5–20.
const SUBSPACE_MAX_ITERATIONS: usize = 300;
/// Relative change of the wanted Ritz values at which to stop. Their
/// roundoff floor, from the solves with a factor whose condition grows as
/// h⁻⁴, is ~1e-12 at 1000 elements per link (measured); 1e-11 in λ is
/// 5e-12 in ω.
const SUBSPACE_TOLERANCE: f64 = 1e-11;

impl ModalBasis {
    /// The rigid modes and the lowest `count` elastic ones: by Lanczos for
    /// small models, by subspace iteration for large ones.
    pub fn solve(model: &Model, count: usize) -> Result<Self, ModalError> {
        resolvable(model)?;
        if model.len() <= DENSE_MAX_DOFS {
            Self::lanczos(model, count)
        } else {
            Self::lowest(model, count)
        }
    }

    /// The rigid modes and the lowest `count` elastic ones by shift-invert
    /// Lanczos, given their Rayleigh quotients and verified.
    pub fn lanczos(model: &Model, count: usize) -> Result<Self, ModalError> {
        finite(model)?;
        let found = lanczos::lowest(model, count)?;
        let values = (0..found.vectors.ncols())
            .map(|c| rayleigh_quotient(model, found.vectors.column(c).as_slice()))
            .collect();
        Self::verified(model, &found.rigid, &found.vectors, values, found.next)
    }

    /// The basis of the rigid modes and the elastic pairs (`values`, the
    /// columns of `elastic`) once it is verified: finite, each pair an
    /// eigenpair ([`Self::verify`]), and no eigenvalue missed below the
    /// highest (a Sturm count halfway to `next`, the next Ritz value, or
    /// [`STURM_MARGIN`] above it when there is none).
    fn verified(
        model: &Model,
        rigid: &DMatrix<f64>,
        elastic: &DMatrix<f64>,
        values: Vec<f64>,
        next: Option<f64>,
    ) -> Result<Self, ModalError> {
        let (r, q) = (rigid.ncols(), elastic.ncols());
        let mut vectors = DMatrix::zeros(model.len(), r + q);
        vectors.columns_mut(0, r).copy_from(rigid);
        vectors.columns_mut(r, q).copy_from(elastic);
        let mut eigenvalues = vec![0.0; r];
        eigenvalues.extend(values);
        let basis = Self {
            eigenvalues,
            vectors,
            rigid: r,
        };
        basis.verify(model)?;
        // Far from both neighbours, where the inertia count is safe from roundoff.
        let lambda_q = basis.eigenvalues[r + q - 1];
        let next = next.unwrap_or(lambda_q * (1.0 + 2.0 * STURM_MARGIN));
        sturm_check(model, r + q, 0.5 * (lambda_q + next))?;
        Ok(basis)
    }

    /// The basis a simulation wants: complete (for modal Newmark) up to
    /// [`MODAL_NEWMARK_MAX_DOFS`], the lowest `count` beyond.
    pub fn for_dynamics(model: &Model, count: usize) -> Result<Self, ModalError> {
        resolvable(model)?;
        if model.len() <= MODAL_NEWMARK_MAX_DOFS {
            Self::dense(model)
        } else {
            Self::lowest(model, count)
        }
    }

    /// A Ritz basis for the response to forces on the coordinates `dofs`:
    /// this basis' modes plus the residual static response to a unit
    /// force on each of `dofs` (K⁻¹ e minus its part in the basis: modal
    /// truncation augmentation, Dickens, Nakagawa & Wittbrodt 1997),
    /// Rayleigh–Ritz on the union. The high modes a point load excites are
    /// quasi-static at low frequency, so a few extra vectors stand in for
    /// all of them. Its eigenvalues are Ritz values (K- and M-orthogonal
    /// vectors, like modes); the rigid modes are kept as they are.
    pub fn with_static_correction(&self, model: &Model, dofs: &[usize]) -> Result<Self, ModalError> {
        let n = model.len();
        let r = self.rigid;
        let rigid = self.vectors.columns(0, r).into_owned();
        // K itself when there is no rigid mode; with rigid modes K + sM
        // (positive definite), deflated: the static response of the
        // elastic part.
        let shift = if r == 0 {
            0.0
        } else {
            SHIFT_START * self.eigenvalues.last().copied().unwrap_or(1.0).max(1.0)
        };
        let factor = shifted_factor(model, shift)?;
        let elastic = self.vectors.columns(r, self.vectors.ncols() - r);
        let mut z = DMatrix::zeros(n, elastic.ncols() + dofs.len());
        for j in 0..elastic.ncols() {
            z.set_column(j, &elastic.column(j));
        }
        for (c, &d) in dofs.iter().enumerate() {
            let mut e = vec![0.0; n];
            e[d] = 1.0;
            z.set_column(
                elastic.ncols() + c,
                &nalgebra::DVector::from_vec(factor.solve(&e)),
            );
        }
        deflate(model, &rigid, &mut z);
        m_orthonormalize(model, &rigid, &mut z, 0);
        let (values, vectors) = ritz(model, &z)?;
        let values = rayleigh_quotients(model, &vectors, values, z.ncols());
        let mut all = DMatrix::zeros(n, r + z.ncols());
        for j in 0..r {
            all.set_column(j, &rigid.column(j));
        }
        for j in 0..z.ncols() {
            all.set_column(r + j, &vectors.column(j));
        }
        let mut eigenvalues = vec![0.0; r];
        eigenvalues.extend(values);
        Ok(Self {
            eigenvalues,
            vectors: all,
            rigid: r,
        })
    }

    /// Whether every eigenpair is present (modal Newmark needs all).
    pub fn is_complete(&self) -> bool {
        self.vectors.ncols() == self.vectors.nrows()
    }

    /// Solves the generalized problem of `model` densely: every eigenpair,
    /// the elastic eigenvalues as Rayleigh quotients, verified.
    pub fn dense(model: &Model) -> Result<Self, ModalError> {
        finite(model)?;
        let n = model.len();
        let m = model.mass.to_dense();
        let k = model.stiffness.to_dense();
        let chol = m.cholesky().ok_or(ModalError::MassNotPositiveDefinite)?;
        let l = chol.l();
        let lt = l.transpose();
        let x = l
            .solve_lower_triangular(&k)
            .ok_or(ModalError::MassNotPositiveDefinite)?;
        let a = l
            .solve_lower_triangular(&x.transpose())
            .ok_or(ModalError::MassNotPositiveDefinite)?;
        let a = (&a + a.transpose()) * 0.5;
        let eig = symmetric_eigen(a)?;
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&i, &j| eig.eigenvalues[i].total_cmp(&eig.eigenvalues[j]));
        let rigid = model.rigid_coordinates().len();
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
        let basis = Self {
            eigenvalues,
            vectors,
            rigid,
        };
        basis.verify(model)?;
        Ok(basis)
    }

    /// The rigid modes and the lowest `count` elastic modes by subspace
    /// iteration on the profile Cholesky factor of K − σM.
    pub fn lowest(model: &Model, count: usize) -> Result<Self, ModalError> {
        let n = model.len();
        let rigid_basis = rigid_modes(model)?;
        let r = rigid_basis.ncols();
        let q = count.clamp(1, n - r);
        let p = (2 * q).max(q + 8).min(n - r);
        let kd = model.stiffness.to_diagonal();
        let md = model.mass.to_diagonal();
        let top = kd.iter().zip(&md).map(|(k, m)| k / m).fold(0.0f64, f64::max);
        let mut shift = SHIFT_START * top;
        let mut factor = shifted_factor(model, shift)?;
        let mut y = start_vectors(n, p);
        let mut previous: Vec<f64> = vec![f64::INFINITY; q];
        for iteration in 1..=SUBSPACE_MAX_ITERATIONS {
            let mut z = DMatrix::zeros(n, p);
            for j in 0..p {
                let rhs = model.mass.mul(y.column(j).as_slice());
                z.set_column(j, &nalgebra::DVector::from_vec(factor.solve(&rhs)));
            }
            deflate(model, &rigid_basis, &mut z);
            let (values, vectors) = match ritz(model, &z) {
                Err(ModalError::RitzNotPositiveDefinite) => {
                    m_orthonormalize(model, &rigid_basis, &mut z, iteration);
                    ritz(model, &z)?
                }
                other => other?,
            };
            let values = rayleigh_quotients(model, &vectors, values, q);
            y = vectors;
            let change = values[..q]
                .iter()
                .zip(&previous)
                .map(|(a, b)| ((a - b) / a).abs())
                .fold(0.0, f64::max);
            previous = values[..q].to_vec();
            if values[0] < 0.5 * shift || iteration == 1 {
                // Shift to the fundamental: positive definite, well conditioned,
                // and ratios (λ_i + |σ|)/(λ_{p+1} + |σ|) small.
                shift = values[0];
                factor = shifted_factor(model, shift)?;
            } else if change < SUBSPACE_TOLERANCE {
                let elastic = y.columns(0, q).into_owned();
                let next = values.get(q).copied();
                return Self::verified(model, &rigid_basis, &elastic, values[..q].to_vec(), next);
            }
        }
        Err(ModalError::NotConverged {
            solver: "subspace iteration",
            iterations: SUBSPACE_MAX_ITERATIONS,
        })
    }

    /// Finite numbers, every elastic eigenvalue positive, and every elastic
    /// pair an eigenpair of a nearby pencil: backward error
    /// ‖Kφ − λMφ‖∞ / ((‖K‖∞ + λ‖M‖∞) ‖φ‖∞) within
    /// [`BACKWARD_ERROR_TOLERANCE`] (Higham, *Accuracy and Stability of
    /// Numerical Algorithms*, §7.1, for the generalized problem).
    fn verify(&self, model: &Model) -> Result<(), ModalError> {
        if !(self.eigenvalues.iter().all(|v| v.is_finite()) && self.vectors.iter().all(|v| v.is_finite())) {
            return Err(ModalError::NonFinite {
                what: "eigenvalues or mode shapes",
            });
        }
        let (k_norm, m_norm) = (model.stiffness.norm_inf(), model.mass.norm_inf());
        let n = model.len();
        let (mut kphi, mut mphi, mut work) = (vec![0.0; n], vec![0.0; n], Vec::new());
        for c in self.rigid..self.eigenvalues.len() {
            let phi = self.vectors.column(c);
            let lambda = self.eigenvalues[c];
            if lambda <= 0.0 {
                return Err(ModalError::NotElastic {
                    mode: c - self.rigid + 1,
                    lambda,
                });
            }
            model.stiffness.mul_into(phi.as_slice(), &mut kphi, &mut work);
            model.mass.mul_into(phi.as_slice(), &mut mphi, &mut work);
            let residual = kphi
                .iter()
                .zip(&mphi)
                .fold(0.0f64, |m, (k, mm)| m.max((k - lambda * mm).abs()));
            let scale = (k_norm + lambda.abs() * m_norm) * phi.amax();
            let error = residual / scale;
            if error.is_nan() || error > BACKWARD_ERROR_TOLERANCE {
                return Err(ModalError::Residual {
                    mode: c - self.rigid + 1,
                    error,
                    tolerance: BACKWARD_ERROR_TOLERANCE,
                });
            }
        }
        Ok(())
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

/// Largest backward error of an accepted eigenpair. Converged pairs
/// measure 1e-16 to 1e-13 (dense and subspace paths, up to 2000 elements
/// per link); a pair off by more than roundoff shows orders of magnitude
/// more, so 1e-9 separates the two with room on both sides.
const BACKWARD_ERROR_TOLERANCE: f64 = 1e-9;
/// Finest mesh, in elements per link, whose frequencies are trusted. The
/// factor of K − σM loses accuracy as h⁻⁴, and the frequencies with the
/// square of it. Measured against the exact solution (tests/flexarm/
/// scale.rs), worst of the lowest six: on five arms at 2000 elements per
/// link ≤ 1.3e-7; on the seed arm 8e-6 at 3000, 1.2e-4 at 4000, 0.15 at
/// 10 000. Problem files are held to this limit; a model built in code is
/// refused beyond it.
pub const MAX_RESOLVED_ELEMENTS: usize = 2_000;

/// Where the Sturm check counts when every mode was wanted (no next Ritz
/// value): λ_q (1 + margin). The count of K − σM is exact unless σ lies
/// within about eps·cond(K − σM) of an eigenvalue (3e-3 relative at 2000
/// elements per link); beam eigenvalues are tens of percent apart.
const STURM_MARGIN: f64 = 0.05;

/// Refuses a model whose M or K holds a non-finite number.
fn finite(model: &Model) -> Result<(), ModalError> {
    if model.mass.is_finite() && model.stiffness.is_finite() {
        Ok(())
    } else {
        Err(ModalError::NonFinite {
            what: "mass and stiffness matrices",
        })
    }
}

/// Refuses meshes finer than [`MAX_RESOLVED_ELEMENTS`].
fn resolvable(model: &Model) -> Result<(), ModalError> {
    match model
        .arm
        .links
        .iter()
        .enumerate()
        .find(|(_, l)| l.elements() > MAX_RESOLVED_ELEMENTS)
    {
        Some((k, l)) => Err(ModalError::TooFine {
            link: k + 1,
            elements: l.elements(),
            limit: MAX_RESOLVED_ELEMENTS,
        }),
        None => Ok(()),
    }
}

/// Checks that K − σM has exactly `found` negative eigenvalues, i.e. that
/// no eigenvalue below σ = `bound` was missed.
fn sturm_check(model: &Model, found: usize, bound: f64) -> Result<(), ModalError> {
    let bound_hz = bound.max(0.0).sqrt() / std::f64::consts::TAU;
    let counted = model
        .stiffness
        .combine(1.0, &model.mass, -bound)
        .negative_eigenvalues()
        .ok_or(ModalError::SturmInconclusive { bound_hz })?;
    if counted == found {
        Ok(())
    } else {
        Err(ModalError::MissedMode {
            counted,
            found,
            bound_hz,
        })
    }
}

/// Eigen-decomposition of a symmetric matrix with a bounded iteration count.
pub(super) fn symmetric_eigen(a: DMatrix<f64>) -> Result<SymmetricEigen<f64, nalgebra::Dyn>, ModalError> {
    if !a.iter().all(|v| v.is_finite()) {
        return Err(ModalError::NonFinite {
            what: "reduced eigenproblem's matrix entries",
        });
    }
    let iterations = EIGEN_SWEEPS_PER_DOF * a.nrows().max(1);
    SymmetricEigen::try_new(a, f64::EPSILON, iterations).ok_or(ModalError::NotConverged {
        solver: "symmetric QR iteration",
        iterations,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Numbers in the solver's errors are plain, like the console's
    /// (a random study campaign showed "K + 1.1296833333333338e0·M").
    #[test]
    fn errors_show_plain_numbers() {
        let e = ModalError::ShiftedStiffnessNotPositiveDefinite {
            shift: 1.1296833333333338,
        };
        assert!(e.to_string().contains("K + 1.129683·M"), "{e}");
    }
}
