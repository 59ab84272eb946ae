//! Stage one of reading a problem file: serde structs that mirror the TOML
//! schema of docs/problem-file.md one to one. Every value that later gets a range check
//! carries its source span; nothing here is validated beyond its TOML type.

use schemars::JsonSchema;
use serde::Deserialize;
use toml::Spanned;

/// A whole problem file as written.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawProblem {
    #[schemars(with = "Option<String>")]
    pub name: Option<Spanned<String>>,
    pub description: Option<String>,
    #[schemars(with = "Vec<RawLink>")]
    pub links: Spanned<Vec<Spanned<RawLink>>>,
    #[schemars(with = "Option<RawHub>")]
    pub hub: Option<Spanned<RawHub>>,
    #[serde(default)]
    #[schemars(with = "Option<Vec<RawLumped>>")]
    pub joints: Option<Spanned<Vec<Spanned<RawLumped>>>>,
    #[schemars(with = "Option<RawLumped>")]
    pub payload: Option<Spanned<RawLumped>>,
    pub modes: Option<RawModes>,
    #[schemars(with = "Option<Vec<RawTorque>>")]
    pub torques: Option<Spanned<Vec<Spanned<RawTorque>>>>,
    #[schemars(with = "Option<Vec<RawDrive>>")]
    pub drives: Option<Spanned<Vec<Spanned<RawDrive>>>>,
    /// θ_1 … θ_N (rad) the linear model is built about; default straight.
    #[schemars(with = "Option<Vec<f64>>")]
    pub pose_rad: Option<Spanned<Vec<Spanned<f64>>>>,
    pub metrics: Option<RawMetrics>,
    #[schemars(with = "Option<RawGravity>")]
    pub gravity: Option<Spanned<RawGravity>>,
    pub simulation: Option<RawSimulation>,
    #[schemars(with = "Option<RawSweep>")]
    pub sweep: Option<Spanned<RawSweep>>,
    #[schemars(with = "Option<RawOptimization>")]
    pub optimization: Option<Spanned<RawOptimization>>,
    #[schemars(with = "Option<RawStudy>")]
    pub study: Option<Spanned<RawStudy>>,
}

/// A list of numbers with the span of each.
pub type SpannedReals = Spanned<Vec<Spanned<f64>>>;

/// One `[[links]]` entry.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawLink {
    #[schemars(with = "f64")]
    pub length_m: Spanned<f64>,
    #[schemars(with = "i64")]
    pub elements: Spanned<i64>,
    #[schemars(with = "f64")]
    pub youngs_modulus_pa: Spanned<f64>,
    #[schemars(with = "f64")]
    pub density_kg_m3: Spanned<f64>,
    #[schemars(with = "Option<f64>")]
    pub diameter_m: Option<Spanned<f64>>,
    #[schemars(with = "Option<Vec<f64>>")]
    pub diameters_m: Option<Spanned<Vec<Spanned<f64>>>>,
    #[schemars(with = "Option<RawTaper>")]
    pub taper: Option<Spanned<RawTaper>>,
    /// Pa; reports safety factors against the bending stress.
    #[schemars(with = "Option<f64>")]
    pub yield_strength_pa: Option<Spanned<f64>>,
    /// `"solid"` (default) or `{ tube_wall_m = t }`.
    #[schemars(with = "Option<SectionSchema>")]
    pub section: Option<Spanned<toml::Value>>,
}

/// `section`: a keyword or a tube.
#[derive(JsonSchema)]
#[serde(untagged)]
#[allow(dead_code)]
enum SectionSchema {
    Solid(SectionKeyword),
    Tube {
        /// Constant wall thickness, m (less than half the outer diameter).
        tube_wall_m: f64,
    },
}

#[derive(JsonSchema)]
#[schemars(rename_all = "kebab-case")]
#[allow(dead_code)]
enum SectionKeyword {
    Solid,
}

/// `taper = { root_m = …, tip_m = … }`: diameter linear from root to tip.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawTaper {
    #[schemars(with = "f64")]
    pub root_m: Spanned<f64>,
    #[schemars(with = "f64")]
    pub tip_m: Spanned<f64>,
}

/// `[hub]`.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawHub {
    #[schemars(with = "Option<f64>")]
    pub inertia_kg_m2: Option<Spanned<f64>>,
    #[schemars(with = "Option<f64>")]
    pub mass_ratio: Option<Spanned<f64>>,
    #[schemars(with = "Option<f64>")]
    pub radius_m: Option<Spanned<f64>>,
    #[schemars(with = "Option<bool>")]
    pub clamped: Option<Spanned<bool>>,
}

/// A `[[joints]]` entry or the `[payload]`.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawLumped {
    #[schemars(with = "Option<f64>")]
    pub mass_ratio: Option<Spanned<f64>>,
    #[schemars(with = "Option<f64>")]
    pub mass_kg: Option<Spanned<f64>>,
    #[schemars(with = "Option<f64>")]
    pub inertia_kg_m2: Option<Spanned<f64>>,
}

/// `[modes]`.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawModes {
    #[schemars(with = "Option<i64>")]
    pub count: Option<Spanned<i64>>,
}

/// A `[[torques]]` entry: one actuator's profile.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawTorque {
    #[schemars(with = "Option<ProfileName>")]
    pub profile: Option<Spanned<String>>,
    #[schemars(with = "Option<f64>")]
    pub amplitude_nm: Option<Spanned<f64>>,
    #[schemars(with = "Option<f64>")]
    pub duration_s: Option<Spanned<f64>>,
    #[schemars(with = "Option<f64>")]
    pub ramp_fraction: Option<Spanned<f64>>,
    #[schemars(with = "Option<Vec<f64>>")]
    pub times_s: Option<Spanned<Vec<Spanned<f64>>>>,
    #[schemars(with = "Option<Vec<f64>>")]
    pub values_nm: Option<Spanned<Vec<Spanned<f64>>>>,
}

/// A `[[drives]]` entry: how one actuator holds its joint.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawDrive {
    #[schemars(with = "Option<DriveKind>")]
    pub kind: Option<Spanned<String>>,
    /// Servo: proportional gain k_p > 0, N·m/rad.
    #[schemars(with = "Option<f64>")]
    pub stiffness_nm_rad: Option<Spanned<f64>>,
    /// Servo: derivative gain k_d ≥ 0, N·m·s/rad (default 0).
    #[schemars(with = "Option<f64>")]
    pub damping_nms_rad: Option<Spanned<f64>>,
    /// Servo: a rest-to-rest reference move (default: hold).
    #[serde(rename = "move")]
    #[schemars(rename = "move", with = "Option<RawMove>")]
    pub motion: Option<Spanned<RawMove>>,
    /// Servo: "none" (default) or "rigid".
    #[schemars(with = "Option<FeedforwardKind>")]
    pub feedforward: Option<Spanned<String>>,
}

/// `move = { angle_rad, duration_s, shape, start_s, ramp_fraction }`.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawMove {
    #[schemars(with = "f64")]
    pub angle_rad: Spanned<f64>,
    #[schemars(with = "f64")]
    pub duration_s: Spanned<f64>,
    #[schemars(with = "Option<MoveShapeName>")]
    pub shape: Option<Spanned<String>>,
    #[schemars(with = "Option<f64>")]
    pub start_s: Option<Spanned<f64>>,
    #[schemars(with = "Option<f64>")]
    pub ramp_fraction: Option<Spanned<f64>>,
}

/// `[metrics]`.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawMetrics {
    /// Settled when |w_tip| stays within ± this, m (default 1e-4).
    #[schemars(with = "Option<f64>")]
    pub settle_band_m: Option<Spanned<f64>>,
}

/// `[gravity]`: the arm works in a vertical plane.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawGravity {
    /// g along −Y of the base frame, m/s² (default 0).
    #[schemars(with = "Option<f64>")]
    pub acceleration_m_s2: Option<Spanned<f64>>,
}

/// `[simulation]`.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawSimulation {
    #[schemars(with = "Option<ModelName>")]
    pub model: Option<Spanned<String>>,
    #[schemars(with = "Option<f64>")]
    pub end_time_s: Option<Spanned<f64>>,
    #[schemars(with = "Option<f64>")]
    pub time_step_s: Option<Spanned<f64>>,
    pub newmark: Option<RawNewmark>,
    pub rayleigh: Option<RawRayleigh>,
}

/// `newmark = { beta = …, gamma = … }`.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawNewmark {
    #[schemars(with = "Option<f64>")]
    pub beta: Option<Spanned<f64>>,
    #[schemars(with = "Option<f64>")]
    pub gamma: Option<Spanned<f64>>,
}

/// `rayleigh = { alpha = …, beta = … }`: C = alpha M + beta K.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawRayleigh {
    #[schemars(with = "Option<f64>")]
    pub alpha: Option<Spanned<f64>>,
    #[schemars(with = "Option<f64>")]
    pub beta: Option<Spanned<f64>>,
}

/// `[optimization]`.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawOptimization {
    #[schemars(with = "Option<Vec<i64>>")]
    pub links: Option<Spanned<Vec<Spanned<i64>>>>,
    /// `"nodal"`, `"linear"` or `{ bspline = k }`.
    #[schemars(with = "Option<ParametrizationSchema>")]
    pub parametrization: Option<Spanned<toml::Value>>,
    #[schemars(with = "f64")]
    pub diameter_min_m: Spanned<f64>,
    #[schemars(with = "f64")]
    pub diameter_max_m: Spanned<f64>,
    #[schemars(with = "Option<MassKeyword>")]
    pub mass: Option<Spanned<String>>,
    #[schemars(with = "Option<Vec<f64>>")]
    pub mass_max_kg: Option<Spanned<Vec<Spanned<f64>>>>,
    #[schemars(with = "Option<i64>")]
    pub modes_in_bound: Option<Spanned<i64>>,
    #[schemars(with = "Option<i64>")]
    pub max_iterations: Option<Spanned<i64>>,
    #[schemars(with = "Option<f64>")]
    pub move_limit: Option<Spanned<f64>>,
    #[schemars(with = "Option<f64>")]
    pub tolerance: Option<Spanned<f64>>,
    /// Poses (θ_1 … θ_N each) whose lowest fundamental frequency is maximized.
    #[schemars(with = "Option<Vec<Vec<f64>>>")]
    pub poses_rad: Option<Spanned<Vec<SpannedReals>>>,
    #[schemars(with = "Option<RawPareto>")]
    pub pareto: Option<Spanned<RawPareto>>,
    /// `"max-fundamental"` (default) or `"min-mass"`.
    #[schemars(with = "Option<ObjectiveName>")]
    pub objective: Option<Spanned<String>>,
    /// min-mass: the frequency the lowest fundamental must reach, Hz.
    #[schemars(with = "Option<f64>")]
    pub fundamental_min_hz: Option<Spanned<f64>>,
    /// A bound on the last tip's static deflection under `[gravity]`, m.
    #[schemars(with = "Option<f64>")]
    pub static_tip_deflection_max_m: Option<Spanned<f64>>,
}

/// The optimization objectives, for the JSON Schema only.
#[derive(JsonSchema)]
#[schemars(rename_all = "kebab-case")]
#[allow(dead_code)]
enum ObjectiveName {
    MaxFundamental,
    MinMass,
}

/// `pareto = { mass_from, mass_to, points }`.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawPareto {
    #[schemars(with = "f64")]
    pub mass_from: Spanned<f64>,
    #[schemars(with = "f64")]
    pub mass_to: Spanned<f64>,
    #[schemars(with = "i64")]
    pub points: Spanned<i64>,
}

/// `[sweep]`.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawSweep {
    /// simulate (default) | optimize
    #[schemars(with = "Option<String>")]
    pub run: Option<Spanned<String>>,
    #[schemars(with = "String")]
    pub parameter: Spanned<String>,
    #[schemars(with = "Vec<serde_json::Value>")]
    pub values: Spanned<Vec<Spanned<toml::Value>>>,
}

/// `[study]`: many variants of one problem (docs/studies.md).
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawStudy {
    /// modes | simulate | static | optimize
    #[schemars(with = "Option<String>")]
    pub run: Option<Spanned<String>>,
    /// grid | latin-hypercube | monte-carlo
    #[schemars(with = "Option<String>")]
    pub design: Option<Spanned<String>>,
    #[schemars(with = "Option<i64>")]
    pub samples: Option<Spanned<i64>>,
    #[schemars(with = "Option<i64>")]
    pub seed: Option<Spanned<i64>>,
    #[schemars(with = "Vec<RawStudyParameter>")]
    pub parameters: Spanned<Vec<Spanned<RawStudyParameter>>>,
}

/// One `[[study.parameters]]` entry: a dotted path and exactly one of
/// `values`, `range`, `uniform`, `normal`.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawStudyParameter {
    #[schemars(with = "String")]
    pub path: Spanned<String>,
    #[schemars(with = "Option<Vec<serde_json::Value>>")]
    pub values: Option<Spanned<Vec<Spanned<toml::Value>>>>,
    #[schemars(with = "Option<RawRange>")]
    pub range: Option<Spanned<RawRange>>,
    #[schemars(with = "Option<[f64; 2]>")]
    pub uniform: Option<SpannedReals>,
    #[schemars(with = "Option<[f64; 2]>")]
    pub normal: Option<SpannedReals>,
}

/// `range = { from, to, steps }`: `steps` values, both ends included.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawRange {
    #[schemars(with = "f64")]
    pub from: Spanned<toml::Value>,
    #[schemars(with = "f64")]
    pub to: Spanned<toml::Value>,
    #[schemars(with = "i64")]
    pub steps: Spanned<i64>,
}

/// The torque profiles (docs/problem-file.md), for the JSON Schema only:
/// validation reads the string and names the allowed ones in its error.
#[derive(JsonSchema)]
#[schemars(rename_all = "kebab-case")]
#[allow(dead_code)]
enum ProfileName {
    Sine,
    BangBang,
    Triangular,
    Trapezoidal,
    Table,
    None,
}

/// The drive kinds, for the JSON Schema only.
#[derive(JsonSchema)]
#[schemars(rename_all = "kebab-case")]
#[allow(dead_code)]
enum DriveKind {
    Free,
    Servo,
    Locked,
}

/// `[simulation] model`, for the JSON Schema only.
#[derive(JsonSchema)]
#[schemars(rename_all = "kebab-case")]
#[allow(dead_code)]
enum ModelName {
    Linear,
    Nonlinear,
}

/// Move shapes, for the JSON Schema only.
#[derive(JsonSchema)]
#[schemars(rename_all = "kebab-case")]
#[allow(dead_code)]
enum MoveShapeName {
    Cycloidal,
    Quintic,
    Trapezoidal,
}

/// Feed-forward kinds, for the JSON Schema only.
#[derive(JsonSchema)]
#[schemars(rename_all = "kebab-case")]
#[allow(dead_code)]
enum FeedforwardKind {
    None,
    Rigid,
}

/// `mass = "initial"`: each designed link keeps its initial mass.
#[derive(JsonSchema)]
#[schemars(rename_all = "kebab-case")]
#[allow(dead_code)]
enum MassKeyword {
    Initial,
}

/// `"nodal"`, `"linear"` or `{ bspline = k }`, for the JSON Schema only.
#[derive(JsonSchema)]
#[schemars(rename_all = "kebab-case", untagged)]
#[allow(dead_code)]
enum ParametrizationSchema {
    Keyword(ParametrizationKeyword),
    Bspline {
        /// Control points per link (≥ 2).
        bspline: u32,
    },
}

#[derive(JsonSchema)]
#[schemars(rename_all = "kebab-case")]
#[allow(dead_code)]
enum ParametrizationKeyword {
    Nodal,
    Linear,
}

/// The JSON Schema (draft 2020-12) of a problem file, from the raw types.
pub fn json_schema() -> String {
    let schema = schemars::schema_for!(RawProblem);
    serde_json::to_string_pretty(&schema).unwrap_or_default() + "\n"
}

/// [`json_schema`] as a value, for looking keys up in.
pub(crate) fn schema() -> serde_json::Value {
    serde_json::to_value(schemars::schema_for!(RawProblem)).unwrap_or_default()
}
