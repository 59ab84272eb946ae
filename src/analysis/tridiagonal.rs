//! Selected eigenpairs of a symmetric tridiagonal matrix T (diagonal α,
//! off-diagonal β): the k-th largest eigenvalue by bisection on Sturm
//! counts, its eigenvector by inverse iteration (Wilkinson, *The Algebraic
//! Eigenvalue Problem*, ch. 5; LAPACK's dstebz/dstein). Lanczos asks for a
//! few extreme pairs of a T that grows by one row per step: O(m) per count
//! and per solve, where a full eigendecomposition is O(m³) every step.

use crate::model::dot;

/// Absolute accuracy of the bisection, relative to T's spectral radius.
/// The caller polishes θ by a Rayleigh quotient of the inverse-iteration
/// vector; the bisection only has to isolate θ from its neighbours (beam
/// Ritz values lie ≥ 1e-6 of the radius apart at 2000 elements per link).
const BISECTION_WIDTH: f64 = 1e-12;
/// Sturm counts evaluated side by side: independent recurrences hide the
/// latency of each one's divisions. With fewer eigenvalues than lanes,
/// each one's bracket is cut at several points at once (multisection).
const LANES: usize = 8;

/// The eigenvalues of T with descending indices `ks` (0: the largest), by
/// multisection on Gershgorin's bounds, [`LANES`] counts at a time.
pub(super) fn eigenvalues(alpha: &[f64], beta: &[f64], ks: std::ops::Range<usize>) -> Vec<f64> {
    let m = alpha.len();
    debug_assert!(ks.end <= m);
    let (mut low, mut high) = (f64::INFINITY, f64::NEG_INFINITY);
    for i in 0..m {
        let r = if i > 0 { beta[i - 1].abs() } else { 0.0 } + if i + 1 < m { beta[i].abs() } else { 0.0 };
        low = low.min(alpha[i] - r);
        high = high.max(alpha[i] + r);
    }
    let width = BISECTION_WIDTH * low.abs().max(high.abs());
    let mut out = Vec::with_capacity(ks.len());
    let mut chunk = ks.start;
    while chunk < ks.end {
        let c = (ks.end - chunk).min(LANES);
        let points = LANES / c;
        // Eigenvalue e is the smallest x with more than below[e] eigenvalues below it.
        // (Lanes past the chunk's c are unused.)
        let below: [usize; LANES] = std::array::from_fn(|e| (m - 1).saturating_sub(chunk + e));
        let (mut lo, mut hi) = ([low; LANES], [high; LANES]);
        while (0..c).any(|e| hi[e] - lo[e] > width) {
            let mut x = [lo[0]; LANES];
            for (l, x) in x.iter_mut().take(c * points).enumerate() {
                let (e, j) = (l / points, l % points);
                *x = lo[e] + (hi[e] - lo[e]) * (j + 1) as f64 / (points + 1) as f64;
            }
            let count = sturm_counts(alpha, beta, &x);
            for e in 0..c {
                for j in 0..points {
                    let l = e * points + j;
                    if count[l] > below[e] {
                        hi[e] = hi[e].min(x[l]);
                    } else {
                        lo[e] = lo[e].max(x[l]);
                    }
                }
            }
        }
        out.extend((0..c).map(|e| 0.5 * (lo[e] + hi[e])));
        chunk += c;
    }
    out
}

/// The number of eigenvalues of T below each x (the negative pivots of the
/// LDLᵀ factorization of T − xI, by Sylvester's law of inertia). A zero
/// pivot is replaced by a tiny negative one, which counts x itself as
/// above an eigenvalue at x: the count is then that of x + 0.
fn sturm_counts(alpha: &[f64], beta: &[f64], x: &[f64; LANES]) -> [usize; LANES] {
    let tiny = f64::MIN_POSITIVE / f64::EPSILON;
    let mut d = [1.0; LANES];
    // Counted in floating point so that the lanes stay in vector registers.
    let mut count = [0.0f64; LANES];
    // β²_{i−1} of row i; row 0 has none.
    let squares = std::iter::once(0.0).chain(beta.iter().map(|b| b * b));
    for (&a, b2) in alpha.iter().zip(squares) {
        for l in 0..LANES {
            let v = (a - x[l]) - b2 / d[l];
            d[l] = if v == 0.0 { -tiny } else { v };
            count[l] += if d[l] < 0.0 { 1.0 } else { 0.0 };
        }
    }
    count.map(|c| c as usize)
}

/// θ = sᵀ T s for a unit vector s: an eigenvalue to the square of s's error.
pub(super) fn rayleigh_quotient(alpha: &[f64], beta: &[f64], s: &[f64]) -> f64 {
    let diagonal: f64 = alpha.iter().zip(s).map(|(a, x)| a * x * x).sum();
    let off: f64 = beta
        .iter()
        .zip(s.windows(2))
        .map(|(b, w)| 2.0 * b * w[0] * w[1])
        .sum();
    diagonal + off
}

/// A unit eigenvector of T for its eigenvalue `theta`, orthogonal to the
/// unit vectors `previous` (eigenvectors of other, possibly equal,
/// eigenvalues): inverse iteration with a partially pivoted LU of T − θI,
/// three solves from a fixed start (θ is within 1e-12 of the radius, so
/// each solve shrinks the other directions by that over their gap; the
/// third settles the vectors of a repeated eigenvalue).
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

    /// Against nalgebra's full eigendecomposition: a random T, one that
    /// splits (β = 0) into two copies of the same block (every eigenvalue
    /// double), and one whose eigenvalues spread over 12 decades (the
    /// shape of a Lanczos T of a beam).
    #[test]
    fn selected_pairs_match_the_full_decomposition() {
        let mut state = 12345u64;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let random: (Vec<f64>, Vec<f64>) = (
            (0..15).map(|_| next()).collect(),
            (0..14).map(|_| next()).collect(),
        );
        let block = ([2.0, 1.0, 3.0], [0.5, 0.7]);
        let split = (
            [block.0, block.0].concat(),
            [block.1.as_slice(), &[0.0], block.1.as_slice()].concat(),
        );
        let graded: (Vec<f64>, Vec<f64>) = (
            (0..10).map(|i: i32| 10f64.powi(-i * 4 / 3)).collect(),
            (0..9).map(|i: i32| 0.3 * 10f64.powi(-i * 4 / 3 - 1)).collect(),
        );
        for (alpha, beta) in [random, split, graded] {
            let t = dense(&alpha, &beta);
            let mut reference: Vec<f64> = t.clone().symmetric_eigen().eigenvalues.iter().copied().collect();
            reference.sort_by(|a, b| b.total_cmp(a));
            let norm = reference[0].abs().max(reference.last().unwrap().abs());
            let mut found: Vec<Vec<f64>> = Vec::new();
            let all = eigenvalues(&alpha, &beta, 0..alpha.len());
            for (k, &expected) in reference.iter().enumerate() {
                assert!((all[k] - expected).abs() <= BISECTION_WIDTH * norm, "{k} (lanes)");
                let theta = eigenvalues(&alpha, &beta, k..k + 1)[0];
                assert!(
                    (theta - expected).abs() <= BISECTION_WIDTH * norm,
                    "{k}: {theta} vs {expected}"
                );
                let v = eigenvector(&alpha, &beta, theta, &found);
                let polished = rayleigh_quotient(&alpha, &beta, &v);
                assert!(
                    (polished - expected).abs() <= 8.0 * f64::EPSILON * norm,
                    "{k}: {polished} vs {expected}"
                );
                let tv = &t * nalgebra::DVector::from_column_slice(&v);
                let residual = (0..v.len())
                    .map(|i| (tv[i] - polished * v[i]).abs())
                    .fold(0.0, f64::max);
                assert!(residual <= 1e-14 * norm, "{k}: residual {residual:e}");
                for p in &found {
                    let c: f64 = p.iter().zip(&v).map(|(a, b)| a * b).sum();
                    assert!(c.abs() < 1e-12, "{k}: not orthogonal, {c:e}");
                }
                found.push(v);
            }
        }
    }

    #[test]
    fn counts_are_the_eigenvalues_below() {
        let (alpha, beta) = ([4.0, -1.0, 2.0, 0.5], [1.0, 0.3, -2.0]);
        let eig = dense(&alpha, &beta).symmetric_eigen().eigenvalues;
        let x = [-10.0, -1.5, 0.0, 1.0, 2.5, 4.2, 10.0, 3.0];
        let counts = sturm_counts(&alpha, &beta, &x);
        for (x, count) in x.iter().zip(counts) {
            assert_eq!(count, eig.iter().filter(|&&l| l < *x).count(), "x = {x}");
        }
    }
}
