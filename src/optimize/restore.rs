//! Restoring a trial design onto its constraints after a step: each link's
//! mass exactly (a quadratic in the step along its gradient) and a soft
//! requirement by Newton corrections, the nodal diameters kept within their
//! bounds throughout.

use nalgebra::DVector;

use super::design::{Block, Design, Evaluation, FEASIBILITY_TOLERANCE};
use super::settings::Objective;
use crate::analysis::ModalError;

impl Design {
    /// Brings a design that misses a soft requirement (the frequency
    /// target, the deflection limit) by a little back onto it: Newton
    /// corrections along the requirement's gradient, with the variables
    /// that move a node out through a bound held and, under mass
    /// equalities, each link's mass gradient projected out (then the masses
    /// restored exactly). The subproblem's linearization leaves a step
    /// short of a curved requirement by O(step²); without this the iterates
    /// creep along it on the wrong side. Returns the design's evaluation.
    pub fn restore_requirements(
        &self,
        x: &mut [f64],
        mut eval: Evaluation,
    ) -> Result<Evaluation, ModalError> {
        for _ in 0..REQUIREMENT_PASSES {
            // The most violated requirement that a step can reduce (one
            // out of reach, e.g. a sag the designed links do not carry,
            // must not keep the others from being corrected).
            let mut missed = self.missed_requirements(&eval);
            missed.sort_by(|a, b| b.0.total_cmp(&a.0));
            let Some((r, v, slope)) = missed
                .into_iter()
                .map(|(r, g)| {
                    let v = self.correction(x, &eval, &g);
                    let slope: f64 = g.iter().zip(&v).map(|(a, b)| a * b).sum();
                    (r, v, slope)
                })
                .find(|&(_, _, slope)| slope < 0.0)
            else {
                break;
            };
            // r + slope t = −FEASIBILITY_TOLERANCE / 10: just inside.
            let mut t = -(r + 0.1 * FEASIBILITY_TOLERANCE) / slope;
            for b in &self.blocks {
                t = self.within_bounds(b, x, &v[b.offset..b.offset + b.basis.ncols()], t);
            }
            let mut trial = x.to_vec();
            for (xj, vj) in trial.iter_mut().zip(&v) {
                *xj += t * vj;
            }
            if self.restore_masses(&mut trial).is_err() {
                break;
            }
            x.copy_from_slice(&trial);
            eval = self.evaluate(x)?;
        }
        Ok(eval)
    }

    /// The step `t` along the direction `v` of block `b`'s variables,
    /// shortened to the largest |t| that keeps every node of `b` within the
    /// diameter bounds.
    fn within_bounds(&self, b: &Block, x: &[f64], v: &[f64], mut t: f64) -> f64 {
        let (lo, hi) = (self.settings.diameter_min_m, self.settings.diameter_max_m);
        let d = b.diameters(x);
        let u = &b.basis * DVector::from_column_slice(v);
        for (node, &un) in u.iter().enumerate() {
            let rate = t * un;
            if rate > 0.0 {
                t *= ((hi - d[node]) / rate).clamp(0.0, 1.0);
            } else if rate < 0.0 {
                t *= ((lo - d[node]) / rate).clamp(0.0, 1.0);
            }
        }
        t
    }

    /// The direction of a correction along −g (the gradient of a relative
    /// violation): without the variables that push a node at a bound
    /// outwards and, with mass equalities, without the mass gradient.
    fn correction(&self, x: &[f64], eval: &Evaluation, g: &[f64]) -> Vec<f64> {
        let (lo, hi) = (self.settings.diameter_min_m, self.settings.diameter_max_m);
        let mut v: Vec<f64> = g.iter().map(|gj| -gj).collect();
        for (i, b) in self.blocks.iter().enumerate() {
            let d = b.diameters(x);
            let range = b.offset..b.offset + b.basis.ncols();
            for (node, &dn) in d.iter().enumerate() {
                for c in 0..b.basis.ncols() {
                    let out = (dn >= hi * (1.0 - 1e-12) && v[b.offset + c] > 0.0)
                        || (dn <= lo * (1.0 + 1e-12) && v[b.offset + c] < 0.0);
                    if out && b.basis[(node, c)] > 0.0 {
                        v[b.offset + c] = 0.0;
                    }
                }
            }
            if self.mass_targets.get(i).is_some_and(|t| t.1) {
                let gm = &eval.mass_gradients[i][range.clone()];
                let (dot, norm): (f64, f64) = (
                    gm.iter().zip(&v[range.clone()]).map(|(a, b)| a * b).sum(),
                    gm.iter().map(|a| a * a).sum(),
                );
                for (vj, gj) in v[range].iter_mut().zip(gm) {
                    *vj -= dot / norm * gj;
                }
            }
        }
        v
    }

    /// The soft requirements missed by more than a tenth of
    /// [`FEASIBILITY_TOLERANCE`], as (relative violation r, ∇ₓr).
    fn missed_requirements(&self, eval: &Evaluation) -> Vec<(f64, Vec<f64>)> {
        let mut missed = Vec::new();
        if let Objective::MinMass { fundamental_min_hz } = self.settings.objective {
            let target = (std::f64::consts::TAU * fundamental_min_hz).powi(2);
            let g = eval.eigenvalue_gradients[0].iter().map(|v| -v / target).collect();
            missed.push((self.frequency_violation(eval), g));
        }
        if let (Some(limit), Some((w, gw))) = (self.settings.static_limit, &eval.static_deflection) {
            let w_max = limit.tip_deflection_max_m;
            let g = gw.iter().map(|v| w.signum() * v / w_max).collect();
            missed.push((self.deflection_violation(eval), g));
        }
        missed.retain(|(r, _)| *r > 0.1 * FEASIBILITY_TOLERANCE);
        missed
    }

    /// Restores each mass constraint exactly by 1-D corrections along the
    /// mass gradient, keeping the nodal diameters d = B x within the bounds
    /// (not the variables: a B-spline's control points may lie outside
    /// while its curve stays inside). Each correction solves the quadratic
    /// link mass for the step, shortened where a node would cross a bound;
    /// the next pass holds the variables that move a node already at a
    /// bound in the direction of travel (B ≥ 0 for every parametrization,
    /// so the other variables leave that node where it is). `Err(link)`
    /// (0-based) when the mass of that link cannot be restored.
    pub fn restore_masses(&self, x: &mut [f64]) -> Result<(), usize> {
        let (lo, hi) = (self.settings.diameter_min_m, self.settings.diameter_max_m);
        let at_bound = BOUND_TOLERANCE * hi;
        for (b, &(target, equality)) in self.blocks.iter().zip(&self.mass_targets) {
            let link = || self.base.links[b.link].clone();
            let mass = |x: &[f64]| link().with_diameters(b.diameters(x)).mass_kg();
            for _ in 0..MASS_RESTORE_PASSES {
                let m = mass(x);
                if (m - target).abs() <= MASS_TOLERANCE * target || (!equality && m <= target) {
                    break;
                }
                let up = target > m;
                let d = b.diameters(x);
                let g = b.basis.transpose()
                    * DVector::from_vec(link().with_diameters(d.clone()).mass_gradient_kg_per_m());
                let blocked: Vec<usize> = (0..d.len())
                    .filter(|&node| {
                        if up {
                            d[node] >= hi - at_bound
                        } else {
                            d[node] <= lo + at_bound
                        }
                    })
                    .collect();
                let v: Vec<f64> = (0..b.basis.ncols())
                    .map(|c| {
                        let held = blocked.iter().any(|&node| b.basis[(node, c)] > 0.0);
                        if held { 0.0 } else { g[c] }
                    })
                    .collect();
                let slope: f64 = g.iter().zip(&v).map(|(a, b)| a * b).sum();
                if slope <= 0.0 {
                    return Err(b.link);
                }
                let mut shifted = x.to_vec();
                for (c, vc) in v.iter().enumerate() {
                    shifted[b.offset + c] += vc;
                }
                let curvature = mass(&shifted) - m - slope;
                let t = self.within_bounds(b, x, &v, smallest_root(curvature, slope, m - target));
                for (c, vc) in v.iter().enumerate() {
                    x[b.offset + c] += t * vc;
                }
            }
            let m = mass(x);
            if (m - target).abs() > MASS_TOLERANCE * target && (equality || m > target) {
                return Err(b.link);
            }
        }
        Ok(())
    }
}

/// Newton corrections of [`Design::restore_requirements`] per step.
const REQUIREMENT_PASSES: usize = 4;

/// Relative distance to a diameter bound at which a node counts as on it.
const BOUND_TOLERANCE: f64 = 1e-14;
/// Relative mass error accepted after restoration (the issue asks 1e-9;
/// the quadratic solve reaches roundoff).
const MASS_TOLERANCE: f64 = 1e-12;
/// Corrections per link: each pass may bring one more node to a bound
/// (a pass that reaches the target ends the loop).
const MASS_RESTORE_PASSES: usize = 64;

/// The root of a t² + b t + c = 0 nearest to 0 (b ≠ 0).
fn smallest_root(a: f64, b: f64, c: f64) -> f64 {
    if a.abs() < 1e-14 * b.abs() {
        return -c / b;
    }
    let disc = (b * b - 4.0 * a * c).max(0.0).sqrt();
    // Numerically stable form of the small root.
    let q = -0.5 * (b + b.signum() * disc);
    c / q
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Arm, Hub, Link, LumpedBody};
    use crate::optimize::{MassTarget, OptimizationSettings, Parametrization};

    fn design(parametrization: Parametrization) -> Design {
        let arm = Arm {
            links: vec![Link::uniform(1.0, 20, 69e9, 2766.7, 0.01)],
            hub: Hub::Free { inertia_kg_m2: 0.01 },
            joints: vec![],
            payload: LumpedBody::default(),
            drives: vec![],
            pose_rad: Vec::new(),
        };
        let settings = OptimizationSettings {
            objective: Objective::MaxFundamental,
            static_limit: None,
            links: vec![0],
            parametrization,
            diameter_min_m: 0.005,
            diameter_max_m: 0.012,
            mass: MassTarget::Initial,
            modes_in_bound: 2,
            max_iterations: 10,
            move_limit: 0.1,
            tolerance: 1e-6,
            poses_rad: Vec::new(),
        };
        Design::new(arm, settings)
    }

    /// Regression: restoration clamped the variables to the diameter
    /// bounds, which agrees with bounding d = B x only for nodal variables.
    /// A B-spline whose interior control point lies above d_max while its
    /// curve stays below: the mass is restored exactly, no node leaves the
    /// bounds, and the control point is not pulled back to d_max.
    #[test]
    fn issue_restoration_bounds_the_diameters_not_the_variables() {
        let d = design(Parametrization::Bspline(6));
        let b = &d.blocks[0];
        let (lo, hi) = (d.settings.diameter_min_m, d.settings.diameter_max_m);
        let mut x = vec![0.006, 0.008, 0.0122, 0.0122, 0.008, 0.006];
        let peak = b.diameters(&x).into_iter().fold(0.0f64, f64::max);
        assert!(
            peak < hi && x[2] > hi,
            "the start has a control point above d_max, its curve below"
        );
        d.restore_masses(&mut x).unwrap();
        let mass = d.masses(&x)[0];
        let target = d.mass_targets[0].0;
        assert!((mass - target).abs() <= 1e-12 * target, "mass {mass} vs {target}");
        for v in b.diameters(&x) {
            assert!(
                v >= lo - 1e-15 && v <= hi + 1e-15,
                "node diameter {v} outside [{lo}, {hi}]"
            );
        }
        assert!(
            x.iter().any(|&v| v > hi),
            "control points may lie outside the bounds: {x:?}"
        );
    }

    /// Raising the mass with nodes already at d_max moves only the others.
    #[test]
    fn restoration_holds_nodes_at_a_bound() {
        for p in [
            Parametrization::Nodal,
            Parametrization::Linear,
            Parametrization::Bspline(5),
        ] {
            let d = design(p);
            let b = &d.blocks[0];
            let hi = d.settings.diameter_max_m;
            // A start below the target mass, touching d_max at the root.
            let nodes = b.basis.nrows();
            let start: Vec<f64> = (0..nodes)
                .map(|j| hi - 0.006 * j as f64 / (nodes - 1) as f64)
                .collect();
            let mut x = d.settings.parametrization.fit(&start);
            d.restore_masses(&mut x).unwrap();
            let target = d.mass_targets[0].0;
            assert!((d.masses(&x)[0] - target).abs() <= 1e-12 * target, "{p:?}");
            assert!(
                d.bound_violation_m(&x) <= 1e-15,
                "{p:?}: {}",
                d.bound_violation_m(&x)
            );
        }
    }
}
