//! Design variables → nodal diameters. Every parametrization is linear,
//! d_k = B_k x_k per designed link, so its Jacobian is the constant B_k:
//! - `nodal`: one variable per node, B = I;
//! - `linear`: root and tip diameter, B_j = [1 − s_j, s_j];
//! - `bspline = k`: k control points of a clamped uniform B-spline of
//!   degree min(3, k − 1) in s = x/L (de Boor, *A Practical Guide to
//!   Splines*), B_ji = N_i(s_j).

use nalgebra::{DMatrix, DVector};

/// How a designed link's diameter is described.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Parametrization {
    Nodal,
    Linear,
    /// Control points per link (≥ 2).
    Bspline(usize),
}

impl Parametrization {
    /// Design variables for a link of `elements` elements.
    pub fn variables(&self, elements: usize) -> usize {
        match *self {
            Self::Nodal => elements + 1,
            Self::Linear => 2,
            Self::Bspline(k) => k,
        }
    }

    /// B: (elements + 1) × variables, nodal diameters = B x.
    pub fn basis(&self, elements: usize) -> DMatrix<f64> {
        let nodes = elements + 1;
        let s = |j: usize| j as f64 / elements as f64;
        match *self {
            Self::Nodal => DMatrix::identity(nodes, nodes),
            Self::Linear => DMatrix::from_fn(nodes, 2, |j, i| if i == 0 { 1.0 - s(j) } else { s(j) }),
            Self::Bspline(k) => {
                let degree = 3.min(k - 1);
                let knots = clamped_knots(k, degree);
                DMatrix::from_fn(nodes, k, |j, i| bspline_basis(&knots, degree, i, s(j)))
            }
        }
    }

    /// The variables whose B x is closest (least squares) to `diameters`;
    /// exact when the parametrization can represent them.
    pub fn fit(&self, diameters: &[f64]) -> Vec<f64> {
        let b = self.basis(diameters.len() - 1);
        let d = DVector::from_column_slice(diameters);
        let normal = b.transpose() * &b;
        let rhs = b.transpose() * d;
        let x = normal.cholesky().expect("B has full column rank").solve(&rhs);
        x.iter().copied().collect()
    }
}

/// Knots 0 (degree + 1 times), uniform interior, 1 (degree + 1 times).
fn clamped_knots(count: usize, degree: usize) -> Vec<f64> {
    let interior = count - degree - 1;
    let mut t = vec![0.0; degree + 1];
    t.extend((1..=interior).map(|i| i as f64 / (interior + 1) as f64));
    t.extend(std::iter::repeat_n(1.0, degree + 1));
    t
}

/// N_{i,p}(s) by the Cox–de Boor recursion; s = 1 belongs to the last span.
fn bspline_basis(knots: &[f64], degree: usize, i: usize, s: f64) -> f64 {
    if degree == 0 {
        let last = knots[i + 1] >= 1.0 && s >= 1.0 && knots[i] < 1.0;
        return if (knots[i] <= s && s < knots[i + 1]) || last {
            1.0
        } else {
            0.0
        };
    }
    let mut v = 0.0;
    let left = knots[i + degree] - knots[i];
    if left > 0.0 {
        v += (s - knots[i]) / left * bspline_basis(knots, degree - 1, i, s);
    }
    let right = knots[i + degree + 1] - knots[i + 1];
    if right > 0.0 {
        v += (knots[i + degree + 1] - s) / right * bspline_basis(knots, degree - 1, i + 1, s);
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    /// B-spline bases are a partition of unity and reproduce linear functions
    /// (degree ≥ 1): a linear taper is represented exactly by every
    /// parametrization; roundoff 1e-14.
    #[test]
    fn every_parametrization_represents_a_linear_taper_exactly() {
        let d: Vec<f64> = (0..=10).map(|j| 0.012 - 0.004 * j as f64 / 10.0).collect();
        for p in [
            Parametrization::Nodal,
            Parametrization::Linear,
            Parametrization::Bspline(2),
            Parametrization::Bspline(6),
        ] {
            let b = p.basis(10);
            for j in 0..11 {
                assert!((b.row(j).sum() - 1.0).abs() < 1e-14, "{p:?}: partition of unity");
            }
            let x = p.fit(&d);
            let back = &b * DVector::from_vec(x);
            for j in 0..11 {
                assert!((back[j] - d[j]).abs() < 1e-14, "{p:?}: node {j}");
            }
        }
    }
}
