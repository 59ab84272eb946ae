//! The dominant frequency of a sampled signal: the peak of its
//! Hann-windowed discrete-time Fourier transform. A zero-padded radix-2 FFT
//! finds the peak bin; golden-section search on |X(f)|, evaluated directly,
//! then refines it between the neighbouring bins.

use std::f64::consts::TAU;

/// Zero-padding factor of the coarse FFT: bins 2× finer than 1/T.
const PADDING: usize = 2;
/// Golden-section iterations: shrink the two-bin bracket by 0.618⁴⁵ ≈ 4e-10.
const REFINE_ITERATIONS: usize = 45;

/// Frequency (Hz) of the largest spectral peak of `x` sampled every `dt`
/// (mean removed). `None` for fewer than 8 samples or a constant signal.
pub fn dominant_frequency_hz(x: &[f64], dt: f64) -> Option<f64> {
    let n = x.len();
    if n < 8 {
        return None;
    }
    let mean = x.iter().sum::<f64>() / n as f64;
    let windowed: Vec<f64> = x
        .iter()
        .enumerate()
        .map(|(i, v)| (v - mean) * (0.5 - 0.5 * (TAU * i as f64 / (n - 1) as f64).cos()))
        .collect();
    if windowed.iter().all(|v| v.abs() < f64::MIN_POSITIVE) {
        return None;
    }
    let size = (PADDING * n).next_power_of_two();
    let mut re = windowed.clone();
    re.resize(size, 0.0);
    let mut im = vec![0.0; size];
    fft(&mut re, &mut im);
    let bin = (1..size / 2)
        .max_by(|&a, &b| (re[a].hypot(im[a])).total_cmp(&re[b].hypot(im[b])))
        .unwrap_or(1);
    let df = 1.0 / (size as f64 * dt);
    // |X(f)| with e^{-iωnΔt} by repeated rotation (roundoff n·eps ≈ 1e-12
    // over 10⁴ samples) instead of a sine and cosine per sample.
    let magnitude = |f: f64| -> f64 {
        let (wr, wi) = ((TAU * f * dt).cos(), -(TAU * f * dt).sin());
        let (mut zr, mut zi) = (1.0, 0.0);
        let (mut sr, mut si) = (0.0, 0.0);
        for v in &windowed {
            sr += v * zr;
            si += v * zi;
            (zr, zi) = (zr * wr - zi * wi, zr * wi + zi * wr);
        }
        sr.hypot(si)
    };
    let (mut lo, mut hi) = ((bin as f64 - 1.0) * df, (bin as f64 + 1.0) * df);
    let g = (5f64.sqrt() - 1.0) / 2.0;
    let (mut a, mut b) = (hi - g * (hi - lo), lo + g * (hi - lo));
    let (mut fa, mut fb) = (magnitude(a), magnitude(b));
    for _ in 0..REFINE_ITERATIONS {
        if fa > fb {
            hi = b;
            b = a;
            fb = fa;
            a = hi - g * (hi - lo);
            fa = magnitude(a);
        } else {
            lo = a;
            a = b;
            fa = fb;
            b = lo + g * (hi - lo);
            fb = magnitude(b);
        }
    }
    Some(0.5 * (lo + hi))
}

/// In-place iterative radix-2 Cooley–Tukey FFT; `re.len()` a power of two.
fn fft(re: &mut [f64], im: &mut [f64]) {
    let n = re.len();
    let mut j = 0;
    for i in 1..n {
        let mut bit = n >> 1;
        while j & bit != 0 {
            j ^= bit;
            bit >>= 1;
        }
        j |= bit;
        if i < j {
            re.swap(i, j);
            im.swap(i, j);
        }
    }
    // Twiddles e^{-2πik/n} once; stage `len` uses every (n/len)-th.
    let twiddles: Vec<(f64, f64)> = (0..n / 2)
        .map(|k| {
            let a = -TAU * k as f64 / n as f64;
            (a.cos(), a.sin())
        })
        .collect();
    let mut len = 2;
    while len <= n {
        let stride = n / len;
        for start in (0..n).step_by(len) {
            for k in 0..len / 2 {
                let (wr, wi) = twiddles[k * stride];
                let (a, b) = (start + k, start + k + len / 2);
                let (xr, xi) = (re[b] * wr - im[b] * wi, re[b] * wi + im[b] * wr);
                re[b] = re[a] - xr;
                im[b] = im[a] - xi;
                re[a] += xr;
                im[a] += xi;
            }
        }
        len <<= 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A non-integer number of periods of a 7.3 Hz sine plus a weaker
    /// 19 Hz one: the Hann window's leakage bias at 14.6 periods is below
    /// 1e-4 relative (sidelobes fall as 1/f³).
    #[test]
    fn finds_the_dominant_frequency_between_bins() {
        let dt = 1e-3;
        let x: Vec<f64> = (0..2000)
            .map(|i| {
                let t = i as f64 * dt;
                0.3 + 2.0 * (TAU * 7.3 * t + 0.4).sin() + 0.5 * (TAU * 19.0 * t).sin()
            })
            .collect();
        let f = dominant_frequency_hz(&x, dt).unwrap();
        assert!((f - 7.3).abs() < 1e-4 * 7.3, "{f}");
    }

    #[test]
    fn constant_signal_has_no_dominant_frequency() {
        assert!(dominant_frequency_hz(&[1.0; 100], 0.01).is_none());
        assert!(dominant_frequency_hz(&[1.0; 3], 0.01).is_none());
    }
}
