//! The dominant frequency of a sampled signal: the peak of its
//! Hann-windowed discrete-time Fourier transform. A zero-padded real FFT
//! (`realfft`) finds the peak bin; Brent's method (Brent, *Algorithms for
//! Minimization without Derivatives*, 1973, ch. 5), on |X(f)| evaluated
//! directly, then refines it between the neighbouring bins.

use std::cell::RefCell;
use std::f64::consts::TAU;
use std::sync::Arc;

use realfft::num_complex::Complex;
use realfft::{RealFftPlanner, RealToComplex};

/// Zero-padding factor of the coarse FFT: bins 2× finer than 1/T.
const PADDING: usize = 2;
/// Brent's stopping width, relative to the bin spacing: 1e-6 of a bin.
/// |X| carries a relative roundoff of about 1e-12 (sums and rotations of
/// 10⁴ samples), and a smooth peak's location is fixed by its values only
/// to about the square root of that: a narrower stop chases rounding
/// (1e-10 took 26–34 evaluations on test signals, 1e-6 takes 8–9). The
/// Hann window's leakage bias, ~1e-4 relative, dominates anyway.
const REFINE_TOLERANCE: f64 = 1e-6;
/// Evaluations Brent's method may take; it needs about 10.
const REFINE_MAX_EVALUATIONS: usize = 100;

/// What a thread keeps between spectra: the FFT plans by size (planning a
/// long transform costs about as much as running it), the Hann window of
/// the latest length and the buffers. The tips of a run, and the variants
/// of a sweep, share their length; fresh buffers that large are fresh
/// pages, which the kernel clears on every call.
#[derive(Default)]
struct Workspace {
    planner: RealFftPlanner<f64>,
    /// A plan made on another thread ([`Prepared`]), by its size.
    adopted: Option<(usize, Arc<dyn RealToComplex<f64>>)>,
    /// The sizes this thread has plans for (in the planner or adopted).
    planned: Vec<usize>,
    hann: Vec<f64>,
    buffers: Buffers,
}

/// The spectrum's working memory.
#[derive(Default)]
struct Buffers {
    windowed: Vec<f64>,
    input: Vec<f64>,
    spectrum: Vec<Complex<f64>>,
    scratch: Vec<Complex<f64>>,
}

impl Buffers {
    /// Room for `n` samples transformed by `fft`, every page written once:
    /// the first touch of a fresh page is a fault that the kernel serves
    /// by clearing it, about 1 ms for the 0.8 MB of the seed run's tips.
    fn touched(n: usize, fft: &dyn RealToComplex<f64>) -> Self {
        fn written<T: Clone>(len: usize, value: T) -> Vec<T> {
            let mut v = Vec::with_capacity(len);
            v.resize(len, value);
            v
        }
        let mut windowed = written(n, 0.0);
        windowed.clear();
        Self {
            windowed,
            input: written(fft.len(), 0.0),
            spectrum: written(fft.len() / 2 + 1, Complex::default()),
            scratch: written(fft.get_scratch_len(), Complex::default()),
        }
    }
}

thread_local! {
    static WORKSPACE: RefCell<Workspace> = RefCell::new(Workspace::default());
}

/// What the spectrum of `n` samples needs before any sample is known, the
/// FFT plan, the Hann window and the buffers (about 1.5 ms for 2·10⁴
/// samples, more than the spectrum itself): made on any thread, e.g.
/// beside the integration whose samples it will take, then handed to the
/// thread that computes the spectra ([`Prepared::adopt`]).
pub struct Prepared {
    fft: Arc<dyn RealToComplex<f64>>,
    hann: Vec<f64>,
    buffers: Buffers,
}

impl Prepared {
    /// Whether this thread lacks the plan for spectra of `n` samples (a
    /// sweep's or a study's later runs on a thread reuse the first one's).
    pub fn wanted(n: usize) -> bool {
        WORKSPACE.with(|w| !w.borrow().planned.contains(&smooth_size(PADDING * n)))
    }

    pub fn new(n: usize) -> Self {
        let fft = RealFftPlanner::new().plan_fft_forward(smooth_size(PADDING * n));
        Self {
            buffers: Buffers::touched(n, fft.as_ref()),
            fft,
            hann: hann(n),
        }
    }

    /// Makes this thread's spectra of `n` samples use the plan, window and
    /// buffers.
    pub fn adopt(self) {
        WORKSPACE.with(|w| {
            let w = &mut *w.borrow_mut();
            w.planned.push(self.fft.len());
            w.adopted = Some((self.fft.len(), self.fft));
            w.hann = self.hann;
            w.buffers = self.buffers;
        });
    }
}

/// The symmetric Hann window of `n` samples.
fn hann(n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| 0.5 - 0.5 * (TAU * i as f64 / (n - 1) as f64).cos())
        .collect()
}

/// A signal whose largest excursion from its final level over the second
/// half of the window is below this fraction of its largest overall is a
/// transient that has died out: its spectrum is taken without a window.
/// A Hann window would weight it by its quiet middle and miss its
/// frequency (a residual decaying at ζ = 0.37 peaked at 0.5 periods per
/// window, a "trend"); with the whole decay in the window, the untapered
/// transform has no leakage to taper away.
const DECAYED: f64 = 0.01;

/// Frequency (Hz) of the largest spectral peak of `x` sampled every `dt`.
/// A persisting signal is Hann-windowed about its mean; one that has died
/// out (its excursion over the second half below 1 % of its largest) is
/// taken whole about its final level (the mean of its last quarter), so
/// that a free decay e^{−ζωt} sin(ω_d t) peaks at ω√(1 − 2ζ²), the peak
/// of its Fourier transform. `None` for fewer than 8 samples, a constant
/// signal, or a peak below one period per window (a trend, not an
/// oscillation).
pub fn dominant_frequency_hz(x: &[f64], dt: f64) -> Option<f64> {
    let n = x.len();
    if n < 8 {
        return None;
    }
    WORKSPACE.with(|w| {
        let w = &mut *w.borrow_mut();
        let b = &mut w.buffers;
        b.windowed.clear();
        let level = x[3 * n / 4..].iter().sum::<f64>() / (n - 3 * n / 4) as f64;
        let excursion = |x: &[f64]| x.iter().fold(0.0f64, |m, v| m.max((v - level).abs()));
        if excursion(&x[n / 2..]) < DECAYED * excursion(x) {
            b.windowed.extend(x.iter().map(|v| v - level));
        } else {
            let mean = x.iter().sum::<f64>() / n as f64;
            if w.hann.len() != n {
                w.hann = hann(n);
            }
            b.windowed
                .extend(x.iter().zip(&w.hann).map(|(v, h)| (v - mean) * h));
        }
        if b.windowed.iter().all(|v| v.abs() < f64::MIN_POSITIVE) {
            return None;
        }
        let size = smooth_size(PADDING * n);
        let fft = match &w.adopted {
            Some((len, fft)) if *len == size => fft.clone(),
            _ => w.planner.plan_fft_forward(size),
        };
        if !w.planned.contains(&size) {
            w.planned.push(size);
        }
        let b = &mut w.buffers;
        b.input.clear();
        b.input.extend_from_slice(&b.windowed);
        b.input.resize(size, 0.0);
        b.spectrum.resize(size / 2 + 1, Complex::default());
        b.scratch.resize(fft.get_scratch_len(), Complex::default());
        fft.process_with_scratch(&mut b.input, &mut b.spectrum, &mut b.scratch)
            .ok()?;
        let spectrum = &b.spectrum;
        let bin = (1..spectrum.len() - 1)
            .max_by(|&a, &b| spectrum[a].norm_sqr().total_cmp(&spectrum[b].norm_sqr()))?;
        let df = 1.0 / (size as f64 * dt);
        let minus_magnitude = |f: f64| -dtft_magnitude(&b.windowed, TAU * f * dt);
        let (lo, hi) = ((bin as f64 - 1.0) * df, (bin as f64 + 1.0) * df);
        let f = brent_minimum(minus_magnitude, lo, hi, REFINE_TOLERANCE * df);
        // A peak below one period per window is a trend (a slow creep after a
        // move), not a vibration the window can measure.
        (f * n as f64 * dt >= 1.0).then_some(f)
    })
}

/// The least 2^a 3^b 5^c ≥ `n`: a length the FFT factors into small
/// radices (within 25 % of `n`, where the next power of two may be 2×).
fn smooth_size(n: usize) -> usize {
    let mut best = n.next_power_of_two();
    let mut p5 = 1;
    while p5 < best {
        let mut p35 = p5;
        while p35 < best {
            let mut p = p35;
            while p < n {
                p *= 2;
            }
            best = best.min(p);
            p35 *= 3;
        }
        p5 *= 5;
    }
    best
}

/// |Σ x_i e^{-i·angle·i}|, with e^{-i·angle·i} by repeated rotation instead
/// of a sine and cosine per sample: four interleaved rotations (sample i on
/// chain i mod 4, each turned by e^{-4i·angle}) keep the processor's
/// pipelines full, and each chain takes n/4 turns (roundoff ≈ n/4·eps, about
/// 1e-12 over 10⁴ samples).
fn dtft_magnitude(x: &[f64], angle: f64) -> f64 {
    const CHAINS: usize = 4;
    let mut zr: [f64; CHAINS] = std::array::from_fn(|j| (angle * j as f64).cos());
    let mut zi: [f64; CHAINS] = std::array::from_fn(|j| -(angle * j as f64).sin());
    let (wr, wi) = ((CHAINS as f64 * angle).cos(), -(CHAINS as f64 * angle).sin());
    let (mut sr, mut si) = ([0.0; CHAINS], [0.0; CHAINS]);
    let chunks = x.chunks_exact(CHAINS);
    let tail = chunks.remainder();
    for chunk in chunks {
        for j in 0..CHAINS {
            sr[j] += chunk[j] * zr[j];
            si[j] += chunk[j] * zi[j];
            (zr[j], zi[j]) = (zr[j] * wr - zi[j] * wi, zr[j] * wi + zi[j] * wr);
        }
    }
    for (j, v) in tail.iter().enumerate() {
        sr[j] += v * zr[j];
        si[j] += v * zi[j];
    }
    sr.iter().sum::<f64>().hypot(si.iter().sum::<f64>())
}

/// Whether two abscissae are the same point (Brent's bookkeeping, exact).
fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits()
}

/// The minimum of `f` on [a, b] by Brent's method: golden-section steps
/// where parabolic interpolation through the best three points is not
/// trustworthy, parabolic steps where it is; stops when the bracket is
/// narrower than about 4·`tol`.
fn brent_minimum(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64, tol: f64) -> f64 {
    let golden = 0.5 * (3.0 - 5f64.sqrt());
    let mut x = a + golden * (b - a);
    let (mut w, mut v) = (x, x);
    let mut fx = f(x);
    let (mut fw, mut fv) = (fx, fx);
    let (mut d, mut e) = (0.0f64, 0.0f64);
    for _ in 0..REFINE_MAX_EVALUATIONS {
        let m = 0.5 * (a + b);
        let tol1 = tol + 1e-15 * x.abs();
        let tol2 = 2.0 * tol1;
        if (x - m).abs() <= tol2 - 0.5 * (b - a) {
            break;
        }
        let mut golden_step = true;
        if e.abs() > tol1 {
            // Parabola through (v, fv), (w, fw), (x, fx).
            let r = (x - w) * (fx - fv);
            let mut q = (x - v) * (fx - fw);
            let mut p = (x - v) * q - (x - w) * r;
            q = 2.0 * (q - r);
            if q > 0.0 {
                p = -p;
            }
            q = q.abs();
            if p.abs() < (0.5 * q * e).abs() && p > q * (a - x) && p < q * (b - x) {
                e = d;
                d = p / q;
                let u = x + d;
                if u - a < tol2 || b - u < tol2 {
                    d = if x < m { tol1 } else { -tol1 };
                }
                golden_step = false;
            }
        }
        if golden_step {
            e = if x < m { b - x } else { a - x };
            d = golden * e;
        }
        let u = if d.abs() >= tol1 {
            x + d
        } else {
            x + tol1.copysign(d)
        };
        let fu = f(u);
        if fu <= fx {
            if u < x {
                b = x
            } else {
                a = x
            }
            (v, fv, w, fw, x, fx) = (w, fw, x, fx, u, fu);
        } else {
            if u < x {
                a = u
            } else {
                b = u
            }
            if fu <= fw || same(w, x) {
                (v, fv, w, fw) = (w, fw, u, fu);
            } else if fu <= fv || same(v, x) || same(v, w) {
                (v, fv) = (u, fu);
            }
        }
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A plan and window made on another thread and adopted give the
    /// spectrum's frequency bit for bit.
    #[test]
    fn a_prepared_spectrum_gives_the_same_frequency() {
        let dt = 1e-3;
        let x: Vec<f64> = (0..3001).map(|i| (TAU * 7.3 * i as f64 * dt).sin()).collect();
        let expected = std::thread::spawn(move || dominant_frequency_hz(&x, dt))
            .join()
            .unwrap();
        let x: Vec<f64> = (0..3001).map(|i| (TAU * 7.3 * i as f64 * dt).sin()).collect();
        let prepared = std::thread::spawn(|| Prepared::new(3001)).join().unwrap();
        let found = std::thread::spawn(move || {
            prepared.adopt();
            let adopted = WORKSPACE.with(|w| w.borrow().adopted.as_ref().map(|(len, _)| *len));
            (dominant_frequency_hz(&x, dt), adopted)
        })
        .join()
        .unwrap();
        assert_eq!(found.0.map(f64::to_bits), expected.map(f64::to_bits));
        assert_eq!(found.1, Some(smooth_size(PADDING * 3001)));
        // A thread that has taken a spectrum of that length needs no plan.
        let wanted = std::thread::spawn(move || {
            let before = Prepared::wanted(3001);
            let x: Vec<f64> = (0..3001).map(|i| (TAU * 7.3 * i as f64 * dt).sin()).collect();
            let _ = dominant_frequency_hz(&x, dt);
            (before, Prepared::wanted(3001), Prepared::wanted(4001))
        })
        .join()
        .unwrap();
        assert_eq!(wanted, (true, false, true));
    }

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

    /// A free decay that dies out in the window (ζ = 0.3, 5 Hz, 2.5 s:
    /// 1e-5 of its peak is left in the second half), about an offset: the
    /// peak of its Fourier transform, ω√(1 − 2ζ²), to the O((ωΔt)²)
    /// error of the sampled sum, 1e-6 at ωΔt = 0.003 (measured 2e-7). The
    /// Hann window put it 5 % high. A persisting sine keeps the window
    /// (the test above).
    #[test]
    fn a_free_decay_peaks_at_its_resonance() {
        let (dt, f, zeta) = (1e-4, 5.0, 0.3);
        let (sigma, omega_d) = (zeta * TAU * f, TAU * f * (1.0 - zeta * zeta).sqrt());
        let x: Vec<f64> = (0..25_000)
            .map(|i| {
                let t = i as f64 * dt;
                2e-3 + (-sigma * t).exp() * (omega_d * t).sin()
            })
            .collect();
        let peak = f * (1.0 - 2.0 * zeta * zeta).sqrt();
        let found = dominant_frequency_hz(&x, dt).unwrap();
        assert!((found - peak).abs() < 1e-6 * peak, "{found} vs {peak}");
    }

    /// Brent's method finds the minimum of a smooth function to what
    /// double precision can tell apart near a minimum (√eps ≈ 1.5e-8
    /// relative to the curvature scale), and of a non-parabolic one.
    /// The rotated sum against a sine and cosine per sample, at lengths
    /// that leave every remainder of the four chains.
    #[test]
    fn dtft_magnitude_matches_the_direct_sum() {
        for n in [8, 9, 10, 11, 1001] {
            let x: Vec<f64> = (0..n).map(|i| ((i * i) % 17) as f64 - 8.0).collect();
            for angle in [0.0, 0.013, 0.7, 2.9] {
                let (re, im) = x.iter().enumerate().fold((0.0, 0.0), |(re, im), (i, v)| {
                    let p = angle * i as f64;
                    (re + v * p.cos(), im - v * p.sin())
                });
                let direct = f64::hypot(re, im);
                let scale: f64 = x.iter().map(|v| v.abs()).sum();
                // Roundoff of n/4 rotations, relative to Σ|x|.
                assert!(
                    (dtft_magnitude(&x, angle) - direct).abs() <= 1e-13 * scale,
                    "n = {n}, angle = {angle}"
                );
            }
        }
    }

    #[test]
    fn brent_finds_minima() {
        let x = brent_minimum(|x| (x - 0.3).powi(2) + 1.0, 0.0, 1.0, 1e-12);
        assert!((x - 0.3).abs() < 3e-8, "{x}");
        let x = brent_minimum(|x: f64| (x - 2.0).abs().sqrt() - x.cos() * 1e-3, 1.0, 4.0, 1e-12);
        assert!((x - 2.0).abs() < 1e-6, "{x}");
    }

    /// A decaying creep without oscillation (the residual of a servo move
    /// on a stiff arm) has no dominant frequency; one period in the
    /// window is the least that counts.
    #[test]
    fn a_trend_has_no_dominant_frequency() {
        let dt = 1e-3;
        let creep: Vec<f64> = (0..3000).map(|i| (-(i as f64) * dt / 0.7).exp()).collect();
        assert_eq!(dominant_frequency_hz(&creep, dt), None);
        let slow: Vec<f64> = (0..3000).map(|i| (TAU * 0.5 * i as f64 * dt).sin()).collect();
        // 1.5 periods: reported, with the Hann window's leakage bias at so
        // few periods (11 %, measured).
        let f = dominant_frequency_hz(&slow, dt).unwrap();
        assert!((f - 0.5).abs() < 0.15 * 0.5, "{f}");
    }

    #[test]
    fn constant_signal_has_no_dominant_frequency() {
        assert!(dominant_frequency_hz(&[1.0; 100], 0.01).is_none());
        assert!(dominant_frequency_hz(&[1.0; 3], 0.01).is_none());
    }
}
