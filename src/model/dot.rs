//! The dot product of the solvers' inner loops.

/// Σ a_i b_i over the shorter length, in four partial sums: one running
/// sum would wait on each addition in turn, and the Lanczos iteration's
/// products with its vectors (42 long for the seed arm) are a large part
/// of a modal solve.
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (a[..n].chunks_exact(4), b[..n].chunks_exact(4));
    let mut s = [0.0f64; 4];
    for (l, (x, y)) in a.remainder().iter().zip(b.remainder()).enumerate() {
        s[l] = x * y;
    }
    for (x, y) in a.zip(b) {
        for l in 0..4 {
            s[l] += x[l] * y[l];
        }
    }
    (s[0] + s[1]) + (s[2] + s[3])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every length from 0 to 13 (each remainder, none and several
    /// chunks): the sum of products within the rounding of n additions;
    /// integers exactly; the shorter length counts.
    #[test]
    fn dot_is_the_sum_of_products() {
        for n in 0..14 {
            let a: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
            let b: Vec<f64> = (0..n).map(|i| 1.0 / (1.0 + i as f64)).collect();
            let naive: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
            let size: f64 = a.iter().zip(&b).map(|(x, y)| (x * y).abs()).sum();
            assert!(
                (dot(&a, &b) - naive).abs() <= 2.0 * n as f64 * f64::EPSILON * size,
                "n = {n}"
            );
            let ints: Vec<f64> = (0..n).map(|i| i as f64).collect();
            let exact = (0..n).map(|i| i * i).sum::<usize>() as f64;
            assert_eq!(dot(&ints, &ints).to_bits(), exact.to_bits());
            assert_eq!(
                dot(&ints, &ints[..n / 2]).to_bits(),
                dot(&ints[..n / 2], &ints[..n / 2]).to_bits()
            );
        }
    }
}
