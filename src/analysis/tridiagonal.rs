//! Eigenpairs of a symmetric tridiagonal matrix T (diagonal α,
//! off-diagonal β), as Lanczos wants them: every eigenvalue with the last
//! component of its eigenvector (the residual estimates), by implicit QL
//! with Wilkinson's shift accumulating that one row only (EISPACK's tql2;
//! Wilkinson, *The Algebraic Eigenvalue Problem*, ch. 8), O(m²) per call;
//! and the few wanted eigenvectors by inverse iteration (ch. 5; LAPACK's
//! dstein), O(m) each.

use crate::model::dot;

/// QL iterations allowed per eigenvalue; it converges in two or three
/// (cubically), so this only stops a runaway.
const QL_ITERATIONS: usize = 30;

/// The eigenvalues θ of T, descending, each with the last component of
/// its unit eigenvector (sign arbitrary), or None if QL did not converge.
///
/// A Lanczos T is graded, its entries falling down the diagonal as the
/// Ritz values fall off; QL runs on T reversed, whose entries grow down the
/// diagonal, the grading that keeps its small eigenvalues accurate. Each
/// rotation updates the two entries it touches of the tracked row of the
/// eigenvector matrix (the reversed T's first, T's last).
pub(super) fn eigenvalues_with_last_components(alpha: &[f64], beta: &[f64]) -> Option<Vec<(f64, f64)>> {
    let m = alpha.len();
    let mut d: Vec<f64> = alpha.iter().rev().copied().collect();
    let mut e: Vec<f64> = beta[..m.saturating_sub(1)].iter().rev().copied().collect();
    e.push(0.0);
    let mut z = vec![0.0; m];
    if let Some(first) = z.first_mut() {
        *first = 1.0;
    }
    for l in 0..m {
        let mut iterations = 0;
        loop {
            // The first negligible off-diagonal entry at or below row l.
            let mut last = l;
            while last + 1 < m && e[last].abs() > f64::EPSILON * (d[last].abs() + d[last + 1].abs()) {
                last += 1;
            }
            if last == l {
                break;
            }
            iterations += 1;
            if iterations > QL_ITERATIONS || !e[l].is_finite() {
                return None;
            }
            let mut g = (d[l + 1] - d[l]) / (2.0 * e[l]);
            let mut r = g.hypot(1.0);
            g = d[last] - d[l] + e[l] / (g + r.copysign(g));
            let (mut s, mut c, mut p) = (1.0, 1.0, 0.0);
            let mut split = false;
            for i in (l..last).rev() {
                let (f, b) = (s * e[i], c * e[i]);
                r = hypot(f, g);
                e[i + 1] = r;
                if r == 0.0 {
                    // Underflow: T splits at i + 1.
                    d[i + 1] -= p;
                    e[last] = 0.0;
                    split = true;
                    break;
                }
                s = f / r;
                c = g / r;
                g = d[i + 1] - p;
                r = (d[i] - g) * s + 2.0 * c * b;
                p = s * r;
                d[i + 1] = g + p;
                g = c * r - b;
                let zf = z[i + 1];
                z[i + 1] = s * z[i] + c * zf;
                z[i] = c * z[i] - s * zf;
            }
            if !split {
                d[l] -= p;
                e[l] = g;
                e[last] = 0.0;
            }
        }
    }
    let mut pairs: Vec<(f64, f64)> = d.into_iter().zip(z).collect();
    pairs.sort_by(|a, b| b.0.total_cmp(&a.0));
    Some(pairs)
}

/// √(a² + b²) without the scaling of `f64::hypot` (a library call that
/// cost more than the rest of QL's rotation, measured) where the squares
/// can neither overflow nor underflow: Lanczos' T has entries in (0, 1].
fn hypot(a: f64, b: f64) -> f64 {
    const SAFE: std::ops::RangeInclusive<f64> = 1e-100..=1e100;
    let big = a.abs().max(b.abs());
    if SAFE.contains(&big) {
        (a * a + b * b).sqrt()
    } else {
        a.hypot(b)
    }
}

/// A unit eigenvector of T for its eigenvalue `theta`, orthogonal to the
/// unit vectors `previous` (eigenvectors of other, possibly equal,
/// eigenvalues): inverse iteration with a partially pivoted LU of T − θI,
/// three solves from a fixed start (θ from QL is within a few eps of T's
/// norm, so each solve shrinks the other directions by that over their
/// gap; the third settles the vectors of a repeated eigenvalue).
pub(super) fn eigenvector(alpha: &[f64], beta: &[f64], theta: f64, previous: &[Vec<f64>]) -> Vec<f64> {
    let m = alpha.len();
    let scale = alpha
        .iter()
        .chain(beta.iter())
        .fold(0.0f64, |s, v| s.max(v.abs()))
        .max(f64::MIN_POSITIVE);
    // A pivot of exactly zero is perturbed by eps·‖T‖: the solve then
    // returns the (huge) multiple of the eigenvector that inverse
    // iteration wants.
    let floor = f64::EPSILON * scale;
    let lu = TridiagonalLu::new(alpha, beta, theta, floor);
    let mut x: Vec<f64> = (0..m).map(|i| 1.0 + ((i * 7 + 3) % 11) as f64 / 11.0).collect();
    for _ in 0..3 {
        orthonormalize(&mut x, previous);
        lu.solve(&mut x);
    }
    orthonormalize(&mut x, previous);
    x
}

/// x ← x without its components along the unit vectors `previous` (one
/// Gram–Schmidt pass, in order), scaled to unit length.
fn orthonormalize(x: &mut [f64], previous: &[Vec<f64>]) {
    for p in previous {
        let c = dot(p, x);
        x.iter_mut().zip(p).for_each(|(a, b)| *a -= c * b);
    }
    let norm = dot(x, x).sqrt();
    x.iter_mut().for_each(|v| *v /= norm);
}

/// P (T − θI) = L U with partial pivoting: U has two superdiagonals.
/// One row of each factor per entry (one allocation per factorization).
struct TridiagonalLu {
    rows: Vec<LuRow>,
}

struct LuRow {
    /// U's diagonal and two superdiagonals.
    u: [f64; 3],
    /// 1 / U_ii: the back substitution multiplies.
    inverse: f64,
    /// The multiplier of row i + 1, and whether rows i and i+1 were
    /// swapped (none in the last row).
    factor: f64,
    swapped: bool,
}

impl TridiagonalLu {
    fn new(alpha: &[f64], beta: &[f64], theta: f64, floor: f64) -> Self {
        let m = alpha.len();
        let mut rows = Vec::with_capacity(m);
        // The current row, from its diagonal on: [d, e, f].
        let mut row = [alpha[0] - theta, beta.first().copied().unwrap_or(0.0), 0.0];
        for i in 0..m {
            if i + 1 == m {
                if row[0].abs() < floor {
                    row[0] = floor;
                }
                rows.push(LuRow {
                    u: row,
                    inverse: 1.0 / row[0],
                    factor: 0.0,
                    swapped: false,
                });
                break;
            }
            let below = [
                beta[i],
                alpha[i + 1] - theta,
                beta.get(i + 1).copied().unwrap_or(0.0),
            ];
            let (mut pivot, other, swapped) = if below[0].abs() > row[0].abs() {
                (below, row, true)
            } else {
                (row, below, false)
            };
            if pivot[0].abs() < floor {
                pivot[0] = floor;
            }
            let factor = other[0] / pivot[0];
            rows.push(LuRow {
                u: pivot,
                inverse: 1.0 / pivot[0],
                factor,
                swapped,
            });
            row = [other[1] - factor * pivot[1], other[2] - factor * pivot[2], 0.0];
        }
        Self { rows }
    }

    /// x ← (T − θI)⁻¹ x.
    fn solve(&self, x: &mut [f64]) {
        let m = x.len();
        for (i, r) in self.rows[..m.saturating_sub(1)].iter().enumerate() {
            if r.swapped {
                x.swap(i, i + 1);
            }
            x[i + 1] -= r.factor * x[i];
        }
        for (i, r) in self.rows.iter().enumerate().rev() {
            let [_, e, f] = r.u;
            let mut s = x[i];
            if i + 1 < m {
                s -= e * x[i + 1];
            }
            if i + 2 < m {
                s -= f * x[i + 2];
            }
            x[i] = s * r.inverse;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dense(alpha: &[f64], beta: &[f64]) -> nalgebra::DMatrix<f64> {
        let m = alpha.len();
        nalgebra::DMatrix::from_fn(m, m, |i, j| {
            if i == j {
                alpha[i]
            } else if i == j + 1 {
                beta[j]
            } else if j == i + 1 {
                beta[i]
            } else {
                0.0
            }
        })
    }

    /// The number of eigenvalues of T below x: the negative pivots of the
    /// LDLᵀ factorization of T − xI (Sylvester's law of inertia).
    fn count_below(alpha: &[f64], beta: &[f64], x: f64) -> usize {
        let mut d = 1.0;
        let mut count = 0;
        for (i, &a) in alpha.iter().enumerate() {
            let b2 = if i > 0 { beta[i - 1] * beta[i - 1] } else { 0.0 };
            d = (a - x) - b2 / d;
            count += usize::from(d < 0.0);
        }
        count
    }

    fn random_tridiagonal() -> (Vec<f64>, Vec<f64>) {
        let mut state = 12345u64;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        (
            (0..15).map(|_| next()).collect(),
            (0..14).map(|_| next()).collect(),
        )
    }

    /// The shape of a Lanczos T of a beam: eigenvalues over 12 decades.
    fn graded_tridiagonal() -> (Vec<f64>, Vec<f64>) {
        (
            (0..10).map(|i: i32| 10f64.powi(-i * 4 / 3)).collect(),
            (0..9).map(|i: i32| 0.3 * 10f64.powi(-i * 4 / 3 - 1)).collect(),
        )
    }

    /// Against nalgebra's full eigendecomposition: a random T, one that
    /// splits (β = 0) into two copies of the same block (every eigenvalue
    /// double), the graded one, and the smallest, 1 × 1. The last
    /// components are compared as the sum of their squares over each set
    /// of equal eigenvalues (the eigenvectors of a double one are any
    /// orthonormal pair in its plane); the inverse-iteration vectors must
    /// be eigenvectors, orthonormal, with those last components.
    #[test]
    fn pairs_match_the_full_decomposition() {
        let block = ([2.0, 1.0, 3.0], [0.5, 0.7]);
        let split = (
            [block.0, block.0].concat(),
            [block.1.as_slice(), &[0.0], block.1.as_slice()].concat(),
        );
        for (alpha, beta) in [
            random_tridiagonal(),
            split,
            graded_tridiagonal(),
            (vec![0.25], vec![]),
        ] {
            let m = alpha.len();
            let t = dense(&alpha, &beta);
            let eig = t.clone().symmetric_eigen();
            let mut order: Vec<usize> = (0..m).collect();
            order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
            let norm = eig.eigenvalues.amax();
            let pairs = eigenvalues_with_last_components(&alpha, &beta).expect("QL converges");
            let same = |a: f64, b: f64| (a - b).abs() <= 1e-12 * norm;
            let mut found: Vec<Vec<f64>> = Vec::new();
            for (k, &(theta, last)) in pairs.iter().enumerate() {
                let expected = eig.eigenvalues[order[k]];
                // Both are backward stable: each within O(m eps ‖T‖).
                assert!(
                    (theta - expected).abs() <= m as f64 * f64::EPSILON * norm,
                    "{k}: {theta} vs {expected}"
                );
                let squares = |of: &mut dyn Iterator<Item = (f64, f64)>| -> f64 {
                    of.filter(|&(l, _)| same(l, theta)).map(|(_, z)| z * z).sum()
                };
                let ours = squares(&mut pairs.iter().copied());
                let theirs = squares(&mut (0..m).map(|i| (eig.eigenvalues[i], eig.eigenvectors[(m - 1, i)])));
                assert!(
                    (ours - theirs).abs() < 1e-13,
                    "{k}: last components² {ours} vs {theirs}"
                );
                let v = eigenvector(&alpha, &beta, theta, &found);
                let tv = &t * nalgebra::DVector::from_column_slice(&v);
                let residual = (0..m).map(|i| (tv[i] - theta * v[i]).abs()).fold(0.0, f64::max);
                assert!(residual <= 1e-14 * norm, "{k}: residual {residual:e}");
                // A simple eigenvalue's vector is determined to its
                // residual over the gap to the next (Davis–Kahan), QL's
                // row to eps over the same gap.
                let gap = pairs
                    .iter()
                    .map(|p| (p.0 - theta).abs())
                    .filter(|&g| g > 1e-12 * norm)
                    .fold(f64::INFINITY, f64::min);
                if pairs.iter().filter(|p| same(p.0, theta)).count() == 1 {
                    let bound = ((m as f64).sqrt() * residual + m as f64 * f64::EPSILON * norm) / gap;
                    let (ours, theirs) = (last.abs(), v[m - 1].abs());
                    assert!(
                        (ours - theirs).abs() <= bound,
                        "{k}: {ours} vs {theirs}, bound {bound:e}"
                    );
                }
                for p in &found {
                    let c: f64 = p.iter().zip(&v).map(|(a, b)| a * b).sum();
                    assert!(c.abs() < 1e-12, "{k}: not orthogonal, {c:e}");
                }
                found.push(v);
            }
        }
    }

    /// On the graded T each eigenvalue, down to 1e-12 of the largest, is
    /// found to 1e-12 of itself (not only of T's norm): the Sturm counts
    /// just below and just above it differ by exactly that eigenvalue.
    #[test]
    fn graded_eigenvalues_keep_their_relative_accuracy() {
        let (alpha, beta) = graded_tridiagonal();
        let m = alpha.len();
        let pairs = eigenvalues_with_last_components(&alpha, &beta).expect("QL converges");
        for (k, &(theta, _)) in pairs.iter().enumerate() {
            let width = 1e-12 * theta;
            assert_eq!(
                count_below(&alpha, &beta, theta - width),
                m - 1 - k,
                "{k}: {theta:e}"
            );
            assert_eq!(count_below(&alpha, &beta, theta + width), m - k, "{k}: {theta:e}");
        }
    }
}
