//! Scalar results of a response (docs/results.md, `summary.json` → `response`):
//! final and peak joint angles, and each tip's residual vibration after
//! the excitation window (peak |w|, RMS, dominant frequency).

use serde::Serialize;

use super::response::{Response, Sample};
use super::spectrum::dominant_frequency_hz;
use super::stress::StressMax;
use crate::model::StressPoint;

/// Residual vibration of one tip over t > end of excitation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Residual {
    /// max |w_tip|, m; `null` when the run ends before the excitation does
    /// (no residual window), as are all of these.
    pub peak_m: Option<f64>,
    /// √(mean w_tip²), m.
    pub rms_m: Option<f64>,
    /// Largest spectral peak, Hz (`null` when the signal is constant or
    /// too short, or roundoff: see [`RESIDUAL_NOISE`]).
    pub dominant_hz: Option<f64>,
    /// Time after the end of the excitation at which |w| enters the
    /// settle band for the last time (0 if it never leaves it); `null`
    /// when it is outside at the end of the run.
    pub settling_time_s: Option<f64>,
    pub settled: bool,
}

/// A residual vibration no larger than this fraction of the run's largest
/// tip deflection is the integration's roundoff, not a motion: it has no
/// dominant frequency. An arm held at its equilibrium under gravity leaves
/// 1e-10 of its sag (the linear model, a constant offset of its static
/// solve from the integrator's equilibrium; the nonlinear one 3e-13), whose
/// spectrum peaks anywhere up to the Nyquist frequency. The smallest
/// residual vibration of the shipped problems is 3.5e-3 of its run's peak.
pub const RESIDUAL_NOISE: f64 = 1e-8;

impl Residual {
    /// Metrics of samples `w` taken every `dt`; none of an empty window
    /// (not settled: nothing was seen after the excitation). A window
    /// within ±`noise_m` has no dominant frequency.
    pub fn of(w: &[f64], dt: f64, noise_m: f64) -> Self {
        if w.is_empty() {
            return Self {
                peak_m: None,
                rms_m: None,
                dominant_hz: None,
                settling_time_s: None,
                settled: false,
            };
        }
        let peak_m = w.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let rms_m = (w.iter().map(|v| v * v).sum::<f64>() / w.len() as f64).sqrt();
        Self {
            peak_m: Some(peak_m),
            rms_m: Some(rms_m),
            dominant_hz: if peak_m > noise_m {
                dominant_frequency_hz(w, dt)
            } else {
                None
            },
            settling_time_s: Some(0.0),
            settled: true,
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
    /// max_t |θ̇_k(t)| (signed), from backward differences of the samples
    /// (first-order in Δt), one per actuator.
    pub peak_rate_rad_s: Vec<f64>,
    /// max_t |w_k(L_k, t)| over the whole run (signed), one per tip.
    pub peak_tip_m: Vec<f64>,
    /// One per tip, over t > `excitation_end_s`.
    pub residual: Vec<Residual>,
    pub excitation_end_s: f64,
    /// Per actuator with a move: the largest |θ_ref − θ| and its final value.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub tracking_error_rad: Vec<Option<TrackingError>>,
    /// Per link: the largest outer-fibre bending stress over the run.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub peak_stress: Vec<StressPeak>,
}

/// The largest |σ| of one link over a run: where and when.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StressPeak {
    /// 1-based.
    pub link: usize,
    /// σ = M c / I at the outer fibre, signed (positive: the +w side is in
    /// compression), Pa.
    pub stress_pa: f64,
    pub x_m: f64,
    pub time_s: f64,
    /// yield strength / |σ|, where `yield_strength_pa` is given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub safety_factor: Option<f64>,
}

/// How well a servo followed its move.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TrackingError {
    pub max_rad: f64,
    pub final_rad: f64,
}

/// The band |w| ≤ settle_band_m that counts as settled (`[metrics]`).
pub const DEFAULT_SETTLE_BAND_M: f64 = 1e-4;

/// Settling of one tip, step by step.
#[derive(Debug, Clone, Copy, Default)]
struct Settling {
    outside: bool,
    entered_s: Option<f64>,
}

impl ResponseMetrics {
    /// The metrics of a whole response in memory.
    pub fn of(r: &Response) -> Self {
        let dt = if r.time_s.len() > 1 {
            r.time_s[1] - r.time_s[0]
        } else {
            1.0
        };
        let mut m = MetricsRecorder::new(
            r.theta_rad.len(),
            r.excitation_end_s,
            dt,
            DEFAULT_SETTLE_BAND_M,
            &[],
        );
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
    peak_rate_rad_s: Vec<f64>,
    peak_tip_m: Vec<f64>,
    /// Samples pushed so far.
    count: usize,
    residual: Vec<Vec<f64>>,
    excitation_end_s: f64,
    dt: f64,
    band_m: f64,
    settling: Vec<Settling>,
    /// Per actuator: whether it has a move, and its tracking error so far.
    tracking: Vec<Option<TrackingError>>,
    /// The tips' deflections the residual vibration is measured about
    /// (the static equilibrium under gravity; zeros without).
    equilibrium_m: Vec<f64>,
    /// Where the samples' stress maxima are, each link's yield strength,
    /// and per link the latest sample's maximum.
    stress_points: Vec<StressPoint>,
    yield_pa: Vec<Option<f64>>,
    peak_stress: Vec<Option<StressMax>>,
}

impl MetricsRecorder {
    /// For `links` actuators and tips, excitation ending at
    /// `excitation_end_s`, samples every `dt`, settling within ±`band_m`;
    /// `tracked[k]` when actuator k follows a move.
    pub fn new(links: usize, excitation_end_s: f64, dt: f64, band_m: f64, tracked: &[bool]) -> Self {
        Self {
            final_theta_rad: vec![0.0; links],
            peak_theta_rad: vec![0.0; links],
            peak_rate_rad_s: vec![0.0; links],
            peak_tip_m: vec![0.0; links],
            count: 0,
            residual: vec![Vec::new(); links],
            excitation_end_s,
            dt,
            band_m,
            settling: vec![Settling::default(); links],
            tracking: (0..links)
                .map(|k| {
                    tracked.get(k).copied().unwrap_or(false).then_some(TrackingError {
                        max_rad: 0.0,
                        final_rad: 0.0,
                    })
                })
                .collect(),
            equilibrium_m: vec![0.0; links],
            stress_points: Vec::new(),
            yield_pa: Vec::new(),
            peak_stress: Vec::new(),
        }
    }

    /// Also records each link's peak bending stress, from samples whose
    /// `peak_stress` are at `points` ([`crate::model::stress_rows`]);
    /// `yield_pa` per link gives the safety factors.
    pub fn with_stress(mut self, points: Vec<StressPoint>, yield_pa: Vec<Option<f64>>) -> Self {
        self.peak_stress = vec![None; yield_pa.len()];
        self.stress_points = points;
        self.yield_pa = yield_pa;
        self
    }

    /// Measures the residual vibration and settling about these tip
    /// deflections (one per tip) instead of about zero.
    pub fn about(mut self, equilibrium_m: Vec<f64>) -> Self {
        self.set_equilibrium(equilibrium_m);
        self
    }

    /// See [`Self::about`]; before the first sample.
    pub fn set_equilibrium(&mut self, equilibrium_m: Vec<f64>) {
        self.equilibrium_m = equilibrium_m;
    }

    pub fn push(&mut self, s: Sample<'_>) {
        for (k, &theta) in s.theta_rad.iter().enumerate() {
            if self.count > 0 {
                let rate = (theta - self.final_theta_rad[k]) / self.dt;
                if rate.abs() > self.peak_rate_rad_s[k].abs() {
                    self.peak_rate_rad_s[k] = rate;
                }
            }
            self.final_theta_rad[k] = theta;
            if theta.abs() > self.peak_theta_rad[k].abs() {
                self.peak_theta_rad[k] = theta;
            }
        }
        for (k, tr) in self.tracking.iter_mut().enumerate() {
            if let Some(tr) = tr {
                let e = s.theta_ref_rad[k] - s.theta_rad[k];
                tr.final_rad = e;
                if e.abs() > tr.max_rad.abs() {
                    tr.max_rad = e;
                }
            }
        }
        for (peak, &tip) in self.peak_tip_m.iter_mut().zip(s.tip_m) {
            if tip.abs() > peak.abs() {
                *peak = tip;
            }
        }
        if s.peak_stress.len() == self.peak_stress.len() {
            self.peak_stress.copy_from_slice(s.peak_stress);
        }
        self.count += 1;
        if self.after_window(s.time_s) {
            for (k, &tip) in s.tip_m.iter().enumerate() {
                let w = tip - self.equilibrium_m[k];
                self.residual[k].push(w);
                let st = &mut self.settling[k];
                if w.abs() > self.band_m {
                    st.outside = true;
                } else if st.outside {
                    st.outside = false;
                    st.entered_s = Some(s.time_s);
                }
            }
        }
    }

    /// Whether a sample at `t` is after the excitation window (with a
    /// margin for the roundoff of t = kΔt): one of the residual's.
    fn after_window(&self, t: f64) -> bool {
        t > self.excitation_end_s + 1e-12
    }

    /// How many samples of a run of `steps` steps (t = kΔt, k = 0…steps)
    /// are after the window: each tip's residual, whose spectrum is taken.
    pub fn residual_samples(&self, steps: usize) -> usize {
        let at = |k: usize| k as f64 * self.dt;
        let mut first = ((self.excitation_end_s / self.dt).max(0.0) as usize).min(steps + 1);
        while first > 0 && self.after_window(at(first - 1)) {
            first -= 1;
        }
        while first <= steps && !self.after_window(at(first)) {
            first += 1;
        }
        steps + 1 - first
    }

    /// Makes room for `samples` residual samples per tip (see
    /// [`Self::residual_samples`]): the window is then not copied as it grows.
    pub fn reserve_residual(&mut self, samples: usize) {
        for r in &mut self.residual {
            r.reserve_exact(samples);
        }
    }

    pub fn finish(self) -> ResponseMetrics {
        let noise_m = RESIDUAL_NOISE * self.peak_tip_m.iter().fold(0.0f64, |m, w| m.max(w.abs()));
        ResponseMetrics {
            final_theta_rad: self.final_theta_rad,
            peak_theta_rad: self.peak_theta_rad,
            peak_rate_rad_s: self.peak_rate_rad_s,
            peak_tip_m: self.peak_tip_m,
            residual: self
                .residual
                .iter()
                .zip(&self.settling)
                .map(|(w, st)| {
                    let r = Residual::of(w, self.dt, noise_m);
                    if w.is_empty() {
                        return r;
                    }
                    Residual {
                        settling_time_s: if st.outside {
                            None
                        } else {
                            Some(st.entered_s.map_or(0.0, |t| t - self.excitation_end_s))
                        },
                        settled: !st.outside,
                        ..r
                    }
                })
                .collect(),
            excitation_end_s: self.excitation_end_s,
            peak_stress: self
                .peak_stress
                .iter()
                .enumerate()
                .filter_map(|(k, p)| {
                    p.map(|p| StressPeak {
                        link: k + 1,
                        stress_pa: p.stress_pa,
                        x_m: self.stress_points[p.point].x_m,
                        time_s: p.time_s,
                        safety_factor: self.yield_pa[k].map(|y| y / p.stress_pa.abs()),
                    })
                })
                .collect(),
            tracking_error_rad: if self.tracking.iter().any(Option::is_some) {
                self.tracking
            } else {
                vec![]
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    /// A run that ends before its excitation has no residual window: no
    /// metric, and not settled (it reported a peak of 0 m, settled at once).
    #[test]
    fn an_empty_residual_window_has_no_metrics() {
        let r = Residual::of(&[], 1e-3, 0.0);
        assert_eq!(
            (r.peak_m, r.rms_m, r.dominant_hz, r.settling_time_s),
            (None, None, None, None)
        );
        assert!(!r.settled);
    }

    /// w = A sin(2π f t) over whole periods: peak A, RMS A/√2, frequency f.
    /// Sampled at 1e-4 s the sampled peak misses A by at most
    /// 1 − cos(π f Δt) ≈ 5e-6 relative; the RMS over 10 whole periods is exact
    /// to roundoff; the Hann-windowed peak is biased by the negative-frequency
    /// image's sidelobes (falling as 1/k³, k = 20 bins away): 1e-4 relative.
    #[test]
    fn residual_of_a_synthetic_sine() {
        let (a, f, dt) = (3e-3, 5.0, 1e-4);
        let w: Vec<f64> = (0..20_000).map(|i| a * (TAU * f * i as f64 * dt).sin()).collect();
        let r = Residual::of(&w, dt, 0.0);
        let (peak, rms) = (r.peak_m.unwrap(), r.rms_m.unwrap());
        assert!((peak - a).abs() < 1e-5 * a, "peak {peak}");
        assert!((rms - a / 2f64.sqrt()).abs() < 1e-9 * a, "rms {rms}");
        assert!(
            (r.dominant_hz.unwrap() - f).abs() < 1e-4 * f,
            "f {:?}",
            r.dominant_hz
        );
        // Within the noise floor the window has a peak and an RMS, no frequency.
        let quiet = Residual::of(&w, dt, 1.0001 * a);
        assert_eq!(
            (quiet.peak_m, quiet.rms_m, quiet.dominant_hz),
            (r.peak_m, r.rms_m, None)
        );
        assert_eq!(Residual::of(&w, dt, 0.999 * a).dominant_hz, r.dominant_hz);
    }
}

#[cfg(test)]
mod settling_tests {
    use super::*;

    /// The predicted residual length is the number of samples the
    /// recorder keeps, for windows ending before, on, between and after
    /// the steps, and for steps whose times carry roundoff (Δt = 0.1).
    #[test]
    fn residual_samples_are_those_kept() {
        for (end, dt, steps) in [
            (0.0, 1e-4, 1000),
            (0.05, 1e-4, 1000),
            (0.3, 0.1, 10),
            (0.7, 0.1, 10),
            (0.25, 0.1, 10),
            (2.0, 0.1, 10),
            (1.0, 0.1, 10),
        ] {
            let mut m = MetricsRecorder::new(1, end, dt, 1e-4, &[]);
            let predicted = m.residual_samples(steps);
            for i in 0..=steps {
                m.push(Sample {
                    step: i,
                    time_s: i as f64 * dt,
                    theta_rad: &[0.0],
                    tip_m: &[1.0],
                    y_tip_m: 0.0,
                    x_tip_m: None,
                    tau_nm: &[0.0],
                    theta_ref_rad: &[0.0],
                    peak_stress: &[],
                });
            }
            assert_eq!(
                predicted,
                m.residual[0].len(),
                "end {end}, dt {dt}, {steps} steps"
            );
        }
    }

    /// θ = A sin(ωt): the peak rate Aω, from backward differences whose
    /// error is at most ½Aω²Δt (the second derivative's bound) plus the
    /// sampling of the maximum, Aω(1 − cos(ωΔt/2)).
    #[test]
    fn peak_rate_of_a_sine() {
        let (a, omega, dt) = (0.3, 7.0, 1e-3);
        let mut m = MetricsRecorder::new(2, 10.0, dt, 1e-4, &[]);
        for i in 0..=2000 {
            let t = i as f64 * dt;
            m.push(Sample {
                step: i,
                time_s: t,
                theta_rad: &[a * (omega * t).sin(), -2.0 * a * (omega * t).sin()],
                tip_m: &[0.0, 0.0],
                y_tip_m: 0.0,
                x_tip_m: None,
                tau_nm: &[0.0, 0.0],
                theta_ref_rad: &[0.0, 0.0],
                peak_stress: &[],
            });
        }
        let rates = m.finish().peak_rate_rad_s;
        let bound = 0.5 * a * omega * omega * dt + a * omega * (1.0 - (omega * dt / 2.0).cos());
        assert!((rates[0].abs() - a * omega).abs() <= bound, "{}", rates[0]);
        assert!(
            (rates[1].abs() - 2.0 * a * omega).abs() <= 2.0 * bound,
            "{}",
            rates[1]
        );
    }

    /// A decaying oscillation w = A e^{−σt} cos(ωt) after t_e = 1 s: the
    /// envelope crosses the band at t = ln(A/band)/σ; the last sample with
    /// |w| > band lies within one period of it, and the settling time is
    /// the next sample's time less t_e.
    #[test]
    fn settling_time_of_a_decaying_oscillation() {
        let (a, sigma, omega, band, dt) = (1e-2, 2.0, 60.0, 1e-4, 1e-4);
        let mut m = MetricsRecorder::new(1, 1.0, dt, band, &[]);
        let mut last_out = 0.0;
        for i in 0..=40_000 {
            let t = i as f64 * dt;
            let w = if t <= 1.0 {
                a
            } else {
                a * (-sigma * (t - 1.0)).exp() * (omega * (t - 1.0)).cos()
            };
            if t > 1.0 + 1e-12 && w.abs() > band {
                last_out = t;
            }
            m.push(Sample {
                step: i,
                time_s: t,
                theta_rad: &[0.0],
                tip_m: &[w],
                y_tip_m: 0.0,
                x_tip_m: None,
                tau_nm: &[0.0],
                theta_ref_rad: &[0.0],
                peak_stress: &[],
            });
        }
        let r = &m.finish().residual[0];
        let settling = r.settling_time_s.unwrap();
        assert!(r.settled);
        assert!(
            (settling - (last_out + dt - 1.0)).abs() < 1e-9,
            "{settling} vs {}",
            last_out + dt - 1.0
        );
        let envelope = (a / band).ln() / sigma;
        assert!(settling <= envelope + 1e-9 && settling > envelope - std::f64::consts::TAU / omega);
    }

    /// Outside the band at the end: not settled; never outside: 0.
    #[test]
    fn unsettled_and_always_settled() {
        for (w_end, settled) in [(1e-3, false), (1e-6, true)] {
            let mut m = MetricsRecorder::new(1, 0.5, 0.1, 1e-4, &[]);
            for i in 0..=10 {
                let t = i as f64 * 0.1;
                m.push(Sample {
                    step: i,
                    time_s: t,
                    theta_rad: &[0.0],
                    tip_m: &[if t > 0.5 { w_end } else { 1.0 }],
                    y_tip_m: 0.0,
                    x_tip_m: None,
                    tau_nm: &[0.0],
                    theta_ref_rad: &[0.0],
                    peak_stress: &[],
                });
            }
            let r = &m.finish().residual[0];
            assert_eq!(r.settled, settled);
            assert_eq!(r.settling_time_s, settled.then_some(0.0));
        }
    }
}
