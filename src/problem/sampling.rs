//! Deterministic sampling for the designs of experiments of `[study]`
//! (docs/studies.md). Every number is a pure function of the seed, the
//! variant's number and the parameter's number, so any machine and any
//! shard layout draw the same samples without sharing state:
//!
//! - [`unit`]: a uniform number in (0, 1) from the SplitMix64 finalizer of
//!   the three keys;
//! - [`stratum`]: a pseudo-random permutation of 0..n (a balanced Feistel
//!   network on the next even power of two, walked until it lands in
//!   0..n), the latin-hypercube stratum of each variant;
//! - [`normal_quantile`]: the standard normal's inverse CDF (Acklam's
//!   rational approximation, relative error below 1.2e-9).

/// The SplitMix64 output function: a bijective 64-bit mixer.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A 64-bit key from a seed, a stream tag and two indices.
fn key(seed: u64, stream: u64, a: u64, b: u64) -> u64 {
    mix(mix(mix(seed ^ stream.rotate_left(32)) ^ a) ^ b.wrapping_mul(0xD6E8_FEB8_6659_FD93))
}

/// Stream tags: the jitter inside a stratum (or the Monte Carlo draw) and
/// the permutation of the strata never share a key.
const DRAW: u64 = 1;
const PERMUTATION: u64 = 2;

/// A uniform number in the open interval (0, 1): the 53 high bits of the
/// key of (`seed`, `variant`, `parameter`), centred in their cell.
pub fn unit(seed: u64, variant: u64, parameter: u64) -> f64 {
    let bits = key(seed, DRAW, variant, parameter) >> 11;
    (bits as f64 + 0.5) * (1.0 / (1u64 << 53) as f64)
}

/// Rounds of the Feistel network; four make a pseudo-random permutation
/// from a good round function (Luby–Rackoff).
const ROUNDS: u64 = 4;

/// The stratum (0..n) of `variant` (0..n) for `parameter`: a permutation
/// of 0..n, a different one per seed and parameter.
pub fn stratum(seed: u64, parameter: u64, variant: u64, n: u64) -> u64 {
    assert!(variant < n, "variant {variant} of {n}");
    if n == 1 {
        return 0;
    }
    let bits = 64 - (n - 1).leading_zeros();
    let half = bits.div_ceil(2);
    let mask = (1u64 << half) - 1;
    let mut x = variant;
    loop {
        let (mut left, mut right) = (x >> half, x & mask);
        for round in 0..ROUNDS {
            let f = key(seed, PERMUTATION, parameter * ROUNDS + round, right) & mask;
            (left, right) = (right, left ^ f);
        }
        x = (left << half) | right;
        // Cycle walking: the permutation of 0..2^(2·half) restricted to 0..n.
        if x < n {
            return x;
        }
    }
}

/// Φ⁻¹(p) for p in (0, 1): Acklam's rational approximation, a central
/// rational function and two tail ones in √(−2 ln p).
pub fn normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969683028665376e1,
        2.209460984245205e2,
        -2.759285104469687e2,
        1.38357751867269e2,
        -3.066479806614716e1,
        2.506628277459239,
    ];
    const B: [f64; 5] = [
        -5.447609879822406e1,
        1.615858368580409e2,
        -1.556989798598866e2,
        6.680131188771972e1,
        -1.328068155288572e1,
    ];
    const C: [f64; 6] = [
        -7.784894002430293e-3,
        -3.223964580411365e-1,
        -2.400758277161838,
        -2.549732539343734,
        4.374664141464968,
        2.938163982698783,
    ];
    const D: [f64; 4] = [
        7.784695709041462e-3,
        3.224671290700398e-1,
        2.445134137142996,
        3.754408661907416,
    ];
    const LOW: f64 = 0.02425;
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    if p < LOW {
        tail((-2.0 * p.ln()).sqrt())
    } else if p <= 1.0 - LOW {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    } else {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Φ(x) by composite Simpson on the density from 0 (Φ(0) = ½): an
    /// oracle independent of the rational approximation.
    fn normal_cdf(x: f64) -> f64 {
        let n = 20_000;
        let h = x / n as f64;
        let phi = |t: f64| (-0.5 * t * t).exp() / (2.0 * std::f64::consts::PI).sqrt();
        let mut s = phi(0.0) + phi(x);
        for i in 1..n {
            s += if i % 2 == 1 { 4.0 } else { 2.0 } * phi(i as f64 * h);
        }
        0.5 + s * h / 3.0
    }

    /// Φ(Φ⁻¹(p)) = p over the central region and both tails, to Acklam's
    /// stated relative error (1.15e-9 in the quantile) propagated through
    /// the density; Simpson's own error at 20,000 panels is ~1e-18.
    #[test]
    fn normal_quantile_inverts_the_cdf() {
        for p in [
            1e-6,
            1e-3,
            0.02,
            0.02425,
            0.1,
            0.3,
            0.5,
            0.7,
            0.9,
            0.975,
            0.999,
            1.0 - 1e-6,
        ] {
            let x = normal_quantile(p);
            let density = (-0.5 * x * x).exp() / (2.0 * std::f64::consts::PI).sqrt();
            let tolerance = 1.2e-9 * x.abs().max(1e-3) * density + 1e-15;
            let err = (normal_cdf(x) - p).abs();
            assert!(
                err <= tolerance,
                "p = {p}: Φ(x) − p = {err:e} (tolerance {tolerance:e})"
            );
        }
    }

    /// Every n from 1 to 300 and one large n: each stratum exactly once.
    #[test]
    fn strata_are_a_permutation() {
        for n in (1..=300).chain([4099]) {
            let mut seen = vec![false; n as usize];
            for v in 0..n {
                let s = stratum(7, 3, v, n) as usize;
                assert!(!seen[s], "n = {n}: stratum {s} twice");
                seen[s] = true;
            }
        }
    }

    /// Different parameters and seeds give different permutations, and the
    /// identity is not one of them (the strata are shuffled).
    #[test]
    fn permutations_differ_by_key() {
        let n = 64;
        let perm = |seed, p| (0..n).map(|v| stratum(seed, p, v, n)).collect::<Vec<_>>();
        assert_ne!(perm(1, 0), perm(1, 1));
        assert_ne!(perm(1, 0), perm(2, 0));
        assert_ne!(perm(1, 0), (0..n).collect::<Vec<_>>());
    }

    /// The draws are uniform: mean ½ and variance 1/12 within 4 standard
    /// errors over 100,000 draws, all strictly inside (0, 1).
    #[test]
    fn unit_draws_are_uniform() {
        let n = 100_000;
        let xs: Vec<f64> = (0..n).map(|v| unit(42, v, 0)).collect();
        assert!(xs.iter().all(|&x| x > 0.0 && x < 1.0));
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        let se_mean = (1.0 / 12.0 / n as f64).sqrt();
        // Var of the sample variance of U(0,1): (1/80 − 1/144)/n.
        let se_var = ((1.0 / 80.0 - 1.0 / 144.0) / n as f64).sqrt();
        assert!((mean - 0.5).abs() < 4.0 * se_mean, "mean {mean}");
        assert!((var - 1.0 / 12.0).abs() < 4.0 * se_var, "variance {var}");
    }
}
