//! Reference moves of a servo (docs/problem-file.md, `[[drives]] move`):
//! rest to rest by `angle_rad` over `duration_s` from `start_s`, holding
//! before and after. With s = (t − t₀)/T ∈ [0, 1] and A the angle:
//! - cycloidal: θ = A (s − sin 2πs / 2π) — zero velocity and acceleration
//!   at both ends;
//! - quintic: θ = A (10s³ − 15s⁴ + 6s⁵) — zero velocity and acceleration
//!   at both ends, continuous jerk inside;
//! - trapezoidal (velocity): constant acceleration for a fraction r of T,
//!   cruise, constant deceleration for r T; v_max = A / (T (1 − r)).

use std::f64::consts::TAU;

use super::torque::JUMP_WIDTH;
use crate::number::Num;

/// Largest |angle| of a move, rad (docs/problem-file.md).
pub const MAX_ANGLE_RAD: f64 = 100.0;

/// The velocity profile of a move.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(tag = "shape", rename_all = "kebab-case")]
pub enum MoveShape {
    Cycloidal,
    Quintic,
    Trapezoidal {
        /// Share of the duration spent accelerating (and again decelerating), (0, 0.5].
        ramp_fraction: f64,
    },
}

/// A rest-to-rest reference motion of one actuator, relative to its pose.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Move {
    pub angle_rad: f64,
    pub duration_s: f64,
    pub start_s: f64,
    #[serde(flatten)]
    pub shape: MoveShape,
}

impl Move {
    /// Why this move cannot be commanded, if it cannot: the ranges of
    /// docs/problem-file.md's `move`, which a problem file is checked
    /// against key by key before this (moves built in code are checked here).
    pub fn invalid(&self) -> Option<String> {
        let ramp_ok = match self.shape {
            MoveShape::Trapezoidal { ramp_fraction } => ramp_fraction > 0.0 && ramp_fraction <= 0.5,
            _ => true,
        };
        if self.angle_rad.is_nan() || self.angle_rad.abs() > MAX_ANGLE_RAD {
            Some(format!(
                "angle_rad must be in [-{MAX_ANGLE_RAD}, {MAX_ANGLE_RAD}], got {}",
                Num(self.angle_rad)
            ))
        } else if !(self.duration_s.is_finite() && self.duration_s > 0.0) {
            Some(format!("duration_s must be > 0, got {}", Num(self.duration_s)))
        } else if !(self.start_s.is_finite() && self.start_s >= 0.0) {
            Some(format!("start_s must be ≥ 0, got {}", Num(self.start_s)))
        } else if !ramp_ok {
            Some("ramp_fraction must be in (0, 0.5]".into())
        } else {
            None
        }
    }

    /// When the move has arrived.
    pub fn end_s(&self) -> f64 {
        self.start_s + self.duration_s
    }

    /// (θ_ref, θ̇_ref, θ̈_ref) at time t.
    pub fn at(&self, t: f64) -> (f64, f64, f64) {
        let (a, big_t) = (self.angle_rad, self.duration_s);
        let s = (t - self.start_s) / big_t;
        match self.shape {
            MoveShape::Trapezoidal { ramp_fraction: r } => {
                let (p, dp, ddp) = trapezoidal(s, r, self.start_s > 0.0);
                (a * p, a * dp / big_t, a * ddp / (big_t * big_t))
            }
            _ if s <= 0.0 => (0.0, 0.0, 0.0),
            _ if s >= 1.0 => (a, 0.0, 0.0),
            MoveShape::Cycloidal => (
                a * (s - (TAU * s).sin() / TAU),
                a / big_t * (1.0 - (TAU * s).cos()),
                a / (big_t * big_t) * TAU * (TAU * s).sin(),
            ),
            MoveShape::Quintic => (
                a * s * s * s * (10.0 - 15.0 * s + 6.0 * s * s),
                a / big_t * 30.0 * s * s * (1.0 - s) * (1.0 - s),
                a / (big_t * big_t) * 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s),
            ),
        }
    }
}

/// A trapezoidal move in units of s ∈ [0, 1] (peak velocity 1/(1 − r),
/// acceleration ±1/(r(1 − r)) on the ramps): position, velocity,
/// acceleration. Where the acceleration jumps (s = 0, r, 1 − r, 1) it takes
/// the mean of its one-sided limits, as the torque profiles' jumps do
/// (docs/problem-file.md), so that the impulse of the rigid feed-forward
/// that Newmark's rule applies is exact whichever side of the corner the
/// roundoff of t = nΔt falls; at the run's start (a move from t = 0,
/// `later` false) the limit from the right.
fn trapezoidal(s: f64, r: f64, later: bool) -> (f64, f64, f64) {
    let v = 1.0 / (1.0 - r);
    let acc = v / r;
    let side = |u: f64| {
        if u <= 0.0 || u >= 1.0 {
            0.0
        } else if u < r {
            acc
        } else if u <= 1.0 - r {
            0.0
        } else {
            -acc
        }
    };
    let corners = [0.0, r, 1.0 - r, 1.0];
    let ddp = match corners.iter().position(|c| (s - c).abs() <= JUMP_WIDTH) {
        Some(0) if !later => acc,
        Some(i) => 0.5 * (side(corners[i] - 2.0 * JUMP_WIDTH) + side(corners[i] + 2.0 * JUMP_WIDTH)),
        None => side(s),
    };
    let s = s.clamp(0.0, 1.0);
    let (p, dp) = if s < r {
        (0.5 * acc * s * s, acc * s)
    } else if s <= 1.0 - r {
        (0.5 * v * r + v * (s - r), v)
    } else {
        let u = 1.0 - s;
        (1.0 - 0.5 * acc * u * u, acc * u)
    };
    (p, dp, ddp)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A trapezoidal move's acceleration jumps by ±a at its four corners
    /// (a = A / (T² r (1 − r))): there it is the mean of its sides, for a
    /// time on the corner or a few ulps either side (so roundoff in n·Δt
    /// cannot pick a side); a move from t = 0 starts with the full a. With
    /// r = 0.5 the middle corners meet: +a to −a, mean 0.
    #[test]
    fn a_trapezoidal_moves_corners_take_the_mean_of_their_sides() {
        for (r, start) in [(0.25, 0.2), (0.5, 0.2), (0.25, 0.0)] {
            let m = Move {
                angle_rad: 0.7,
                duration_s: 1.3,
                start_s: start,
                shape: MoveShape::Trapezoidal { ramp_fraction: r },
            };
            let a = 0.7 / (1.3 * 1.3 * r * (1.0 - r));
            let middle = if r < 0.5 { 0.5 * a } else { 0.0 };
            let corners = [
                (start, if start > 0.0 { 0.5 * a } else { a }),
                (start + r * 1.3, middle),
                (start + (1.0 - r) * 1.3, -middle),
                (start + 1.3, -0.5 * a),
            ];
            for (t, expected) in corners {
                let side = 1e-6;
                let (left, right) = (m.at(t - side).2, m.at(t + side).2);
                if t > 0.0 {
                    assert!(
                        (expected - 0.5 * (left + right)).abs() < 1e-12 * a,
                        "r = {r}, t = {t}"
                    );
                }
                for t in [t, t * (1.0 + 4.0 * f64::EPSILON), t * (1.0 - 4.0 * f64::EPSILON)] {
                    assert!(
                        (m.at(t).2 - expected).abs() < 1e-12 * a,
                        "r = {r}, t = {t}: {:?}",
                        m.at(t)
                    );
                }
            }
        }
    }

    /// Each shape: θ(end) = A, zero velocity at both ends, and θ̇, θ̈ the
    /// derivatives of θ (central differences, truncation ~1e-10).
    #[test]
    fn moves_are_rest_to_rest_and_consistent() {
        for shape in [
            MoveShape::Cycloidal,
            MoveShape::Quintic,
            MoveShape::Trapezoidal { ramp_fraction: 0.25 },
        ] {
            let m = Move {
                angle_rad: 0.7,
                duration_s: 1.3,
                start_s: 0.2,
                shape,
            };
            let before = m.at(0.1);
            assert!(
                (m.at(1.5).0 - 0.7).abs() < 1e-15
                    && before.0.abs() + before.1.abs() + before.2.abs() < 1e-300
            );
            assert!(
                m.at(0.2).1.abs() < 1e-15 && m.at(1.5).1.abs() < 1e-15,
                "{shape:?}"
            );
            let h = 1e-6;
            for i in 1..60 {
                let t = 0.2 + 1.3 * (i as f64 + 0.37) / 60.0;
                let (p0, v0, a0) = m.at(t);
                let (pm, vm, _) = m.at(t - h);
                let (pp, vp, _) = m.at(t + h);
                assert!(
                    (v0 - (pp - pm) / (2.0 * h)).abs() < 1e-7,
                    "{shape:?} velocity at {t}"
                );
                assert!(
                    (a0 - (vp - vm) / (2.0 * h)).abs() < 1e-5,
                    "{shape:?} acceleration at {t}"
                );
                assert!(p0 > -1e-15 && p0 < 0.7 + 1e-15);
            }
        }
    }
}
