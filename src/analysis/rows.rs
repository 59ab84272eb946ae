//! Linear outputs of a run as rows over the integrator's coordinates.

use nalgebra::DMatrix;

use super::modal::ModalBasis;
use crate::model::SparseRow;

/// Rows evaluated side by side in one pass over the coordinates: each
/// coordinate's coefficients for a group of rows sit together, so a step's
/// few outputs cost one vector multiply-add per coordinate and group.
const GROUP: usize = 4;

/// Rows over q in the stepper's coordinates: as they are for physical
/// Newmark, times Φ (dense) for modal Newmark: for few rows in groups of
/// [`GROUP`] (each coordinate's coefficients of a group together), or for
/// many rows (the stresses) column-major, one axpy per mode, which
/// vectorizes across the rows.
pub(super) struct Rows {
    dense: Option<Dense>,
    sparse: Vec<SparseRow>,
}

enum Dense {
    /// Group g's coefficient of row 4g + l on coordinate j at
    /// `(g · n + j) · GROUP + l` (rows past the last are zero).
    Grouped { coefficients: Vec<f64>, n: usize },
    /// rows × n, column-major.
    ByColumns(DMatrix<f64>),
}

impl Rows {
    pub(super) fn new(rows: Vec<SparseRow>, basis: Option<&ModalBasis>) -> Self {
        Self::build(rows, basis, false)
    }

    /// Rows applied column by column (many rows).
    pub(super) fn many(rows: Vec<SparseRow>, basis: Option<&ModalBasis>) -> Self {
        Self::build(rows, basis, true)
    }

    fn build(rows: Vec<SparseRow>, basis: Option<&ModalBasis>, by_columns: bool) -> Self {
        let dense = basis.map(|b| {
            let n = b.eigenvalues.len();
            let mut o = DMatrix::zeros(rows.len(), n);
            for (r, row) in rows.iter().enumerate() {
                for &(i, c) in row {
                    for j in 0..n {
                        o[(r, j)] += c * b.vectors[(i, j)];
                    }
                }
            }
            if by_columns {
                return Dense::ByColumns(o);
            }
            let groups = rows.len().div_ceil(GROUP);
            let mut coefficients = vec![0.0; groups * n * GROUP];
            for r in 0..rows.len() {
                for j in 0..n {
                    coefficients[((r / GROUP) * n + j) * GROUP + r % GROUP] = o[(r, j)];
                }
            }
            Dense::Grouped { coefficients, n }
        });
        Self { dense, sparse: rows }
    }

    /// Per coordinate j, max over the rows of |row_j|, when the rows are
    /// dense (modal coordinates): then |row · x| ≤ Σ_j bound_j |x_j| for
    /// every row.
    pub(super) fn column_bound(&self) -> Option<Vec<f64>> {
        let of = |column: &mut dyn Iterator<Item = &f64>| column.fold(0.0, |m: f64, c| m.max(c.abs()));
        Some(match self.dense.as_ref()? {
            Dense::ByColumns(dense) => dense.column_iter().map(|c| of(&mut c.iter())).collect(),
            // The padding rows are zeros, which leave the maxima alone.
            Dense::Grouped { coefficients, n } => (0..*n)
                .map(|j| {
                    let groups = coefficients.chunks_exact(n * GROUP);
                    of(&mut groups.flat_map(|g| &g[j * GROUP..(j + 1) * GROUP]))
                })
                .collect(),
        })
    }

    pub(super) fn apply(&self, x: &[f64], out: &mut [f64]) {
        match &self.dense {
            Some(Dense::ByColumns(dense)) => {
                out.fill(0.0);
                for (column, &xj) in dense.as_slice().chunks_exact(out.len()).zip(x) {
                    for (v, c) in out.iter_mut().zip(column) {
                        *v += c * xj;
                    }
                }
            }
            Some(Dense::Grouped { coefficients, n }) => {
                for (values, group) in out.chunks_mut(GROUP).zip(coefficients.chunks_exact(n * GROUP)) {
                    // A last group of one or two rows is summed in as many lanes.
                    match values.len() {
                        1 => values.copy_from_slice(&grouped::<1>(group, x, 0)),
                        2 => values.copy_from_slice(&grouped::<2>(group, x, 0)),
                        rows => values.copy_from_slice(&grouped::<GROUP>(group, x, 0)[..rows]),
                    }
                }
            }
            None => {
                for (v, row) in out.iter_mut().zip(&self.sparse) {
                    *v = row.iter().map(|&(i, c)| c * x[i]).sum();
                }
            }
        }
    }

    /// Row `r` applied to `x`: the value [`Self::apply`] gives it, bit for
    /// bit (the same products, summed in the same order).
    pub(super) fn apply_one(&self, r: usize, x: &[f64]) -> f64 {
        match &self.dense {
            Some(Dense::ByColumns(dense)) => dense.row(r).iter().zip(x).fold(0.0, |v, (c, xj)| v + c * xj),
            Some(Dense::Grouped { coefficients, n }) => {
                let group = &coefficients[(r / GROUP) * n * GROUP..(r / GROUP + 1) * n * GROUP];
                grouped::<1>(group, x, r % GROUP)[0]
            }
            None => self.sparse[r].iter().map(|&(i, c)| c * x[i]).sum(),
        }
    }
}

/// Rows `first..first + L` of `group` applied to `x`: per row, the sums
/// over the even and over the odd coordinates, in order, then their sum
/// (two independent chains per row, so the additions' latency overlaps).
/// Each row's sum is the same, bit for bit, whatever `L` and `first`.
fn grouped<const L: usize>(group: &[f64], x: &[f64], first: usize) -> [f64; L] {
    debug_assert!(first + L <= GROUP);
    let (mut even, mut odd) = ([0.0; L], [0.0; L]);
    let pairs = group.chunks_exact(2 * GROUP).zip(x.chunks_exact(2));
    for (c, x) in pairs {
        let (c_even, c_odd) = (&c[first..first + L], &c[GROUP + first..GROUP + first + L]);
        for l in 0..L {
            even[l] += c_even[l] * x[0];
            odd[l] += c_odd[l] * x[1];
        }
    }
    let n = x.len();
    if n % 2 == 1 {
        let c = &group[(n - 1) * GROUP + first..(n - 1) * GROUP + first + L];
        for l in 0..L {
            even[l] += c[l] * x[n - 1];
        }
    }
    std::array::from_fn(|l| even[l] + odd[l])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Grouped rows against the plain product Σ_i c_i (Φ x)_i: every row
    /// count from 1 to 9 (full and partial groups) over odd and even
    /// numbers of coordinates; each row alone gives the same bits as the
    /// whole, and the column bound is the largest |coefficient|.
    #[test]
    fn grouped_rows_are_the_dense_product() {
        let value = |a: usize, b: usize| ((a * 31 + b * 17) % 23) as f64 / 7.0 - 1.5;
        for n in [5, 6] {
            let basis = ModalBasis {
                eigenvalues: vec![0.0; n],
                vectors: DMatrix::from_fn(n, n, value),
                rigid: 0,
            };
            let x: Vec<f64> = (0..n).map(|j| value(j, 3) * 10f64.powi(j as i32 - 2)).collect();
            for count in 1..=9 {
                let sparse: Vec<SparseRow> = (0..count)
                    .map(|r| vec![(r % n, 1.5), ((r + 2) % n, -0.25)])
                    .collect();
                let rows = Rows::new(sparse.clone(), Some(&basis));
                let mut out = vec![f64::NAN; count];
                rows.apply(&x, &mut out);
                let phi_x = &basis.vectors * nalgebra::DVector::from_column_slice(&x);
                let bound = rows.column_bound().unwrap();
                for (r, row) in sparse.iter().enumerate() {
                    let expected: f64 = row.iter().map(|&(i, c)| c * phi_x[i]).sum();
                    let scale: f64 = row.iter().map(|&(_, c)| c.abs()).sum::<f64>()
                        * x.iter().map(|v| v.abs()).sum::<f64>()
                        * 1.65; // |Φ_ij| ≤ 22/7 − 1.5
                    // Two codes' sums of n products: n ε of the absolute sum apart.
                    assert!(
                        (out[r] - expected).abs() <= 4.0 * n as f64 * f64::EPSILON * scale,
                        "{n} {count} {r}"
                    );
                    assert_eq!(
                        out[r].to_bits(),
                        rows.apply_one(r, &x).to_bits(),
                        "{n} {count} {r}"
                    );
                }
                for (j, b) in bound.iter().enumerate() {
                    let largest = sparse
                        .iter()
                        .map(|row| {
                            row.iter()
                                .map(|&(i, c)| c * basis.vectors[(i, j)])
                                .sum::<f64>()
                                .abs()
                        })
                        .fold(0.0, f64::max);
                    assert_eq!(b.to_bits(), largest.to_bits(), "{n} {count} bound {j}");
                }
            }
        }
    }
}
