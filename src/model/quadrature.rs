//! Six-point Gauss–Legendre quadrature on [0, 1]: exact for polynomials up to
//! degree 11. The heaviest element integrand is the mass term d(x)² N_i N_j
//! (degree 2 + 6 = 8) and the stiffness term d(x)⁴ N_i'' N_j'' (4 + 2 = 6),
//! so every element integral below is exact for a linearly varying diameter.

/// (point, weight) on [0, 1]; the weights sum to 1.
pub const GAUSS6: [(f64, f64); 6] = {
    // Abscissae and weights on [-1, 1] (Abramowitz & Stegun, Table 25.4).
    const X: [f64; 3] = [
        0.238_619_186_083_196_9,
        0.661_209_386_466_264_5,
        0.932_469_514_203_152,
    ];
    const W: [f64; 3] = [
        0.467_913_934_572_691,
        0.360_761_573_048_138_6,
        0.171_324_492_379_170_3,
    ];
    [
        ((1.0 - X[2]) / 2.0, W[2] / 2.0),
        ((1.0 - X[1]) / 2.0, W[1] / 2.0),
        ((1.0 - X[0]) / 2.0, W[0] / 2.0),
        ((1.0 + X[0]) / 2.0, W[0] / 2.0),
        ((1.0 + X[1]) / 2.0, W[1] / 2.0),
        ((1.0 + X[2]) / 2.0, W[2] / 2.0),
    ]
};

#[cfg(test)]
mod tests {
    use super::GAUSS6;

    /// Exact integrals of s^p on [0, 1] are 1/(p+1); the rule must hit them
    /// for p ≤ 11 to roundoff (1e-14: a dozen products of numbers ≤ 1).
    #[test]
    fn integrates_monomials_up_to_degree_eleven() {
        for p in 0..=11 {
            let q: f64 = GAUSS6.iter().map(|&(s, w)| w * s.powi(p)).sum();
            assert!((q - 1.0 / f64::from(p + 1)).abs() < 1e-14, "degree {p}: {q}");
        }
    }
}
