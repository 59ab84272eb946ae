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

use nalgebra::DMatrix;

use super::modal::ModalBasis;
use super::settings::Simulation;
use super::torque::TorqueProfile;
use crate::model::{Model, SparseRow};

/// Steps between two calls of the progress callback.
pub const PROGRESS_EVERY: usize = 1000;

/// Time histories of the outputs of interest (SPEC §1, §5 `response.csv`).
#[derive(Debug, Clone, PartialEq)]
pub struct Response {
    pub time_s: Vec<f64>,
    /// θ_k(t), one history per actuator.
    pub theta_rad: Vec<Vec<f64>>,
    /// w_k(L_k, t) in link k's moving frame, one history per link.
    pub tip_m: Vec<Vec<f64>>,
    /// Absolute lateral position of the arm's tip, Y_N(t).
    pub y_tip_m: Vec<f64>,
    /// End of the excitation window: the latest T_e of all actuators.
    pub excitation_end_s: f64,
}

/// A Newmark integrator in modal coordinates, stepping one Δt at a time.
#[derive(Debug, Clone)]
pub struct ModalNewmark<'a> {
    basis: &'a ModalBasis,
    torques: &'a [TorqueProfile],
    /// Φ rows of each θ_k (None for a clamped hub): f = Σ_k τ_k Φ[θ_k, :].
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
}

impl<'a> ModalNewmark<'a> {
    /// Starts at q(0) = q0, q̇(0) = v0 (physical coordinates).
    pub fn new(
        model: &Model,
        basis: &'a ModalBasis,
        torques: &'a [TorqueProfile],
        sim: &Simulation,
        q0: &[f64],
        v0: &[f64],
    ) -> Self {
        let n = basis.eigenvalues.len();
        let phi = &basis.vectors;
        let actuator_rows = model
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
        let mut s = Self {
            basis,
            torques,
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
        };
        s.modal_force(0.0);
        for i in 0..n {
            let l = basis.eigenvalues[i];
            s.eta_ddot[i] = s.force[i] - s.damping[i] * s.eta_dot[i] - l * s.eta[i];
        }
        s
    }

    pub fn time_s(&self) -> f64 {
        self.step as f64 * self.dt
    }

    /// f = Φᵀ F(t), F = τ_k on θ_k.
    fn modal_force(&mut self, t: f64) {
        self.force.iter_mut().for_each(|f| *f = 0.0);
        for (row, profile) in self.actuator_rows.iter().zip(self.torques) {
            let (Some(row), tau) = (row, profile.torque_nm(t)) else {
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
        let (dt, b, g) = (self.dt, self.beta, self.gamma);
        for i in 0..self.eta.len() {
            let eta_p = self.eta[i] + dt * self.eta_dot[i] + dt * dt * (0.5 - b) * self.eta_ddot[i];
            let v_p = self.eta_dot[i] + dt * (1.0 - g) * self.eta_ddot[i];
            let a = (self.force[i] - self.damping[i] * v_p - self.basis.eigenvalues[i] * eta_p)
                * self.inverse_effective[i];
            self.eta[i] = eta_p + b * dt * dt * a;
            self.eta_dot[i] = v_p + g * dt * a;
            self.eta_ddot[i] = a;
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

/// The outputs as rows over modal coordinates: O = R Φ for each output row R.
fn output_rows(model: &Model, basis: &ModalBasis) -> DMatrix<f64> {
    let mut rows: Vec<SparseRow> = Vec::new();
    for theta in &model.dofs.theta {
        rows.push(theta.map(|i| vec![(i, 1.0)]).unwrap_or_default());
    }
    for k in 0..model.arm.links.len() {
        rows.push(vec![(model.dofs.tip_deflection(k), 1.0)]);
    }
    rows.push(
        model
            .kinematics
            .tip_position
            .last()
            .expect("an arm has links")
            .clone(),
    );
    let n = basis.eigenvalues.len();
    let mut out = DMatrix::zeros(rows.len(), n);
    for (r, row) in rows.iter().enumerate() {
        for &(i, c) in row {
            for j in 0..n {
                out[(r, j)] += c * basis.vectors[(i, j)];
            }
        }
    }
    out
}

/// Integrates from rest over the simulation window and records the outputs
/// at every step. `progress(done, total)` is called every [`PROGRESS_EVERY`] steps.
pub fn simulate(
    model: &Model,
    basis: &ModalBasis,
    torques: &[TorqueProfile],
    sim: &Simulation,
    progress: &mut dyn FnMut(usize, usize),
) -> Response {
    let n = model.len();
    let zero = vec![0.0; n];
    let mut integrator = ModalNewmark::new(model, basis, torques, sim, &zero, &zero);
    let outputs = output_rows(model, basis);
    let links = model.arm.links.len();
    let steps = sim.steps();
    let mut response = Response {
        time_s: Vec::with_capacity(steps + 1),
        theta_rad: vec![Vec::with_capacity(steps + 1); links],
        tip_m: vec![Vec::with_capacity(steps + 1); links],
        y_tip_m: Vec::with_capacity(steps + 1),
        excitation_end_s: torques.iter().map(TorqueProfile::end_s).fold(0.0, f64::max),
    };
    // Row-major copy: each output is one contiguous dot product per step.
    let n_modes = outputs.ncols();
    let outputs: Vec<f64> = outputs.transpose().iter().copied().collect();
    let mut values = vec![0.0; outputs.len() / n_modes.max(1)];
    for step in 0..=steps {
        if step > 0 {
            integrator.advance();
        }
        for (v, row) in values.iter_mut().zip(outputs.chunks_exact(n_modes)) {
            *v = row.iter().zip(&integrator.eta).map(|(o, e)| o * e).sum();
        }
        response.time_s.push(integrator.time_s());
        for k in 0..links {
            response.theta_rad[k].push(values[k]);
            response.tip_m[k].push(values[links + k]);
        }
        response.y_tip_m.push(values[2 * links]);
        if step % PROGRESS_EVERY == 0 {
            progress(step, steps);
        }
    }
    response
}
