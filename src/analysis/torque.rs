//! Joint torque profiles (docs/problem-file.md, `[[torques]]`). Each acts on one actuator over an
//! excitation window [0, T_e] and is zero after it. The rest-to-rest shapes
//! (sine, bang-bang, triangular, trapezoidal) have zero net impulse.
//!
//! At a jump (the middle and end of a bang-bang window, the ends of a
//! table that does not start or end at zero) τ takes the mean of its
//! one-sided limits; at t = 0, where every run starts, it takes the limit
//! from the right. The trapezoidal impulse that Newmark's average
//! acceleration rule applies over a step is then exact for every profile
//! here whose jumps and kinks fall on step times, so a zero-impulse
//! profile leaves exactly zero momentum behind.

use std::f64::consts::TAU;

use crate::number::Num;

/// Largest |τ| a profile may reach, N·m (docs/problem-file.md).
pub const MAX_TORQUE_NM: f64 = 1e12;

/// One actuator's torque τ(t) in N·m.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(tag = "profile", rename_all = "kebab-case")]
pub enum TorqueProfile {
    None,
    /// τ_m sin(2π t / T_e).
    Sine {
        amplitude_nm: f64,
        duration_s: f64,
    },
    /// +τ_m on the first half of the window, −τ_m on the second.
    BangBang {
        amplitude_nm: f64,
        duration_s: f64,
    },
    /// A triangle up to +τ_m and back on the first half, its negative mirror on the second.
    Triangular {
        amplitude_nm: f64,
        duration_s: f64,
    },
    /// Like triangular with flat tops; each ramp takes `ramp_fraction` of a half.
    Trapezoidal {
        amplitude_nm: f64,
        duration_s: f64,
        ramp_fraction: f64,
    },
    /// Linear between (times, values), zero outside; times strictly increasing.
    Table {
        times_s: Vec<f64>,
        values_nm: Vec<f64>,
    },
}

/// The latest sin(2π t / T_e) of a sine profile, as (t, T_e, value).
#[derive(Debug, Clone, Copy, Default)]
pub struct SineAt(Option<(f64, f64, f64)>);

impl TorqueProfile {
    /// The profile name as written in problem files.
    pub fn name(&self) -> &'static str {
        match self {
            Self::None => "none",
            Self::Sine { .. } => "sine",
            Self::BangBang { .. } => "bang-bang",
            Self::Triangular { .. } => "triangular",
            Self::Trapezoidal { .. } => "trapezoidal",
            Self::Table { .. } => "table",
        }
    }

    /// Why this profile cannot drive a run, if it cannot: the ranges of
    /// docs/problem-file.md's `[[torques]]`, which a problem file is checked
    /// against key by key before this (profiles built in code are checked
    /// here).
    pub fn invalid(&self) -> Option<String> {
        let torque = |name: &str, v: f64| {
            (v.is_nan() || v.abs() > MAX_TORQUE_NM).then(|| {
                format!(
                    "{name} must be in [-{MAX_TORQUE_NM:e}, {MAX_TORQUE_NM:e}], got {}",
                    Num(v)
                )
            })
        };
        let window =
            |d: f64| (!(d.is_finite() && d > 0.0)).then(|| format!("duration_s must be > 0, got {}", Num(d)));
        match *self {
            Self::None => None,
            Self::Sine {
                amplitude_nm,
                duration_s,
            }
            | Self::BangBang {
                amplitude_nm,
                duration_s,
            }
            | Self::Triangular {
                amplitude_nm,
                duration_s,
            } => torque("amplitude_nm", amplitude_nm).or_else(|| window(duration_s)),
            Self::Trapezoidal {
                amplitude_nm,
                duration_s,
                ramp_fraction,
            } => torque("amplitude_nm", amplitude_nm)
                .or_else(|| window(duration_s))
                .or_else(|| {
                    (!(ramp_fraction > 0.0 && ramp_fraction <= 0.5))
                        .then(|| format!("ramp_fraction must be in (0, 0.5], got {}", Num(ramp_fraction)))
                }),
            Self::Table {
                ref times_s,
                ref values_nm,
            } => {
                if times_s.len() < 2 || times_s.len() != values_nm.len() {
                    return Some(format!(
                        "a table needs as many values_nm as times_s (at least 2), got {} and {}",
                        values_nm.len(),
                        times_s.len()
                    ));
                }
                let increasing = times_s[0] >= 0.0
                    && times_s.windows(2).all(|w| w[1] > w[0])
                    && times_s.iter().all(|t| t.is_finite());
                if !increasing {
                    return Some("times_s must be ≥ 0, finite and strictly increasing".into());
                }
                values_nm.iter().find_map(|&v| torque("values_nm", v))
            }
        }
    }

    /// τ(t) in N·m.
    pub fn torque_nm(&self, t: f64) -> f64 {
        self.torque_sharing_nm(t, &mut SineAt::default())
    }

    /// τ(t) in N·m, taking sin(2π t / T_e) from `sine` when it holds that
    /// of the same T_e (profiles of one run share t), else keeping this
    /// one's there: the same value as [`Self::torque_nm`], bit for bit.
    pub fn torque_sharing_nm(&self, t: f64, sine: &mut SineAt) -> f64 {
        match *self {
            Self::None => 0.0,
            Self::Sine {
                amplitude_nm,
                duration_s,
            } => {
                if !(0.0..=duration_s).contains(&t) {
                    return 0.0;
                }
                let value = match sine.0 {
                    Some((at, d, value))
                        if at.to_bits() == t.to_bits() && d.to_bits() == duration_s.to_bits() =>
                    {
                        value
                    }
                    _ => {
                        let value = (TAU * t / duration_s).sin();
                        sine.0 = Some((t, duration_s, value));
                        value
                    }
                };
                amplitude_nm * value
            }
            Self::BangBang {
                amplitude_nm,
                duration_s,
            } => halves(t, duration_s, amplitude_nm, |_| 1.0),
            Self::Triangular {
                amplitude_nm,
                duration_s,
            } => halves(t, duration_s, amplitude_nm, |u| 1.0 - (2.0 * u - 1.0).abs()),
            Self::Trapezoidal {
                amplitude_nm,
                duration_s,
                ramp_fraction,
            } => halves(t, duration_s, amplitude_nm, |u| {
                (u / ramp_fraction).min((1.0 - u) / ramp_fraction).min(1.0)
            }),
            Self::Table {
                ref times_s,
                ref values_nm,
            } => table(times_s, values_nm, t),
        }
    }

    /// End of the excitation window T_e (0 for `none`).
    pub fn end_s(&self) -> f64 {
        match self {
            Self::None => 0.0,
            Self::Sine { duration_s, .. }
            | Self::BangBang { duration_s, .. }
            | Self::Triangular { duration_s, .. }
            | Self::Trapezoidal { duration_s, .. } => *duration_s,
            Self::Table { times_s, .. } => *times_s.last().unwrap_or(&0.0),
        }
    }

    /// The largest |τ| the profile reaches.
    pub fn peak_nm(&self) -> f64 {
        match self {
            Self::None => 0.0,
            Self::Sine { amplitude_nm, .. }
            | Self::BangBang { amplitude_nm, .. }
            | Self::Triangular { amplitude_nm, .. }
            | Self::Trapezoidal { amplitude_nm, .. } => amplitude_nm.abs(),
            Self::Table { values_nm, .. } => values_nm.iter().fold(0.0, |m, v| m.max(v.abs())),
        }
    }
}

/// `amplitude · shape(u)` on the first half, its negative on the second,
/// u ∈ [0, 1] the position within the half; zero outside [0, T_e].
fn halves(t: f64, duration_s: f64, amplitude_nm: f64, shape: impl Fn(f64) -> f64) -> f64 {
    let half = duration_s / 2.0;
    let near = |a: f64| (t - a).abs() <= JUMP_WIDTH * duration_s;
    let (start, end) = (amplitude_nm * shape(0.0), amplitude_nm * shape(1.0));
    if near(0.0) {
        start
    } else if near(half) {
        0.5 * (end - start)
    } else if near(duration_s) {
        -0.5 * end
    } else if !(0.0..=duration_s).contains(&t) {
        0.0
    } else if t < half {
        amplitude_nm * shape(t / half)
    } else {
        -amplitude_nm * shape((t - half) / half)
    }
}

/// Times this close to a jump (relative to the window) count as at it:
/// step times n·Δt carry roundoff of order 1e-16 · n.
pub(super) const JUMP_WIDTH: f64 = 1e-9;

fn table(times_s: &[f64], values_nm: &[f64], t: f64) -> f64 {
    let (Some(&first), Some(&last)) = (times_s.first(), times_s.last()) else {
        return 0.0;
    };
    let near = |a: f64| (t - a).abs() <= JUMP_WIDTH * (last - first);
    if near(first) {
        return if first <= 0.0 {
            values_nm[0]
        } else {
            0.5 * values_nm[0]
        };
    }
    if near(last) {
        return 0.5 * values_nm[values_nm.len() - 1];
    }
    if t < first || t > last {
        return 0.0;
    }
    let i = times_s.partition_point(|&ti| ti <= t).clamp(1, times_s.len() - 1);
    let (t0, t1) = (times_s[i - 1], times_s[i]);
    let (v0, v1) = (values_nm[i - 1], values_nm[i]);
    if t1 > t0 {
        v0 + (v1 - v0) * (t - t0) / (t1 - t0)
    } else {
        v1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Profiles sharing one sine memo, as the actuators of a run do: each
    /// gives the bits of its own evaluation, at any t, whether its
    /// duration matches the memo's or not.
    #[test]
    fn shared_sines_are_the_profiles_own() {
        let sine = |amplitude_nm, duration_s| TorqueProfile::Sine {
            amplitude_nm,
            duration_s,
        };
        let profiles = [
            sine(0.2, 2.0),
            sine(0.04, 2.0),
            sine(0.3, 1.5),
            sine(-0.1, 2.0),
            TorqueProfile::None,
        ];
        for i in 0..5000 {
            let t = i as f64 * 5e-4 - 0.1;
            let mut memo = SineAt::default();
            for p in &profiles {
                assert_eq!(
                    p.torque_sharing_nm(t, &mut memo).to_bits(),
                    p.torque_nm(t).to_bits(),
                    "t = {t}"
                );
            }
        }
        let mut memo = SineAt::default();
        let _ = profiles[0].torque_sharing_nm(0.5, &mut memo);
        // A memo from another instant is not taken.
        assert_eq!(
            profiles[1].torque_sharing_nm(0.7, &mut memo).to_bits(),
            profiles[1].torque_nm(0.7).to_bits()
        );
    }

    /// ∫τ dt by the composite midpoint rule on 2·10⁵ intervals: exact for
    /// the piecewise-linear shapes (kinks and jumps fall on interval ends),
    /// O(Δt²) ≈ 1e-11 for the sine.
    fn impulse(p: &TorqueProfile, t_end: f64) -> f64 {
        let n = 200_000;
        let dt = t_end / n as f64;
        (0..n).map(|i| dt * p.torque_nm((i as f64 + 0.5) * dt)).sum()
    }

    fn rest_to_rest() -> Vec<TorqueProfile> {
        let (a, d) = (0.3, 2.0);
        vec![
            TorqueProfile::Sine {
                amplitude_nm: a,
                duration_s: d,
            },
            TorqueProfile::BangBang {
                amplitude_nm: a,
                duration_s: d,
            },
            TorqueProfile::Triangular {
                amplitude_nm: a,
                duration_s: d,
            },
            TorqueProfile::Trapezoidal {
                amplitude_nm: a,
                duration_s: d,
                ramp_fraction: 0.25,
            },
        ]
    }

    #[test]
    fn rest_to_rest_profiles_have_zero_net_impulse_and_their_amplitude() {
        for p in rest_to_rest() {
            assert!(
                impulse(&p, 2.0).abs() < 1e-9,
                "{}: {}",
                p.name(),
                impulse(&p, 2.0)
            );
            let peak = (0..=20_000)
                .map(|i| p.torque_nm(i as f64 * 1e-4).abs())
                .fold(0.0, f64::max);
            assert!((peak - 0.3).abs() < 1e-6, "{}: peak {peak}", p.name());
            assert!(p.torque_nm(2.5).abs() < 1e-300 && p.torque_nm(-0.1).abs() < 1e-300);
        }
    }

    /// Shapes at known points: quarter window, half of the first ramp.
    #[test]
    fn profiles_take_their_shape() {
        let [sine, bang, tri, trap] = rest_to_rest().try_into().unwrap();
        let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
        assert!(close(sine.torque_nm(0.5), 0.3) && close(sine.torque_nm(1.5), -0.3));
        assert!(close(bang.torque_nm(0.2), 0.3) && close(bang.torque_nm(1.2), -0.3));
        assert!(
            close(tri.torque_nm(0.25), 0.15)
                && close(tri.torque_nm(0.5), 0.3)
                && close(tri.torque_nm(1.5), -0.3)
        );
        // Ramp fraction 0.25 of a 1-s half: up by 0.25 s, flat to 0.75 s.
        assert!(
            close(trap.torque_nm(0.125), 0.15)
                && close(trap.torque_nm(0.5), 0.3)
                && close(trap.torque_nm(0.875), 0.15)
        );
        assert!(close(trap.torque_nm(1.5), -0.3));
        // First-half impulses: τ_m T_e/2, τ_m T_e/4, τ_m T_e/2 · (1 − r);
        // 2·10⁵ rounded additions leave 1e-10.
        let near = |a: f64, b: f64| (a - b).abs() < 1e-10;
        assert!(near(impulse(&bang, 1.0), 0.3));
        assert!(near(impulse(&tri, 1.0), 0.15));
        assert!(near(impulse(&trap, 1.0), 0.3 * 0.75));
    }

    #[test]
    fn table_interpolates_linearly_and_is_zero_outside() {
        let p = TorqueProfile::Table {
            times_s: vec![0.0, 1.0, 3.0],
            values_nm: vec![0.0, 2.0, -2.0],
        };
        let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
        assert!(
            close(p.torque_nm(0.5), 1.0) && close(p.torque_nm(2.0), 0.0) && close(p.torque_nm(2.9), -1.8)
        );
        // The jump back to zero at the last time takes the mean of its limits.
        assert!(close(p.torque_nm(3.0), -1.0));
        assert!(close(p.torque_nm(3.01), 0.0) && close(p.torque_nm(-0.01), 0.0));
        assert!(close(p.end_s(), 3.0) && close(p.peak_nm(), 2.0));
    }
}
