//! The nonlinear model's static equilibria under gravity, by relaxed
//! fixed-point iterations on K (docs/model.md, "The nonlinear model"):
//! K q + Q_g(q) = F(0) − τ(0), where a run starts, and the one at the
//! inputs of a later time, where it settles once they stay constant.

use super::{NEWTON_FLOOR, NewtonNewmark, q_size};
use crate::analysis::Loads;
use crate::analysis::response::SimulationError;
use crate::analysis::settings::Simulation;
use crate::model::Model;

/// Iterations allowed to the start's static equilibrium under gravity. At
/// ω = 1 they take a few; each halving of ω adds about 1/ω more for the
/// modes the weight barely couples (factor 1 − ω per iteration).
const SETTLE_ITERATIONS: usize = 2_000;
/// The smallest relaxation tried: it attracts equilibria with μ up to
/// 2 / ω − 1 ≈ 500 (drives 500 times softer than the weight's moments
/// change with the angles).
const SMALLEST_RELAXATION: f64 = 1.0 / 256.0;

/// The smallest step of [`NewtonNewmark::settle`] so far: its energy sᵀKs
/// and scaled size, the iterate it was taken from and its plain next.
struct SettleStep {
    energy: f64,
    change: f64,
    from: Vec<f64>,
    to: Vec<f64>,
}

/// Each tip's deflection w_k(L_k) in the static equilibrium under gravity
/// at the actuators' inputs of time `at_s` (the references there, held;
/// the applied torques left out): where the arm comes to rest once its
/// moves and torques have ended, found from the start's equilibrium.
/// `None` without gravity or with a free actuator (no equilibrium).
pub fn settled_tips_m(
    model: &Model,
    loads: &Loads<'_>,
    sim: &Simulation,
    at_s: f64,
) -> Result<Option<Vec<f64>>, SimulationError> {
    let g_m_s2 = loads.gravity().map_or(0.0, |(g, _)| g);
    if g_m_s2 <= 0.0 || !model.rigid_coordinates().is_empty() {
        return Ok(None);
    }
    let mut s = NewtonNewmark::new(model, loads, sim, g_m_s2)?;
    s.settle_at(at_s)?;
    let tips = (0..model.arm.links.len()).map(|k| s.q[model.dofs.tip_deflection(k)]);
    Ok(Some(tips.collect()))
}

impl NewtonNewmark<'_> {
    /// Moves q to the static equilibrium K q + Q_g(q) = F(t) − τ(t) (the
    /// applied torques left out, as in the linear model) when every
    /// actuator holds (K regular): relaxed fixed-point iterations
    /// q ← q + ω (K⁻¹ (F − Q_g(q)) − q). Near an equilibrium the plain step
    /// (ω = 1) multiplies each error mode by −μ, μ an eigenvalue of
    /// K⁻¹ ∂Q_g/∂q, the relaxed one by 1 − ω (1 + μ): a stable equilibrium
    /// (K + ∂Q_g/∂q positive definite, every 1 + μ > 0) attracts for every
    /// ω < 2 / (1 + μ_max), and an unstable one repels for every ω. So ω
    /// starts at 1 (drives far stiffer than the weight's moments change with
    /// the angles: μ ≈ 0) and is halved, back at the best iterate, whenever
    /// the step's energy grows (soft drives whose arm hangs: μ > 1).
    pub(super) fn settle_at(&mut self, t: f64) -> Result<(), SimulationError> {
        let model = self.motion.model;
        let Some(k) = model.stiffness.cholesky() else {
            return Ok(());
        };
        let n = model.len();
        let zero = vec![0.0; n];
        let mut f = self.actuator_forces(t);
        for (k, theta) in model.dofs.theta.iter().enumerate() {
            if let Some(i) = theta {
                f[*i] -= self.loads.applied_nm(k, t);
            }
        }
        let tolerance = |q: &[f64], scale: &[f64]| NEWTON_FLOOR.max(1e-12 * q_size(q, scale));
        let (mut omega, mut previous) = (1.0, f64::INFINITY);
        // The step s is measured by its energy sᵀ K s = sᵀ (F − Q_g − K q),
        // the norm in which the relaxed map contracts (K⁻¹ ∂Q_g/∂q is
        // self-adjoint in it).
        let mut best = SettleStep {
            energy: f64::INFINITY,
            change: f64::INFINITY,
            from: self.q.clone(),
            to: self.q.clone(),
        };
        let mut iterations = 0;
        while iterations < SETTLE_ITERATIONS {
            iterations += 1;
            self.motion
                .evaluate(&self.q, &zero, &zero, self.g_m_s2, &mut self.state);
            self.motion.inertia(&self.state, &mut self.inertia);
            let rhs: Vec<f64> = (0..n).map(|i| f[i] - self.inertia.forces[i]).collect();
            let next = k.solve(&rhs);
            let change = (0..n)
                .map(|i| ((next[i] - self.q[i]) / self.scale[i]).abs())
                .fold(0.0, f64::max);
            if change <= tolerance(&next, &self.scale) {
                self.q = next;
                return Ok(());
            }
            let kq = model.stiffness.mul(&self.q);
            let energy: f64 = (0..n).map(|i| (next[i] - self.q[i]) * (rhs[i] - kq[i])).sum();
            if energy < best.energy {
                best = SettleStep {
                    energy,
                    change,
                    from: self.q.clone(),
                    to: next.clone(),
                };
            } else if energy >= previous || energy.is_nan() {
                // A step that grows (or overflows): a smaller relaxation of
                // the best iterate's step.
                if omega <= SMALLEST_RELAXATION {
                    break;
                }
                omega *= 0.5;
                previous = best.energy;
                for ((q, a), b) in self.q.iter_mut().zip(&best.from).zip(&best.to) {
                    *q = a + omega * (b - a);
                }
                continue;
            }
            previous = energy;
            for (q, x) in self.q.iter_mut().zip(&next) {
                *q += omega * (x - *q);
            }
        }
        Err(SimulationError::Equilibrium {
            iterations,
            change: best.change,
            tolerance: tolerance(&best.from, &self.scale),
        })
    }
}
