//! Symmetric matrices in profile (skyline) storage under a fill-free
//! ordering, and their Cholesky factors.
//!
//! The arm's matrices are banded within each link (a Hermite node couples to
//! its neighbours only), except for a few "border" coordinates — the joint
//! angles and the tip coordinates of every link but the last — that enter
//! the kinematics of every later link through M. Ordered last, the border
//! rows are full and the rest keep a half-bandwidth of 3, so the profile
//! holds O(n · border) entries and a Cholesky factor in the same profile
//! has no fill (George & Liu, *Computer Solution of Large Sparse Positive
//! Definite Systems*, §4). All indices in this API are the caller's; the
//! permutation is internal.

use nalgebra::DMatrix;

use super::dofs::SparseRow;
use super::dot;

/// A symmetric matrix: the lower triangle of each (permuted) row i from
/// column `first[i]` to the diagonal.
#[derive(Debug, Clone, PartialEq)]
pub struct ProfileMatrix {
    /// Storage position of each caller index.
    position: Vec<usize>,
    /// Caller index of each storage position.
    index: Vec<usize>,
    first: Vec<usize>,
    start: Vec<usize>,
    values: Vec<f64>,
    /// Rows 0..band hold exactly min(r, [`BAND`]) entries left of the
    /// diagonal (rows 0..BAND the ones they have): a link's rows, stored
    /// first; the products and solves take rows BAND..band as equal chunks.
    band: usize,
}

/// Entries left of the diagonal in a row inside a link: a Hermite node's
/// w and w' couple to the previous node's, so 2 or 3 of them. Rows with
/// fewer are padded with stored zeros to this many (no fill: the rows
/// they reach share no column to their left), and the products and solves
/// run over those rows as chunks of BAND + 1 entries, where looping over
/// each row's slice would cost more than its three products.
const BAND: usize = 3;
// The chunked rows' sums are written out term by term.
const _: () = assert!(BAND == 3);

impl ProfileMatrix {
    /// A zero matrix whose profile holds every pair of `groups` (each a set
    /// of caller indices that couple), stored in `order` (storage position →
    /// caller index).
    pub fn new<'g>(order: Vec<usize>, groups: impl IntoIterator<Item = &'g [usize]>) -> Self {
        let n = order.len();
        let mut position = vec![0; n];
        for (p, &i) in order.iter().enumerate() {
            position[i] = p;
        }
        let mut first: Vec<usize> = (0..n).collect();
        for g in groups {
            let lo = g.iter().map(|&i| position[i]).min().unwrap_or(0);
            for &i in g {
                let p = position[i];
                first[p] = first[p].min(lo);
            }
        }
        for (p, f) in first.iter_mut().enumerate() {
            *f = (*f).min(p.saturating_sub(BAND));
        }
        let band = first
            .iter()
            .enumerate()
            .position(|(p, &f)| f != p.saturating_sub(BAND))
            .unwrap_or(n);
        let mut start = Vec::with_capacity(n + 1);
        let mut total = 0;
        for (p, &f) in first.iter().enumerate() {
            start.push(total);
            total += p - f + 1;
        }
        start.push(total);
        Self {
            position,
            index: order,
            first,
            start,
            values: vec![0.0; total],
            band,
        }
    }

    /// A zero matrix with the same profile.
    pub fn zeros_like(&self) -> Self {
        Self {
            values: vec![0.0; self.values.len()],
            ..self.clone()
        }
    }

    pub fn len(&self) -> usize {
        self.first.len()
    }

    pub fn is_empty(&self) -> bool {
        self.first.is_empty()
    }

    /// Stored entries (the memory the profile takes).
    pub fn stored(&self) -> usize {
        self.values.len()
    }

    fn slot(&self, i: usize, j: usize) -> Option<usize> {
        let (pi, pj) = (self.position[i], self.position[j]);
        let (r, c) = if pi >= pj { (pi, pj) } else { (pj, pi) };
        (c >= self.first[r]).then(|| self.start[r] + c - self.first[r])
    }

    /// The diagonal, in caller order.
    pub fn to_diagonal(&self) -> Vec<f64> {
        (0..self.len()).map(|i| self.get(i, i)).collect()
    }

    /// A(i, j) (zero outside the profile).
    pub fn get(&self, i: usize, j: usize) -> f64 {
        self.slot(i, j).map_or(0.0, |s| self.values[s])
    }

    /// A(i, j) += v and, by symmetry, A(j, i) += v; (i, j) must be in the profile.
    pub fn add(&mut self, i: usize, j: usize, v: f64) {
        let s = self.slot(i, j).expect("entry inside the profile");
        self.values[s] += v;
    }

    /// The nonzero entries of each row (caller indices, both triangles): A
    /// as sparse rows, for products that should skip the profile's zeros.
    pub fn sparse_rows(&self) -> Vec<SparseRow> {
        let mut rows = vec![SparseRow::new(); self.len()];
        for r in 0..self.len() {
            for c in self.first[r]..=r {
                let v = self.values[self.start[r] + c - self.first[r]];
                if v == 0.0 {
                    continue;
                }
                let (i, j) = (self.index[r], self.index[c]);
                rows[i].push((j, v));
                if i != j {
                    rows[j].push((i, v));
                }
            }
        }
        for row in &mut rows {
            row.sort_unstable_by_key(|&(j, _)| j);
        }
        rows
    }

    /// ‖A‖∞: the largest absolute row sum.
    pub fn norm_inf(&self) -> f64 {
        let n = self.len();
        let mut sums = vec![0.0; n];
        for r in 0..n {
            let f = self.first[r];
            let row = &self.values[self.start[r]..self.start[r + 1]];
            for (k, &a) in row.iter().enumerate() {
                sums[r] += a.abs();
                if f + k != r {
                    sums[f + k] += a.abs();
                }
            }
        }
        sums.into_iter().fold(0.0, f64::max)
    }

    /// Whether every stored entry is a finite number.
    pub fn is_finite(&self) -> bool {
        self.values.iter().all(|v| v.is_finite())
    }

    /// a · self + b · other, for matrices of the same profile.
    pub fn combine(&self, a: f64, other: &Self, b: f64) -> Self {
        debug_assert_eq!(self.first, other.first);
        let values = self
            .values
            .iter()
            .zip(&other.values)
            .map(|(x, y)| a * x + b * y)
            .collect();
        Self {
            values,
            ..self.clone()
        }
    }

    /// y = A x.
    pub fn mul(&self, x: &[f64]) -> Vec<f64> {
        let (mut y, mut work) = (vec![0.0; x.len()], Vec::new());
        self.mul_into(x, &mut y, &mut work);
        y
    }

    /// y = A x, with `work` as scratch (no allocation once it has grown).
    pub fn mul_into(&self, x: &[f64], y: &mut [f64], work: &mut Vec<f64>) {
        let n = self.len();
        work.clear();
        work.extend(self.index.iter().map(|&i| x[i]));
        work.resize(2 * n, 0.0);
        let (xp, yp) = work.split_at_mut(n);
        let chunks = BAND.min(self.band)..self.band;
        for r in (0..chunks.start).chain(chunks.end..n) {
            let row = &self.values[self.start[r]..self.start[r + 1]];
            let f = self.first[r];
            let (diag, off) = row.split_last().expect("a row holds its diagonal");
            // Row r's lower part times x, and by symmetry its column into y.
            let xr = xp[r];
            for (y, a) in yp[f..r].iter_mut().zip(off) {
                *y += a * xr;
            }
            yp[r] += diag * xr + dot(off, &xp[f..r]);
        }
        let rows = &self.values[self.start[chunks.start]..self.start[chunks.end]];
        // Each window r − BAND..=r is BAND + 1 long: its indices need no checks.
        for (a, r) in rows.as_chunks::<{ BAND + 1 }>().0.iter().zip(chunks) {
            let (x, y) = (&xp[r - BAND..=r], &mut yp[r - BAND..=r]);
            let xr = x[BAND];
            for k in 0..BAND {
                y[k] += a[k] * xr;
            }
            y[BAND] += a[BAND] * xr + (a[0] * x[0] + a[1] * x[1] + a[2] * x[2]);
        }
        for (p, &i) in self.index.iter().enumerate() {
            y[i] = yp[p];
        }
    }

    /// The full matrix in caller order.
    pub fn to_dense(&self) -> DMatrix<f64> {
        let n = self.len();
        let mut a = DMatrix::zeros(n, n);
        for r in 0..n {
            for c in self.first[r]..=r {
                let v = self.values[self.start[r] + c - self.first[r]];
                let (i, j) = (self.index[r], self.index[c]);
                a[(i, j)] = v;
                a[(j, i)] = v;
            }
        }
        a
    }

    /// Cholesky factor of D A D with D = diag(A)^{-1/2} (equilibrated, so
    /// that w and w' of every size of element have unit diagonals). `None`
    /// when A is not positive definite.
    pub fn cholesky(&self) -> Option<ProfileCholesky> {
        let n = self.len();
        let diag: Vec<f64> = (0..n).map(|r| self.values[self.start[r + 1] - 1]).collect();
        if diag.iter().any(|&d| d.is_nan() || d <= 0.0) {
            return None;
        }
        let scale: Vec<f64> = diag.iter().map(|d| 1.0 / d.sqrt()).collect();
        let mut l = self.values.clone();
        for r in 0..n {
            let fr = self.first[r];
            for c in fr..=r {
                let fc = self.first[c];
                let lo = fr.max(fc);
                let (sr, sc) = (self.start[r], self.start[c]);
                let mut sum = l[sr + c - fr] * scale[r] * scale[c];
                for k in lo..c {
                    sum -= l[sr + k - fr] * l[sc + k - fc];
                }
                if c == r {
                    if sum.is_nan() || sum <= 0.0 {
                        return None;
                    }
                    l[sr + c - fr] = sum.sqrt();
                } else {
                    l[sr + c - fr] = sum / l[sc + c - fc];
                }
            }
        }
        let inverse_diagonal = (0..n).map(|r| 1.0 / l[self.start[r + 1] - 1]).collect();
        Some(ProfileCholesky {
            pattern: Self {
                values: l,
                ..self.clone()
            },
            scale,
            inverse_diagonal,
        })
    }
}

impl ProfileMatrix {
    /// The number of negative eigenvalues of A (its inertia, by Sylvester's
    /// law), from an LDLᵀ factorization without pivoting in the profile of
    /// A (Bathe, *Finite Element Procedures*, §11.4.3: the Sturm sequence
    /// property). The rows are first scaled by |A_ii|^{-1/2}, a congruence
    /// that keeps the inertia. `None` when a pivot vanishes (A is singular
    /// to working precision, or the count cannot be trusted there).
    pub fn negative_eigenvalues(&self) -> Option<usize> {
        let n = self.len();
        let scale: Vec<f64> = (0..n)
            .map(|r| {
                let d = self.values[self.start[r + 1] - 1].abs();
                if d > 0.0 { 1.0 / d.sqrt() } else { 1.0 }
            })
            .collect();
        // Row r holds L_rc (c < r) and D_r on the diagonal; `g` holds
        // L_rc · D_c for the row being factored.
        let mut l = self.values.clone();
        let mut pivots = vec![0.0; n];
        let mut g = vec![0.0; n];
        let mut negative = 0;
        for r in 0..n {
            let fr = self.first[r];
            let sr = self.start[r];
            for c in fr..r {
                let fc = self.first[c];
                let sc = self.start[c];
                let mut sum = l[sr + c - fr] * scale[r] * scale[c];
                for k in fr.max(fc)..c {
                    sum -= g[k] * l[sc + k - fc];
                }
                g[c] = sum;
                l[sr + c - fr] = sum / pivots[c];
            }
            let mut d = l[sr + r - fr] * scale[r] * scale[r];
            for c in fr..r {
                d -= g[c] * l[sr + c - fr];
            }
            if !d.is_finite() || d.abs() <= f64::EPSILON * 1e-3 {
                return None;
            }
            pivots[r] = d;
            l[sr + r - fr] = d;
            negative += usize::from(d < 0.0);
        }
        Some(negative)
    }
}

/// L Lᵀ = D A D in the profile of A.
#[derive(Debug, Clone)]
pub struct ProfileCholesky {
    pattern: ProfileMatrix,
    scale: Vec<f64>,
    /// 1 / L_rr: the sweeps multiply (a division per row would be most of
    /// their latency).
    inverse_diagonal: Vec<f64>,
}

impl ProfileCholesky {
    /// x = A⁻¹ b.
    pub fn solve(&self, b: &[f64]) -> Vec<f64> {
        let (mut out, mut work) = (vec![0.0; b.len()], Vec::new());
        self.solve_into(b, &mut out, &mut work);
        out
    }

    /// out = A⁻¹ b, with `work` as scratch (no allocation once it has grown).
    pub fn solve_into(&self, b: &[f64], out: &mut [f64], work: &mut Vec<f64>) {
        let p = &self.pattern;
        let n = p.len();
        work.clear();
        work.extend((0..n).map(|r| b[p.index[r]] * self.scale[r]));
        let x = work;
        // L y = b, then Lᵀ x = y, over rows ..BAND and band.. one by one
        // and the chunked rows between.
        let chunks = BAND.min(p.band)..p.band;
        let row = |r: usize| &p.values[p.start[r]..p.start[r + 1] - 1];
        let forward = |x: &mut [f64], r: usize| {
            let (before, rest) = x.split_at_mut(r);
            rest[0] = (rest[0] - dot(row(r), &before[p.first[r]..])) * self.inverse_diagonal[r];
        };
        let backward = |x: &mut [f64], r: usize| {
            let (before, rest) = x.split_at_mut(r);
            rest[0] *= self.inverse_diagonal[r];
            let xr = rest[0];
            for (xk, a) in before[p.first[r]..].iter_mut().zip(row(r)) {
                *xk -= a * xr;
            }
        };
        let rows = &p.values[p.start[chunks.start]..p.start[chunks.end]];
        let inverse = &self.inverse_diagonal[chunks.clone()];
        for r in 0..chunks.start {
            forward(x, r);
        }
        let rows = rows.as_chunks::<{ BAND + 1 }>().0;
        for ((a, d), r) in rows.iter().zip(inverse).zip(chunks.clone()) {
            let x = &mut x[r - BAND..=r];
            // x[2], the row before's, is the last to be known: it enters last.
            let known = x[BAND] - (a[0] * x[0] + a[1] * x[1]);
            x[BAND] = (known - a[2] * x[2]) * d;
        }
        for r in chunks.end..n {
            forward(x, r);
        }
        for r in (chunks.end..n).rev() {
            backward(x, r);
        }
        for ((a, d), r) in rows.iter().zip(inverse).zip(chunks.clone()).rev() {
            let x = &mut x[r - BAND..=r];
            x[BAND] *= d;
            let xr = x[BAND];
            for k in 0..BAND {
                x[k] -= a[k] * xr;
            }
        }
        for r in (0..chunks.start).rev() {
            backward(x, r);
        }
        for (r, &i) in p.index.iter().enumerate() {
            out[i] = x[r] * self.scale[r];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An arrow matrix (band + full last row) in a scrambled caller order:
    /// product, sparse rows, dense copy and solve agree with nalgebra to roundoff.
    #[test]
    fn profile_matrix_multiplies_and_solves_like_its_dense_copy() {
        let n = 9;
        let order: Vec<usize> = vec![3, 0, 7, 1, 5, 8, 2, 6, 4];
        let mut groups: Vec<Vec<usize>> = (0..n - 2).map(|p| vec![order[p], order[p + 1]]).collect();
        groups.push(order.clone());
        let mut a = ProfileMatrix::new(order.clone(), groups.iter().map(Vec::as_slice));
        for p in 0..n - 1 {
            a.add(order[p], order[p], 4.0 + p as f64);
            if p + 2 < n {
                a.add(order[p], order[p + 1], -1.0);
            }
            a.add(order[p], order[n - 1], 0.3 * (p as f64 + 1.0));
        }
        a.add(order[n - 1], order[n - 1], 50.0);
        let d = a.to_dense();
        let x: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
        let y = a.mul(&x);
        let yd = &d * nalgebra::DVector::from_column_slice(&x);
        let rows = a.sparse_rows();
        for i in 0..n {
            assert!((y[i] - yd[i]).abs() < 1e-13);
            assert!((super::super::dofs::evaluate(&rows[i], &x) - yd[i]).abs() < 1e-13);
            // Only the nonzeros, each once.
            let nonzeros = d.row(i).iter().filter(|v| **v != 0.0).count();
            assert_eq!(rows[i].len(), nonzeros);
        }
        let sol = a.cholesky().unwrap().solve(&y);
        for i in 0..n {
            assert!((sol[i] - x[i]).abs() < 1e-13, "{i}: {} vs {}", sol[i], x[i]);
        }
        assert!(
            a.combine(1.0, &a, -2.0).cholesky().is_none(),
            "−A is not positive definite"
        );
        // A − σI has as many negative eigenvalues as A has below σ.
        let eig = d.clone().symmetric_eigen().eigenvalues;
        let mut identity = a.zeros_like();
        for i in 0..n {
            identity.add(i, i, 1.0);
        }
        for sigma in [0.0, 4.5, 7.0, 9.9, 30.0, 60.0] {
            let below = eig.iter().filter(|&&l| l < sigma).count();
            assert_eq!(
                a.combine(1.0, &identity, -sigma).negative_eigenvalues(),
                Some(below),
                "σ = {sigma}"
            );
        }
    }
}
