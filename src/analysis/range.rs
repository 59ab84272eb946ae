//! Where the models stop describing a run (docs/model.md, "Range of the
//! linear model"): the linear model is built about its pose with small
//! rotations, and without the centrifugal stiffening of a spinning link;
//! both models keep moderate deflections in each link's frame. A run that
//! leaves that range gets a warning, not an error: its numbers are the
//! model's, exactly, but no longer the arm's.

use super::metrics::ResponseMetrics;
use super::weight::WeightStiffness;
use crate::number::plain;

/// Largest joint rotation (k ≥ 2) from the pose the linear model is
/// trusted for: the mass matrix's coupling terms between links vary as
/// cos θ_k, 3 % off at 0.25 rad.
pub const JOINT_RANGE_RAD: f64 = 0.25;

/// Southwell's coefficient of the fundamental mode of a cantilever
/// spinning about its root: ω² ≈ ω₀² + S Ω² (S = 1.193, Southwell & Gough
/// 1921), so f rises by about ½ S Ω²/ω₀².
pub const SOUTHWELL_FUNDAMENTAL: f64 = 1.193;

/// Relative rise of f₁ from centrifugal stiffening above which a run is
/// out of range.
pub const STIFFENING_RANGE: f64 = 0.01;

/// The warnings for a run of the linear model with these metrics and
/// fundamental frequency (Hz), one sentence each.
pub fn linear_range_warnings(metrics: &ResponseMetrics, fundamental_hz: Option<f64>) -> Vec<String> {
    let mut warnings = Vec::new();
    for (k, &theta) in metrics.peak_theta_rad.iter().enumerate().skip(1) {
        if theta.abs() > JOINT_RANGE_RAD {
            warnings.push(format!(
                "θ{} moves {} rad from the pose the linear model is built about (its range: ±{JOINT_RANGE_RAD} rad at the joints): \
                 the coupling terms of its mass matrix (∝ cos θ_k) are off by {} % there; \
                 [simulation] model = \"nonlinear\" follows large motion",
                k + 1,
                plain(theta, 3),
                plain(100.0 * (1.0 - theta.cos()), 2)
            ));
        }
    }
    if let (Some(&rate), Some(f1)) = (metrics.peak_rate_rad_s.first(), fundamental_hz) {
        let omega1 = std::f64::consts::TAU * f1;
        let rise = 0.5 * SOUTHWELL_FUNDAMENTAL * (rate / omega1).powi(2);
        if rise > STIFFENING_RANGE {
            warnings.push(format!(
                "the hub turns at up to {} rad/s: centrifugal stiffening, which the linear model leaves out, \
                 would raise the fundamental frequency by about {} %; [simulation] model = \"nonlinear\" includes it",
                plain(rate.abs(), 4),
                plain(100.0 * rise, 2)
            ));
        }
    }
    warnings
}

/// Relative change of f₁ by the weight's stiffness above which the linear
/// model (its gravity a constant load) is out of range.
pub const WEIGHT_RANGE: f64 = 0.01;

/// The warnings for the weight's stiffness ([`super::weight_stiffness`]):
/// a pose that is no stable equilibrium, or a fundamental frequency that
/// it changes by more than [`WEIGHT_RANGE`].
pub fn weight_warnings(w: WeightStiffness) -> Vec<String> {
    let leaves_out = "the weight's moment changes as the arm turns and bends, which the linear model leaves out \
                      (its gravity is a constant load at the pose)";
    if w.with_weight <= 0.0 {
        return vec![format!(
            "under gravity the pose is no stable equilibrium: {leaves_out}, and with that stiffness the lowest mode's \
             ω² is {} rad²/s², below zero: the arm falls or buckles away from the pose; stiffer servos or links, or another pose",
            plain(w.with_weight, 4)
        )];
    }
    let change = (w.with_weight / w.without).sqrt() - 1.0;
    if change.abs() <= WEIGHT_RANGE {
        return vec![];
    }
    vec![format!(
        "{leaves_out}: it changes the fundamental frequency by {} % (to {} Hz); \
         [simulation] model = \"nonlinear\" includes it",
        plain(100.0 * change, 3),
        plain(w.with_weight.sqrt() / std::f64::consts::TAU, 5)
    )]
}

/// Largest period elongation of average-acceleration Newmark accepted
/// at a tip's dominant residual frequency: ΔT/T ≈ (ωΔt)²/12 (Hughes,
/// *The Finite Element Method*, §9.3), 1 % at 18 steps per period.
pub const PERIOD_ERROR_RANGE: f64 = 0.01;

/// Warnings for tips whose dominant residual vibration the time step
/// `dt` under-resolves (its frequency then means little).
pub fn resolution_warnings(metrics: &ResponseMetrics, dt: f64) -> Vec<String> {
    metrics
        .residual
        .iter()
        .enumerate()
        .filter_map(|(k, r)| {
            let f = r.dominant_hz?;
            let wdt = std::f64::consts::TAU * f * dt;
            let error = wdt * wdt / 12.0;
            (error > PERIOD_ERROR_RANGE).then(|| {
                format!(
                    "tip {}'s residual vibration at {} Hz has {} steps per period: Newmark stretches its period by about {} %; \
                     reduce time_step_s",
                    k + 1,
                    plain(f, 6),
                    plain(1.0 / (f * dt), 3),
                    plain(100.0 * error, 2)
                )
            })
        })
        .collect()
}

/// Largest tip deflection, relative to its link's length, for which the
/// models' kinematics in each link's frame (curvature w″, slopes w′ as
/// rotations, no axial strain; the linear model's and the nonlinear
/// one's alike) stay within about 1 % (w′² ~ 1e-2).
pub const DEFLECTION_RANGE: f64 = 0.05;

/// The warnings for tip deflections `tips_m` (one per link: a run's peaks,
/// or the static equilibrium's) past [`DEFLECTION_RANGE`] of their link's
/// length.
pub fn deflection_warnings(tips_m: &[f64], lengths_m: &[f64]) -> Vec<String> {
    tips_m
        .iter()
        .zip(lengths_m)
        .enumerate()
        .filter(|(_, (w, l))| w.abs() > DEFLECTION_RANGE * **l)
        .map(|(k, (w, l))| {
            format!(
                "tip {} deflects by {} % of its link's length ({} m): beyond the moderate deflections \
                 the model keeps in each link's frame (±{:.0} %), its numbers lose accuracy",
                k + 1,
                plain(100.0 * w.abs() / l, 2),
                plain(*w, 4),
                100.0 * DEFLECTION_RANGE
            )
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn metrics(peak_theta_rad: Vec<f64>, peak_rate_rad_s: Vec<f64>) -> ResponseMetrics {
        ResponseMetrics {
            final_theta_rad: vec![0.0; peak_theta_rad.len()],
            peak_theta_rad,
            peak_rate_rad_s,
            peak_tip_m: vec![],
            residual: vec![],
            excitation_end_s: 0.0,
            tracking_error_rad: vec![],
            peak_stress: vec![],
        }
    }

    /// The hub angle itself is free (a rigid rotation of the whole arm);
    /// a joint past 0.25 rad is named with the size of the error.
    #[test]
    fn joint_angles_past_the_range_warn() {
        assert!(linear_range_warnings(&metrics(vec![3.0, 0.2], vec![0.0, 0.0]), Some(5.0)).is_empty());
        let w = linear_range_warnings(&metrics(vec![0.1, -0.86], vec![0.0, 0.0]), Some(5.0));
        assert_eq!(w.len(), 1);
        assert!(w[0].starts_with("θ2 moves -0.860 rad from the pose"), "{}", w[0]);
        // 1 − cos 0.86 = 0.347.
        assert!(w[0].contains("off by 35 %"), "{}", w[0]);
    }

    /// (ωΔt)²/12 at the threshold: 18.1 steps per period.
    #[test]
    fn under_resolved_vibration_warns() {
        let mut m = metrics(vec![0.0], vec![0.0]);
        let residual = |f: f64| crate::analysis::Residual {
            peak_m: Some(1e-3),
            rms_m: Some(1e-4),
            dominant_hz: Some(f),
            settling_time_s: None,
            settled: false,
        };
        let dt = 1e-3;
        let limit = (12.0 * PERIOD_ERROR_RANGE).sqrt() / (std::f64::consts::TAU * dt);
        m.residual = vec![residual(0.99 * limit), residual(1.01 * limit)];
        let w = resolution_warnings(&m, dt);
        assert_eq!(w.len(), 1);
        assert!(w[0].starts_with("tip 2's residual vibration"), "{}", w[0]);
        assert!(w[0].contains("18.0 steps per period"), "{}", w[0]);
    }

    /// ½ S (Ω/ω₁)² at the threshold: Ω = ω₁ √(2 · 0.01 / S).
    #[test]
    fn a_fast_hub_warns_of_centrifugal_stiffening() {
        let f1 = 4.0;
        let threshold = std::f64::consts::TAU * f1 * (2.0 * STIFFENING_RANGE / SOUTHWELL_FUNDAMENTAL).sqrt();
        let quiet = linear_range_warnings(&metrics(vec![0.0], vec![0.99 * threshold]), Some(f1));
        assert!(quiet.is_empty());
        let w = linear_range_warnings(&metrics(vec![0.0], vec![-1.01 * threshold]), Some(f1));
        assert_eq!(w.len(), 1);
        assert!(w[0].contains("about 1.0 %"), "{}", w[0]);
    }

    /// A tip past 5 % of its link's length is named with its share.
    #[test]
    fn deflections_past_five_percent_are_named() {
        let w = deflection_warnings(&[0.049, -0.06], &[1.0, 1.0]);
        assert_eq!(w.len(), 1, "{w:?}");
        assert!(w[0].starts_with("tip 2 deflects by 6.0 %"), "{w:?}");
    }
}
