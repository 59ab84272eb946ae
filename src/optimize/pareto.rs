//! The front of the best fundamental frequency against link mass (docs/
//! model.md, "Pareto front"): at level r every designed link has r × its
//! initial mass, and each level is the plain max-fundamental optimization
//! warm-started from its neighbour's optimum, outward from the level
//! nearest r = 1, which starts from the arm itself (so at r = 1 it is the
//! plain `optimize` result).

use super::run::{OptimizeError, optimize};
use super::settings::OptimizationSettings;
use crate::model::Arm;

/// `pareto = { mass_from, mass_to, points }`: the levels r, evenly spaced.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ParetoLevels {
    pub mass_from: f64,
    pub mass_to: f64,
    pub points: usize,
}

impl ParetoLevels {
    /// The mass ratios r, ascending.
    pub fn ratios(&self) -> Vec<f64> {
        let n = self.points.max(2);
        (0..n)
            .map(|i| (self.mass_from * (n - 1 - i) as f64 + self.mass_to * i as f64) / (n - 1) as f64)
            .collect()
    }
}

/// One level of the front.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ParetoPoint {
    pub mass_ratio: f64,
    /// Total mass of the designed links, kg.
    pub mass_kg: f64,
    /// The best (lowest over the poses) fundamental frequency at this mass.
    pub fundamental_hz: f64,
    pub iterations: u64,
    pub termination: String,
    /// The optimized arm.
    #[serde(skip)]
    pub arm: Arm,
}

/// The front at `ratios` (any order; returned ascending).
pub fn pareto(
    arm: &Arm,
    settings: &OptimizationSettings,
    ratios: &[f64],
) -> Result<Vec<ParetoPoint>, OptimizeError> {
    let mut ratios = ratios.to_vec();
    ratios.sort_by(f64::total_cmp);
    let level = |start: &Arm, r: f64| -> Result<ParetoPoint, OptimizeError> {
        let out = optimize(start, &settings.at_mass_ratio(arm, r), None)?;
        if let Some(why) = out.solver_failure {
            return Err(OptimizeError::Solver(why));
        }
        Ok(ParetoPoint {
            mass_ratio: r,
            mass_kg: out.optimized_mass_kg.iter().sum(),
            fundamental_hz: out.optimized_fundamental_hz,
            iterations: out.iterations,
            termination: out.termination,
            arm: out.optimized_arm,
        })
    };
    let Some(middle) =
        (0..ratios.len()).min_by(|&i, &j| (ratios[i] - 1.0).abs().total_cmp(&(ratios[j] - 1.0).abs()))
    else {
        return Ok(Vec::new());
    };
    // Outward from the middle level: each level starts from the optimum
    // next to it on the middle's side.
    let first = level(arm, ratios[middle])?;
    let (mut lighter, mut heavier) = (Vec::new(), Vec::new());
    let mut from = first.arm.clone();
    for &r in ratios[..middle].iter().rev() {
        let p = level(&from, r)?;
        from = p.arm.clone();
        lighter.push(p);
    }
    from = first.arm.clone();
    for &r in &ratios[middle + 1..] {
        let p = level(&from, r)?;
        from = p.arm.clone();
        heavier.push(p);
    }
    lighter.reverse();
    lighter.push(first);
    lighter.extend(heavier);
    Ok(lighter)
}
