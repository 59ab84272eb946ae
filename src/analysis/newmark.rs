//! Newmark integration of M q̈ + C q̇ + K q = F(t) (Newmark 1959; Hughes,
//! *The Finite Element Method*, §9.1) in modal coordinates.
//!
//! With q = Φ η, Φᵀ M Φ = I, Φᵀ K Φ = Λ and Rayleigh C = αM + βK, the
//! system splits into scalar equations η̈_i + c_i η̇_i + λ_i η_i = f_i(t),
//! c_i = α + β λ_i, f = Φᵀ F. Newmark's scheme is linear and Φ is fixed, so
//! applying it to each η_i gives exactly the physical-coordinate Newmark
//! result (up to roundoff) while a step costs O(n · actuators + n · outputs)
//! instead of a triangular solve with the effective matrix. The
//! "effective matrix" of mode i is the scalar 1 + γΔt c_i + βΔt² λ_i,
//! formed once per run. Per step, for every mode:
//!
//! ```text
//! predictor  η̃ = η + Δt η̇ + Δt²(½ − β) η̈,   ṽ = η̇ + Δt (1 − γ) η̈
//! solve      η̈' = (f(t + Δt) − c ṽ − λ η̃) / (1 + γΔt c + βΔt² λ)
//! corrector  η' = η̃ + βΔt² η̈',              η̇' = ṽ + γΔt η̈'
//! ```
//!
//! The initial acceleration is consistent: η̈₀ = f(0) − c η̇₀ − λ η₀.
//!
//! Servo dampers k_d on θ_k make the modal damping C̃ = ΦᵀCΦ = diag(c) +
//! U Uᵀ, U_ij = √k_dj Φ[θ_j, i]: diagonal plus a rank-r coupling (r ≤ the
//! number of servos). The modal equations then stay coupled — exactly, as
//! the physical ones are — and each step's effective system
//! (diag(e) + γΔt U Uᵀ) η̈' = r is solved by the Sherman–Morrison–Woodbury
//! formula with the r × r capacitance (I/γΔt + Uᵀ diag(e)⁻¹ U)⁻¹ formed
//! once: O(n r) per step.

use super::actuation::{ActuatorInputs, Loads};
use super::modal::ModalBasis;
use super::settings::Simulation;
use crate::model::Model;

/// A Newmark integrator in modal coordinates, stepping one Δt at a time.
#[derive(Debug, Clone)]
pub struct ModalNewmark<'a> {
    basis: &'a ModalBasis,
    loads: &'a Loads<'a>,
    /// Φ rows of each θ_k (None for a removed θ_k): f = Σ_k f_k Φ[θ_k, :].
    actuator_rows: Vec<Option<Vec<f64>>>,
    damping: Vec<f64>,
    inverse_effective: Vec<f64>,
    dt: f64,
    beta: f64,
    gamma: f64,
    step: usize,
    pub eta: Vec<f64>,
    pub eta_dot: Vec<f64>,
    pub eta_ddot: Vec<f64>,
    force: Vec<f64>,
    /// The actuator inputs at the current step's time, and f_k per actuator.
    inputs: ActuatorInputs,
    actuator: Vec<f64>,
    /// The servo dampers' coupling, when there are any.
    coupling: Option<Coupling>,
    /// Φᵀ F_g, the modal force of gravity (constant).
    gravity: Option<Vec<f64>>,
}

/// C̃ = diag(c) + U Uᵀ and the Woodbury pieces of the step's solve.
#[derive(Debug, Clone)]
struct Coupling {
    /// U, one column per damper (n values each).
    u: Vec<Vec<f64>>,
    /// W = diag(e)⁻¹ U, column by column.
    w: Vec<Vec<f64>>,
    /// (I/γΔt + Uᵀ W)⁻¹, r × r.
    capacitance: nalgebra::DMatrix<f64>,
}

impl<'a> ModalNewmark<'a> {
    /// Starts at q(0) = q0, q̇(0) = v0 (physical coordinates).
    pub fn new(
        model: &Model,
        basis: &'a ModalBasis,
        loads: &'a Loads<'a>,
        sim: &Simulation,
        q0: &[f64],
        v0: &[f64],
    ) -> Self {
        let n = basis.eigenvalues.len();
        let phi = &basis.vectors;
        let actuator_rows: Vec<Option<Vec<f64>>> = model
            .dofs
            .theta
            .iter()
            .map(|t| t.map(|i| phi.row(i).iter().copied().collect()))
            .collect();
        let (dt, beta, gamma) = (sim.time_step_s, sim.newmark.beta, sim.newmark.gamma);
        let damping: Vec<f64> = basis
            .eigenvalues
            .iter()
            .map(|&l| sim.rayleigh.alpha + sim.rayleigh.beta * l)
            .collect();
        let inverse_effective = basis
            .eigenvalues
            .iter()
            .zip(&damping)
            .map(|(&l, &c)| 1.0 / (1.0 + gamma * dt * c + beta * dt * dt * l))
            .collect();
        // η = Φᵀ M q: the modal coordinates of a physical state.
        let to_modal = |q: &[f64]| -> Vec<f64> {
            let mq = nalgebra::DVector::from_vec(model.mass.mul(q));
            (phi.transpose() * mq).iter().copied().collect()
        };
        let actuators = actuator_rows.len();
        let dampers = model.servo_damping();
        let coupling = (!dampers.is_empty()).then(|| {
            let u: Vec<Vec<f64>> = dampers
                .iter()
                .map(|&(i, kd)| phi.row(i).iter().map(|v| kd.sqrt() * v).collect())
                .collect();
            let w: Vec<Vec<f64>> = u
                .iter()
                .map(|col| col.iter().zip(&inverse_effective).map(|(a, b)| a * b).collect())
                .collect();
            let r = u.len();
            let small = nalgebra::DMatrix::from_fn(r, r, |a, b| {
                let dot: f64 = u[a].iter().zip(&w[b]).map(|(x, y)| x * y).sum();
                dot + if a == b { 1.0 / (gamma * dt) } else { 0.0 }
            });
            // Symmetric positive definite (diag(e) > 0): Cholesky cannot fail
            // on finite numbers; on non-finite ones the NaNs reach the
            // outputs, which the driver refuses.
            let capacitance = small
                .cholesky()
                .map(|c| c.inverse())
                .unwrap_or_else(|| nalgebra::DMatrix::from_element(r, r, f64::NAN));
            Coupling { u, w, capacitance }
        });
        let mut s = Self {
            basis,
            loads,
            actuator_rows,
            damping,
            inverse_effective,
            dt,
            beta,
            gamma,
            step: 0,
            eta: to_modal(q0),
            eta_dot: to_modal(v0),
            eta_ddot: vec![0.0; n],
            force: vec![0.0; n],
            inputs: ActuatorInputs::default(),
            actuator: vec![0.0; actuators],
            coupling,
            gravity: loads.gravity().map(|(_, f)| {
                (phi.transpose() * nalgebra::DVector::from_column_slice(f))
                    .iter()
                    .copied()
                    .collect()
            }),
        };
        s.modal_force(0.0);
        let coupled = s.coupled_damping(&s.eta_dot);
        for (i, ci) in coupled.iter().enumerate() {
            let l = basis.eigenvalues[i];
            s.eta_ddot[i] = s.force[i] - s.damping[i] * s.eta_dot[i] - ci - l * s.eta[i];
        }
        s
    }

    /// U Uᵀ v: the servo dampers' part of C̃ v (zeros without dampers).
    fn coupled_damping(&self, v: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; v.len()];
        if let Some(c) = &self.coupling {
            for col in &c.u {
                let dot: f64 = col.iter().zip(v).map(|(a, b)| a * b).sum();
                out.iter_mut().zip(col).for_each(|(o, x)| *o += dot * x);
            }
        }
        out
    }

    pub fn time_s(&self) -> f64 {
        self.step as f64 * self.dt
    }

    /// f = Φᵀ F(t), F = f_k on θ_k plus gravity.
    fn modal_force(&mut self, t: f64) {
        match &self.gravity {
            Some(g) => self.force.copy_from_slice(g),
            None => self.force.iter_mut().for_each(|f| *f = 0.0),
        }
        self.loads.inputs(t, &mut self.inputs);
        self.loads.forces(&self.inputs, &mut self.actuator);
        for (row, &tau) in self.actuator_rows.iter().zip(&self.actuator) {
            let Some(row) = row else {
                continue;
            };
            if tau != 0.0 {
                self.force.iter_mut().zip(row).for_each(|(f, r)| *f += tau * r);
            }
        }
    }

    /// Advances one step.
    pub fn advance(&mut self) {
        self.step += 1;
        self.modal_force(self.time_s());
        if self.coupling.is_some() {
            self.advance_coupled();
            return;
        }
        let (dt, b, g) = (self.dt, self.beta, self.gamma);
        // The same products as in the formulas above, grouped once per run.
        let products = [dt, dt * dt * (0.5 - b), dt * (1.0 - g), b * dt * dt, g * dt];
        let modes = [
            &self.force[..],
            &self.damping,
            &self.basis.eigenvalues,
            &self.inverse_effective,
        ];
        step_uncoupled(
            &mut self.eta,
            &mut self.eta_dot,
            &mut self.eta_ddot,
            modes,
            products,
        );
    }

    /// A step with the servo dampers' coupling: the same predictor and
    /// corrector, the effective system solved by Woodbury's formula.
    fn advance_coupled(&mut self) {
        let (dt, b, g) = (self.dt, self.beta, self.gamma);
        let n = self.eta.len();
        let eta_p: Vec<f64> = (0..n)
            .map(|i| self.eta[i] + dt * self.eta_dot[i] + dt * dt * (0.5 - b) * self.eta_ddot[i])
            .collect();
        let v_p: Vec<f64> = (0..n)
            .map(|i| self.eta_dot[i] + dt * (1.0 - g) * self.eta_ddot[i])
            .collect();
        let coupled = self.coupled_damping(&v_p);
        // y = diag(e)⁻¹ r, r = f − c ṽ − U Uᵀ ṽ − λ η̃.
        let mut a: Vec<f64> = (0..n)
            .map(|i| {
                (self.force[i] - self.damping[i] * v_p[i] - coupled[i] - self.basis.eigenvalues[i] * eta_p[i])
                    * self.inverse_effective[i]
            })
            .collect();
        if let Some(c) = &self.coupling {
            let z: Vec<f64> =
                c.u.iter()
                    .map(|col| col.iter().zip(&a).map(|(x, y)| x * y).sum())
                    .collect();
            let z = &c.capacitance * nalgebra::DVector::from_vec(z);
            for (col, zj) in c.w.iter().zip(z.iter()) {
                a.iter_mut().zip(col).for_each(|(ai, wi)| *ai -= wi * zj);
            }
        }
        for i in 0..n {
            self.eta[i] = eta_p[i] + b * dt * dt * a[i];
            self.eta_dot[i] = v_p[i] + g * dt * a[i];
            self.eta_ddot[i] = a[i];
        }
    }

    /// The physical state (q, q̇) = (Φ η, Φ η̇).
    pub fn physical_state(&self) -> (Vec<f64>, Vec<f64>) {
        let phi = &self.basis.vectors;
        let q = phi * nalgebra::DVector::from_column_slice(&self.eta);
        let v = phi * nalgebra::DVector::from_column_slice(&self.eta_dot);
        (q.iter().copied().collect(), v.iter().copied().collect())
    }
}

/// One step of uncoupled modes η, η̇, η̈, given `modes` = (f, c, λ, 1/e) per
/// mode and `products` = (Δt, Δt²(½ − β), Δt(1 − γ), βΔt², γΔt). The state is three
/// exclusive borrows, which the compiler knows do not overlap anything: the
/// loop vectorizes without run-time overlap checks.
fn step_uncoupled(
    eta: &mut [f64],
    eta_dot: &mut [f64],
    eta_ddot: &mut [f64],
    modes: [&[f64]; 4],
    products: [f64; 5],
) {
    let n = eta.len();
    let (eta_dot, eta_ddot) = (&mut eta_dot[..n], &mut eta_ddot[..n]);
    let [f, damping, lambda, inverse] = modes.map(|m| &m[..n]);
    let [dt, c_eta, c_v, c_a, c_va] = products;
    for i in 0..n {
        let eta_p = eta[i] + dt * eta_dot[i] + c_eta * eta_ddot[i];
        let v_p = eta_dot[i] + c_v * eta_ddot[i];
        let a = (f[i] - damping[i] * v_p - lambda[i] * eta_p) * inverse[i];
        eta[i] = eta_p + c_a * a;
        eta_dot[i] = v_p + c_va * a;
        eta_ddot[i] = a;
    }
}

impl super::response::Stepper for ModalNewmark<'_> {
    fn advance(&mut self) {
        ModalNewmark::advance(self);
    }

    fn time_s(&self) -> f64 {
        ModalNewmark::time_s(self)
    }

    fn state(&self) -> &[f64] {
        &self.eta
    }

    fn velocity(&self) -> &[f64] {
        &self.eta_dot
    }

    fn acceleration(&self) -> &[f64] {
        &self.eta_ddot
    }

    fn inputs(&self) -> &ActuatorInputs {
        &self.inputs
    }
}
