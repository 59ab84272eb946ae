//! `summary.json` (SPEC §5): what a script checks after a run.

use std::collections::BTreeMap;

use serde::Serialize;

use crate::analysis::{ModalBasis, ResponseMetrics};
use crate::model::Arm;

/// One link as built.
#[derive(Debug, Clone, Serialize)]
pub struct LinkSummary {
    pub length_m: f64,
    pub elements: usize,
    pub mass_kg: f64,
    pub root_diameter_m: f64,
    pub tip_diameter_m: f64,
}

/// The whole summary; blocks of later stages are present only after them.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    pub name: String,
    pub tool_version: &'static str,
    pub command: String,
    pub links: Vec<LinkSummary>,
    pub total_link_mass_kg: f64,
    pub dofs: usize,
    /// Nonzero natural frequencies, ascending (the `[modes] count` lowest).
    pub frequencies_hz: Vec<f64>,
    pub omega_rad_s: Vec<f64>,
    /// Wall time per stage, s.
    pub timings_s: BTreeMap<String, f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub response: Option<ResponseMetrics>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub optimization: Option<super::optimization::OptimizationSummary>,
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
                tip_diameter_m: *l.diameters_m.last().expect("a link has nodes"),
            })
            .collect();
        let mut frequencies_hz = modes.frequencies_hz();
        let mut omega_rad_s = modes.omega_rad_s();
        frequencies_hz.truncate(count);
        omega_rad_s.truncate(count);
        Self {
            name: name.to_string(),
            tool_version: env!("CARGO_PKG_VERSION"),
            command: command.to_string(),
            links,
            total_link_mass_kg: arm.total_link_mass_kg(),
            dofs: modes.vectors.nrows(),
            frequencies_hz,
            omega_rad_s,
            timings_s: BTreeMap::new(),
            response: None,
            optimization: None,
        }
    }

    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a summary of finite numbers serializes") + "\n"
    }
}
