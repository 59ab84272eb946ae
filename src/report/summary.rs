//! `summary.json` (docs/results.md): what a script checks after a run.

use std::collections::BTreeMap;

use serde::Serialize;

use crate::analysis::{ModalBasis, ResponseMetrics, Simulation, TorqueProfile};
use crate::model::{Arm, Drive, Hub, LumpedBody};

/// Version of the layout of `summary.json`; raised when a key changes
/// meaning or disappears (new keys do not raise it).
pub const SCHEMA_VERSION: u32 = 2;

/// Pretty JSON with a final newline. The summaries hold plain numbers,
/// strings and lists only, so serialization cannot fail; non-finite
/// numbers (never written: runs check them first) would become `null`.
pub fn to_json<T: Serialize>(value: &T) -> String {
    serde_json::to_string_pretty(value).unwrap_or_default() + "\n"
}

/// The inputs as resolved: lumped masses in kg, every default applied.
#[derive(Debug, Clone, Serialize)]
pub struct Inputs {
    pub hub: HubSummary,
    /// One per actuator, hub first.
    pub drives: Vec<Drive>,
    pub joints: Vec<LumpedSummary>,
    pub payload: LumpedSummary,
    pub torques: Vec<TorqueProfile>,
    pub simulation: SimulationSummary,
    pub mode_count: usize,
}

#[derive(Debug, Clone, Serialize)]
pub struct HubSummary {
    pub clamped: bool,
    pub inertia_kg_m2: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct LumpedSummary {
    pub mass_kg: f64,
    pub inertia_kg_m2: f64,
}

impl From<&LumpedBody> for LumpedSummary {
    fn from(b: &LumpedBody) -> Self {
        Self {
            mass_kg: b.mass_kg,
            inertia_kg_m2: b.inertia_kg_m2,
        }
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct SimulationSummary {
    #[serde(flatten)]
    pub settings: Simulation,
    pub steps: usize,
}

impl Inputs {
    pub fn new(arm: &Arm, torques: &[TorqueProfile], simulation: &Simulation, mode_count: usize) -> Self {
        let hub = match arm.hub {
            Hub::Free { inertia_kg_m2 } => HubSummary {
                clamped: false,
                inertia_kg_m2,
            },
            Hub::Clamped => HubSummary {
                clamped: true,
                inertia_kg_m2: 0.0,
            },
        };
        Self {
            hub,
            drives: (0..arm.links.len()).map(|k| arm.drive(k)).collect(),
            joints: arm.joints.iter().map(LumpedSummary::from).collect(),
            payload: LumpedSummary::from(&arm.payload),
            torques: torques.to_vec(),
            simulation: SimulationSummary {
                settings: *simulation,
                steps: simulation.steps(),
            },
            mode_count,
        }
    }
}

/// One link as built.
#[derive(Debug, Clone, Serialize)]
pub struct LinkSummary {
    pub length_m: f64,
    pub elements: usize,
    pub mass_kg: f64,
    pub root_diameter_m: f64,
    pub tip_diameter_m: f64,
    /// A tube's wall thickness (absent for a solid rod).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tube_wall_m: Option<f64>,
}

/// The whole summary; blocks of later stages are present only after them.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    pub schema_version: u32,
    pub name: String,
    pub tool_version: &'static str,
    pub command: String,
    pub links: Vec<LinkSummary>,
    pub total_link_mass_kg: f64,
    /// The resolved inputs (when the run came from a problem).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub inputs: Option<Inputs>,
    pub dofs: usize,
    /// Nonzero natural frequencies, ascending (the `[modes] count` lowest).
    pub frequencies_hz: Vec<f64>,
    pub omega_rad_s: Vec<f64>,
    /// With damping (Rayleigh or servo): ζ of the oscillatory damped
    /// modes, ascending in natural frequency (state-space eigenvalues), at
    /// most as many as `frequencies_hz`. Overdamped modes have no entry, so
    /// the i-th need not be the i-th undamped mode's: its own natural
    /// frequency is `damped_natural_hz[i]`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub damping_ratios: Option<Vec<f64>>,
    /// With damping: |s| / 2π of the damped modes, Hz.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub damped_natural_hz: Option<Vec<f64>>,
    /// With damping: the frequencies the damped modes oscillate at, Hz.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub damped_frequencies_hz: Option<Vec<f64>>,
    /// Wall time per stage, s.
    pub timings_s: BTreeMap<String, f64>,
    /// Legal but doubtful inputs or runs, also printed on stderr.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub response: Option<ResponseMetrics>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub optimization: Option<super::optimization::OptimizationSummary>,
    /// After `optimize` with `pareto`: the front, lightest first.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pareto: Option<Vec<crate::optimize::ParetoPoint>>,
    /// After `static`.
    #[serde(rename = "static", skip_serializing_if = "Option::is_none")]
    pub statics: Option<super::statics::StaticSummary>,
}

impl Summary {
    pub fn new(command: &str, name: &str, arm: &Arm, modes: &ModalBasis, count: usize) -> Self {
        let links = arm
            .links
            .iter()
            .map(|l| LinkSummary {
                length_m: l.length_m,
                elements: l.elements(),
                mass_kg: l.mass_kg(),
                root_diameter_m: l.diameters_m[0],
                tip_diameter_m: l.diameters_m.last().copied().unwrap_or(f64::NAN),
                tube_wall_m: l.section.wall_m(),
            })
            .collect();
        let mut frequencies_hz = modes.frequencies_hz();
        let mut omega_rad_s = modes.omega_rad_s();
        frequencies_hz.truncate(count);
        omega_rad_s.truncate(count);
        Self {
            schema_version: SCHEMA_VERSION,
            name: name.to_string(),
            tool_version: env!("CARGO_PKG_VERSION"),
            command: command.to_string(),
            links,
            total_link_mass_kg: arm.total_link_mass_kg(),
            inputs: None,
            dofs: modes.vectors.nrows(),
            frequencies_hz,
            omega_rad_s,
            damping_ratios: None,
            damped_natural_hz: None,
            damped_frequencies_hz: None,
            timings_s: BTreeMap::new(),
            warnings: Vec::new(),
            response: None,
            optimization: None,
            pareto: None,
            statics: None,
        }
    }

    /// Adds the damped modes (as many as the undamped ones reported).
    pub fn set_damped(&mut self, modes: &[crate::analysis::DampedMode]) {
        let count = self.frequencies_hz.len();
        self.damping_ratios = Some(modes.iter().take(count).map(|m| m.damping_ratio).collect());
        self.damped_natural_hz = Some(modes.iter().take(count).map(|m| m.natural_hz).collect());
        self.damped_frequencies_hz = Some(modes.iter().take(count).map(|m| m.damped_hz).collect());
    }

    pub fn to_json(&self) -> String {
        to_json(self)
    }
}
