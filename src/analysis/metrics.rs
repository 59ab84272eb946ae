//! Scalar results of a response (docs/results.md, `summary.json` → `response`):
//! final and peak joint angles, and each tip's residual vibration after
//! the excitation window (peak |w|, RMS, dominant frequency).

use serde::Serialize;

use super::response::{Response, Sample};
use super::spectrum::dominant_frequency_hz;

/// Residual vibration of one tip over t > end of excitation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Residual {
    /// max |w_tip|, m.
    pub peak_m: f64,
    /// √(mean w_tip²), m.
    pub rms_m: f64,
    /// Largest spectral peak, Hz (`null` when the signal is constant or too short).
    pub dominant_hz: Option<f64>,
}

impl Residual {
    /// Metrics of samples `w` taken every `dt`.
    pub fn of(w: &[f64], dt: f64) -> Self {
        let peak_m = w.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let rms_m = if w.is_empty() {
            0.0
        } else {
            (w.iter().map(|v| v * v).sum::<f64>() / w.len() as f64).sqrt()
        };
        Self {
            peak_m,
            rms_m,
            dominant_hz: dominant_frequency_hz(w, dt),
        }
    }
}

/// The `response` block of the summary.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ResponseMetrics {
    /// θ_k at the end of the run, one per actuator.
    pub final_theta_rad: Vec<f64>,
    /// max_t |θ_k(t)| (signed: the value of largest magnitude), one per actuator.
    pub peak_theta_rad: Vec<f64>,
    /// One per tip, over t > `excitation_end_s`.
    pub residual: Vec<Residual>,
    pub excitation_end_s: f64,
}

impl ResponseMetrics {
    /// The metrics of a whole response in memory.
    pub fn of(r: &Response) -> Self {
        let dt = if r.time_s.len() > 1 {
            r.time_s[1] - r.time_s[0]
        } else {
            1.0
        };
        let mut m = MetricsRecorder::new(r.theta_rad.len(), r.excitation_end_s, dt);
        for s in r.samples() {
            m.push(s.view());
        }
        m.finish()
    }
}

/// The metrics accumulated step by step: O(1) memory per step before the
/// end of the excitation, one value per tip and step after it (the
/// residual window the spectrum needs).
#[derive(Debug, Clone)]
pub struct MetricsRecorder {
    final_theta_rad: Vec<f64>,
    peak_theta_rad: Vec<f64>,
    residual: Vec<Vec<f64>>,
    excitation_end_s: f64,
    dt: f64,
}

impl MetricsRecorder {
    /// For `links` actuators and tips, excitation ending at
    /// `excitation_end_s`, samples every `dt`.
    pub fn new(links: usize, excitation_end_s: f64, dt: f64) -> Self {
        Self {
            final_theta_rad: vec![0.0; links],
            peak_theta_rad: vec![0.0; links],
            residual: vec![Vec::new(); links],
            excitation_end_s,
            dt,
        }
    }

    pub fn push(&mut self, s: Sample<'_>) {
        for (k, &theta) in s.theta_rad.iter().enumerate() {
            self.final_theta_rad[k] = theta;
            if theta.abs() > self.peak_theta_rad[k].abs() {
                self.peak_theta_rad[k] = theta;
            }
        }
        // Samples after the window, with a margin for the roundoff of t = kΔt.
        if s.time_s > self.excitation_end_s + 1e-12 {
            for (k, &w) in s.tip_m.iter().enumerate() {
                self.residual[k].push(w);
            }
        }
    }

    pub fn finish(self) -> ResponseMetrics {
        ResponseMetrics {
            final_theta_rad: self.final_theta_rad,
            peak_theta_rad: self.peak_theta_rad,
            residual: self.residual.iter().map(|w| Residual::of(w, self.dt)).collect(),
            excitation_end_s: self.excitation_end_s,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    /// w = A sin(2π f t) over whole periods: peak A, RMS A/√2, frequency f.
    /// Sampled at 1e-4 s the sampled peak misses A by at most
    /// 1 − cos(π f Δt) ≈ 5e-6 relative; the RMS over 10 whole periods is exact
    /// to roundoff; the Hann-windowed peak is biased by the negative-frequency
    /// image's sidelobes (falling as 1/k³, k = 20 bins away): 1e-4 relative.
    #[test]
    fn residual_of_a_synthetic_sine() {
        let (a, f, dt) = (3e-3, 5.0, 1e-4);
        let w: Vec<f64> = (0..20_000).map(|i| a * (TAU * f * i as f64 * dt).sin()).collect();
        let r = Residual::of(&w, dt);
        assert!((r.peak_m - a).abs() < 1e-5 * a, "peak {}", r.peak_m);
        assert!((r.rms_m - a / 2f64.sqrt()).abs() < 1e-9 * a, "rms {}", r.rms_m);
        assert!(
            (r.dominant_hz.unwrap() - f).abs() < 1e-4 * f,
            "f {:?}",
            r.dominant_hz
        );
    }
}
