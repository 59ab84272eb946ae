//! Settings of a transient simulation (docs/problem-file.md, `[simulation]`).

use crate::number::Num;

/// Most steps of a simulation.
pub const MAX_STEPS: f64 = 1e8;

/// Newmark's parameters (Newmark 1959). The default is the average
/// acceleration (trapezoidal) rule: unconditionally stable, second order,
/// no numerical damping, and it conserves energy of undamped linear systems.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Newmark {
    /// β: weight of the end-of-step acceleration in the displacement update. Default 1/4.
    pub beta: f64,
    /// γ: weight of the end-of-step acceleration in the velocity update. Default 1/2.
    pub gamma: f64,
}

impl Default for Newmark {
    fn default() -> Self {
        Self {
            beta: 0.25,
            gamma: 0.5,
        }
    }
}

impl Newmark {
    /// Unconditional stability for linear systems: 2β ≥ γ ≥ ½ (Hughes §9.1).
    pub fn is_unconditionally_stable(&self) -> bool {
        self.gamma >= 0.5 && 2.0 * self.beta >= self.gamma
    }
}

/// Rayleigh damping C = α M + β K. Default 0: the seed neglects damping.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct Rayleigh {
    /// α in 1/s: mass-proportional part.
    pub alpha: f64,
    /// β in s: stiffness-proportional part.
    pub beta: f64,
}

impl Rayleigh {
    /// Modal damping ratio ζ = α / (2ω) + β ω / 2 of a mode at ω (rad/s).
    pub fn damping_ratio(&self, omega_rad_s: f64) -> f64 {
        self.alpha / (2.0 * omega_rad_s) + self.beta * omega_rad_s / 2.0
    }
}

/// Which equations a run integrates (docs/model.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Equations {
    /// M q̈ + C q̇ + K q = F, linearized about the pose (the seed's model).
    #[default]
    Linear,
    /// Large rotations with centrifugal stiffening, Newton–Newmark.
    Nonlinear,
}

/// A transient run over [0, end_time_s] with a fixed step.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Simulation {
    /// `[simulation] model`: linear (default) or nonlinear.
    pub model: Equations,
    /// End time in s. Default 4 s (the seed's run).
    pub end_time_s: f64,
    /// Time step Δt in s. Default 1e-3 s.
    pub time_step_s: f64,
    pub newmark: Newmark,
    pub rayleigh: Rayleigh,
}

impl Default for Simulation {
    fn default() -> Self {
        Self {
            model: Equations::Linear,
            end_time_s: 4.0,
            time_step_s: 1.0e-3,
            newmark: Newmark::default(),
            rayleigh: Rayleigh::default(),
        }
    }
}

impl Simulation {
    /// Why these settings cannot run, if they cannot: the ranges of
    /// docs/problem-file.md's `[simulation]`, which a problem file is
    /// checked against key by key before this (settings built in code are
    /// checked here).
    pub fn invalid(&self) -> Option<String> {
        let (end, dt) = (self.end_time_s, self.time_step_s);
        let Newmark { beta, gamma } = self.newmark;
        let Rayleigh { alpha, beta: r_beta } = self.rayleigh;
        if !(end.is_finite() && end > 0.0) {
            Some(format!("end_time_s must be > 0, got {}", Num(end)))
        } else if !(dt > 0.0 && dt <= end) {
            Some(format!(
                "time_step_s must be in (0, end_time_s = {}], got {}",
                Num(end),
                Num(dt)
            ))
        } else if end / dt > MAX_STEPS {
            Some(format!(
                "end_time_s / time_step_s gives {:.3e} steps; at most {MAX_STEPS:e} allowed",
                end / dt
            ))
        } else if !((0.5..=1.0).contains(&gamma)
            && (0.0..=1.0).contains(&beta)
            && self.newmark.is_unconditionally_stable())
        {
            Some(format!(
                "newmark must have γ in [0.5, 1], β in [0, 1] and 2β ≥ γ (unconditional stability), got β = {}, γ = {}",
                Num(beta),
                Num(gamma)
            ))
        } else if !(alpha.is_finite() && alpha >= 0.0 && r_beta.is_finite() && r_beta >= 0.0) {
            Some(format!(
                "rayleigh must have finite α, β ≥ 0, got α = {}, β = {}",
                Num(alpha),
                Num(r_beta)
            ))
        } else {
            None
        }
    }

    /// Number of steps: ⌈end / Δt⌉ (the last step may end just past end_time_s
    /// by less than roundoff of the division).
    pub fn steps(&self) -> usize {
        (self.end_time_s / self.time_step_s - 1e-9).ceil().max(1.0) as usize
    }
}
