//! How each actuator holds its joint (docs/problem-file.md, `[[drives]]`):
//! free (the seed's pin, moved by open-loop torque only), servo (PD on the
//! actuator's own coordinate θ_k) or locked (a brake: θ_k fixed).
//!
//! A servo's proportional gain is a torsional spring k_p on θ_k, so it
//! enters K (and the strain energy: ½ k_p θ_k²) and leaves no rigid mode;
//! its derivative gain is a damper k_d on θ_k, a diagonal term of C that is
//! not proportional to M or K. A locked coordinate is removed from q, like
//! θ₁ of a clamped hub.

/// One actuator's drive.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Drive {
    /// A free pin: only the applied torque acts.
    #[default]
    Free,
    /// PD control on θ_k: τ = k_p (θ_ref − θ) + k_d (θ̇_ref − θ̇) + …
    Servo {
        /// k_p > 0, N·m/rad.
        stiffness_nm_rad: f64,
        /// k_d ≥ 0, N·m·s/rad.
        damping_nms_rad: f64,
    },
    /// θ_k fixed at its pose value.
    Locked,
}

impl Drive {
    /// k_p, or 0 for a drive without stiffness.
    pub fn stiffness_nm_rad(&self) -> f64 {
        match self {
            Self::Servo { stiffness_nm_rad, .. } => *stiffness_nm_rad,
            _ => 0.0,
        }
    }

    /// k_d, or 0.
    pub fn damping_nms_rad(&self) -> f64 {
        match self {
            Self::Servo { damping_nms_rad, .. } => *damping_nms_rad,
            _ => 0.0,
        }
    }

    /// The name used in problem files.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Free => "free",
            Self::Servo { .. } => "servo",
            Self::Locked => "locked",
        }
    }
}
