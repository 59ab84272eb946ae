//! The eigenpairs of a symmetric tridiagonal matrix T (diagonal α,
//! off-diagonal β), as Lanczos wants them: every eigenvalue with its unit
//! eigenvector, by implicit QL with Wilkinson's shift (EISPACK's tql2;
//! Wilkinson, *The Algebraic Eigenvalue Problem*, ch. 8).

/// QL iterations allowed per eigenvalue; it converges in two or three
/// (cubically), so this only stops a runaway.
const QL_ITERATIONS: usize = 30;

/// The eigenpairs of T.
pub(super) struct Eigenpairs {
    /// Eigenvalues, descending.
    pub values: Vec<f64>,
    /// Unit eigenvectors, column-major in the order of `values`.
    vectors: Vec<f64>,
}

impl Eigenpairs {
    /// The unit eigenvector of `values[i]` (sign arbitrary).
    pub fn vector(&self, i: usize) -> &[f64] {
        let m = self.values.len();
        &self.vectors[i * m..(i + 1) * m]
    }

    /// The last component of `vector(i)`: the Lanczos residual is
    /// |β_m| times it.
    pub fn last(&self, i: usize) -> f64 {
        self.vector(i)[self.values.len() - 1]
    }
}

/// The eigenpairs of T, or None if QL did not converge.
///
/// A Lanczos T is graded, its entries falling down the diagonal as the
/// Ritz values fall off; QL runs on T reversed, whose entries grow down the
/// diagonal, the grading that keeps its small eigenvalues accurate. The
/// rotations wait in turn on a square root and two divisions; applying
/// each to the eigenvector matrix (2m products) is independent of the next
/// rotation, so it runs in that wait.
pub(super) fn eigenpairs(alpha: &[f64], beta: &[f64]) -> Option<Eigenpairs> {
    let m = alpha.len();
    let mut d: Vec<f64> = alpha.iter().rev().copied().collect();
    let mut e: Vec<f64> = beta[..m.saturating_sub(1)].iter().rev().copied().collect();
    e.push(0.0);
    // Z = I, column-major; Z ← Z G for each rotation G of columns i, i + 1.
    let mut z = vec![0.0; m * m];
    for i in 0..m {
        z[i * m + i] = 1.0;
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
                let (zi, zn) = z[i * m..(i + 2) * m].split_at_mut(m);
                for (a, b) in zi.iter_mut().zip(zn) {
                    let f = *b;
                    *b = s * *a + c * f;
                    *a = c * *a - s * f;
                }
            }
            if !split {
                d[l] -= p;
                e[l] = g;
                e[last] = 0.0;
            }
        }
    }
    let mut order: Vec<usize> = (0..m).collect();
    order.sort_by(|&a, &b| d[b].total_cmp(&d[a]));
    // Back to T's order: the reversed T's row k is T's row m − 1 − k.
    let vectors = order
        .iter()
        .flat_map(|&j| z[j * m..(j + 1) * m].iter().rev().copied())
        .collect();
    Some(Eigenpairs {
        values: order.iter().map(|&j| d[j]).collect(),
        vectors,
    })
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
    /// double), the graded one, and the smallest, 1 × 1. Both are backward
    /// stable, each pair within O(m eps ‖T‖): eigenvalues to that, residuals
    /// ‖Tv − θv‖ to that, the vectors orthonormal to m eps, and a simple
    /// eigenvalue's vector the same as nalgebra's (up to sign) to both
    /// residuals over the gap to the next eigenvalue (Davis–Kahan). The
    /// last components, the Lanczos residual estimates, are compared as the
    /// sum of their squares over each set of equal eigenvalues (a double
    /// one's vectors are any orthonormal pair in its plane).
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
            let bound = m as f64 * f64::EPSILON * norm;
            let pairs = eigenpairs(&alpha, &beta).expect("QL converges");
            let same = |a: f64, b: f64| (a - b).abs() <= 1e-12 * norm;
            for (k, &theta) in pairs.values.iter().enumerate() {
                let expected = eig.eigenvalues[order[k]];
                assert!((theta - expected).abs() <= bound, "{k}: {theta} vs {expected}");
                let ours: f64 = (0..m)
                    .filter(|&i| same(pairs.values[i], theta))
                    .map(|i| pairs.last(i).powi(2))
                    .sum();
                let theirs: f64 = (0..m)
                    .filter(|&i| same(eig.eigenvalues[i], theta))
                    .map(|i| eig.eigenvectors[(m - 1, i)].powi(2))
                    .sum();
                assert!(
                    (ours - theirs).abs() < 1e-13,
                    "{k}: last components² {ours} vs {theirs}"
                );
                let v = nalgebra::DVector::from_column_slice(pairs.vector(k));
                let residual = (&t * &v - &v * theta).amax();
                assert!(residual <= bound, "{k}: residual {residual:e}");
                for j in 0..m {
                    let c = pairs
                        .vector(j)
                        .iter()
                        .zip(v.iter())
                        .map(|(a, b)| a * b)
                        .sum::<f64>();
                    let delta = if j == k { 1.0 } else { 0.0 };
                    assert!((c - delta).abs() <= m as f64 * f64::EPSILON, "{k}, {j}: {c:e}");
                }
                let gap = pairs
                    .values
                    .iter()
                    .map(|l| (l - theta).abs())
                    .filter(|&g| g > 1e-12 * norm)
                    .fold(f64::INFINITY, f64::min);
                if pairs.values.iter().filter(|&&l| same(l, theta)).count() == 1 {
                    let u = eig.eigenvectors.column(order[k]);
                    let apart = (&v - u).amax().min((&v + u).amax());
                    assert!(apart <= 2.0 * bound / gap, "{k}: {apart:e} apart, gap {gap:e}");
                }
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
        let pairs = eigenpairs(&alpha, &beta).expect("QL converges");
        for (k, &theta) in pairs.values.iter().enumerate() {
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
