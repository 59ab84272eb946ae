//! Stage one of reading a problem file: serde structs that mirror the TOML
//! schema of SPEC §3 one to one. Every value that later gets a range check
//! carries its source span; nothing here is validated beyond its TOML type.

use serde::Deserialize;
use toml::Spanned;

/// A whole problem file as written.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawProblem {
    pub name: Option<Spanned<String>>,
    pub description: Option<String>,
    pub links: Spanned<Vec<Spanned<RawLink>>>,
    pub hub: Option<Spanned<RawHub>>,
    #[serde(default)]
    pub joints: Option<Spanned<Vec<Spanned<RawLumped>>>>,
    pub payload: Option<Spanned<RawLumped>>,
    pub modes: Option<RawModes>,
    pub torques: Option<Spanned<Vec<Spanned<RawTorque>>>>,
    pub simulation: Option<RawSimulation>,
    pub sweep: Option<Spanned<RawSweep>>,
    pub optimization: Option<Spanned<RawOptimization>>,
}

/// One `[[links]]` entry.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawLink {
    pub length_m: Spanned<f64>,
    pub elements: Spanned<i64>,
    pub youngs_modulus_pa: Spanned<f64>,
    pub density_kg_m3: Spanned<f64>,
    pub diameter_m: Option<Spanned<f64>>,
    pub diameters_m: Option<Spanned<Vec<Spanned<f64>>>>,
    pub taper: Option<Spanned<RawTaper>>,
}

/// `taper = { root_m = …, tip_m = … }`: diameter linear from root to tip.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawTaper {
    pub root_m: Spanned<f64>,
    pub tip_m: Spanned<f64>,
}

/// `[hub]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawHub {
    pub inertia_kg_m2: Option<Spanned<f64>>,
    pub mass_ratio: Option<Spanned<f64>>,
    pub radius_m: Option<Spanned<f64>>,
    pub clamped: Option<Spanned<bool>>,
}

/// A `[[joints]]` entry or the `[payload]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawLumped {
    pub mass_ratio: Option<Spanned<f64>>,
    pub mass_kg: Option<Spanned<f64>>,
    pub inertia_kg_m2: Option<Spanned<f64>>,
}

/// `[modes]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawModes {
    pub count: Option<Spanned<i64>>,
}

/// A `[[torques]]` entry: one actuator's profile.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawTorque {
    pub profile: Option<Spanned<String>>,
    pub amplitude_nm: Option<Spanned<f64>>,
    pub duration_s: Option<Spanned<f64>>,
    pub ramp_fraction: Option<Spanned<f64>>,
    pub times_s: Option<Spanned<Vec<Spanned<f64>>>>,
    pub values_nm: Option<Spanned<Vec<Spanned<f64>>>>,
}

/// `[simulation]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSimulation {
    pub end_time_s: Option<Spanned<f64>>,
    pub time_step_s: Option<Spanned<f64>>,
    pub newmark: Option<RawNewmark>,
    pub rayleigh: Option<RawRayleigh>,
}

/// `newmark = { beta = …, gamma = … }`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawNewmark {
    pub beta: Option<Spanned<f64>>,
    pub gamma: Option<Spanned<f64>>,
}

/// `rayleigh = { alpha = …, beta = … }`: C = alpha M + beta K.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawRayleigh {
    pub alpha: Option<Spanned<f64>>,
    pub beta: Option<Spanned<f64>>,
}

/// `[optimization]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawOptimization {
    pub links: Option<Spanned<Vec<Spanned<i64>>>>,
    /// `"nodal"`, `"linear"` or `{ bspline = k }`.
    pub parametrization: Option<Spanned<toml::Value>>,
    pub diameter_min_m: Spanned<f64>,
    pub diameter_max_m: Spanned<f64>,
    pub mass: Option<Spanned<String>>,
    pub mass_max_kg: Option<Spanned<Vec<Spanned<f64>>>>,
    pub modes_in_bound: Option<Spanned<i64>>,
    pub max_iterations: Option<Spanned<i64>>,
    pub move_limit: Option<Spanned<f64>>,
    pub tolerance: Option<Spanned<f64>>,
}

/// `[sweep]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSweep {
    pub parameter: Spanned<String>,
    pub values: Spanned<Vec<Spanned<toml::Value>>>,
}
