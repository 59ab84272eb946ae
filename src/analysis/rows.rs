//! Linear outputs of a run as rows over the integrator's coordinates.

use nalgebra::DMatrix;

use super::modal::ModalBasis;
use crate::model::SparseRow;

/// Rows over q in the stepper's coordinates: as they are for physical
/// Newmark, times Φ (dense) for modal Newmark: row-major, one dot product
/// per row, or for many rows (the stresses) column-major, one axpy per
/// mode, which vectorizes across the rows.
pub(super) struct Rows {
    dense: Option<(DMatrix<f64>, usize)>,
    by_columns: bool,
    sparse: Vec<SparseRow>,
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
            // nalgebra stores by columns; the row-major form is its transpose.
            (if by_columns { o } else { o.transpose() }, n)
        });
        Self {
            dense,
            by_columns,
            sparse: rows,
        }
    }

    /// Per coordinate j, max over the rows of |row_j|, when the rows are
    /// dense (modal coordinates): then |row · x| ≤ Σ_j bound_j |x_j| for
    /// every row.
    pub(super) fn column_bound(&self) -> Option<Vec<f64>> {
        let (dense, _) = self.dense.as_ref()?;
        let of = |column: &mut dyn Iterator<Item = &f64>| column.fold(0.0, |m: f64, c| m.max(c.abs()));
        Some(if self.by_columns {
            dense.column_iter().map(|c| of(&mut c.iter())).collect()
        } else {
            dense.row_iter().map(|r| of(&mut r.iter())).collect()
        })
    }

    pub(super) fn apply(&self, x: &[f64], out: &mut [f64]) {
        match &self.dense {
            Some((dense, _)) if self.by_columns => {
                out.fill(0.0);
                for (column, &xj) in dense.as_slice().chunks_exact(out.len()).zip(x) {
                    for (v, c) in out.iter_mut().zip(column) {
                        *v += c * xj;
                    }
                }
            }
            Some((dense, n)) => {
                for (v, row) in out.iter_mut().zip(dense.as_slice().chunks_exact(*n)) {
                    *v = dot(row, x);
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
            Some((dense, _)) if self.by_columns => {
                dense.row(r).iter().zip(x).fold(0.0, |v, (c, xj)| v + c * xj)
            }
            Some((dense, n)) => dot(&dense.as_slice()[r * n..(r + 1) * n], x),
            None => self.sparse[r].iter().map(|&(i, c)| c * x[i]).sum(),
        }
    }
}

/// a · b with four partial sums (the compiler may then use SIMD lanes).
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut partial = [0.0; 4];
    let (a4, b4) = (a.chunks_exact(4), b.chunks_exact(4));
    let tail: f64 = a4
        .remainder()
        .iter()
        .zip(b4.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (x, y) in a4.zip(b4) {
        for i in 0..4 {
            partial[i] += x[i] * y[i];
        }
    }
    (partial[0] + partial[1]) + (partial[2] + partial[3]) + tail
}
