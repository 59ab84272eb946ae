//! Newmark integration in physical coordinates with one profile Cholesky
//! factor of the effective matrix, for models too large for a full modal
//! basis. The same scheme as [`super::ModalNewmark`] (Newmark 1959; Hughes
//! §9.1), step by step:
//!
//! ```text
//! predictor  q̃ = q + Δt q̇ + Δt²(½ − β) q̈,   ṽ = q̇ + Δt (1 − γ) q̈
//! solve      (M + γΔt C + βΔt² K) q̈' = F(t + Δt) − C ṽ − K q̃
//! corrector  q' = q̃ + βΔt² q̈',              q̇' = ṽ + γΔt q̈'
//! ```
//!
//! With C = αM + β_R K + D (D: the servo dampers k_d on their θ_k, which
//! make C non-proportional) the effective matrix is (1 + γΔtα) M +
//! (γΔtβ_R + βΔt²) K + γΔt D: one factorization per run in the profile of
//! M, and a step costs four profile products and two solves (one refinement
//! step, see `solve_refined`), O(DOFs · border). This integrator is exact
//! to the scheme for any damping, so it runs whenever D ≠ 0.

use super::actuation::{ActuatorInputs, Loads};
use super::response::{SimulationError, Stepper};
use super::settings::Simulation;
use crate::model::{Model, ProfileCholesky};

/// A Newmark integrator on M, K and C (Rayleigh plus servo dampers) directly.
#[derive(Debug, Clone)]
pub struct DirectNewmark<'a> {
    model: &'a Model,
    loads: &'a Loads<'a>,
    factor: ProfileCholesky,
    /// S = c_M M + c_K K: (1 + γΔtα, γΔtβ_R + βΔt²).
    effective: (f64, f64),
    alpha: f64,
    beta_rayleigh: f64,
    /// The servo dampers (index of θ_k, k_d).
    dampers: Vec<(usize, f64)>,
    dt: f64,
    beta: f64,
    gamma: f64,
    step: usize,
    /// The actuator inputs at the current step's time.
    inputs: ActuatorInputs,
    pub q: Vec<f64>,
    pub v: Vec<f64>,
    pub a: Vec<f64>,
}

impl<'a> DirectNewmark<'a> {
    /// Starts at q(0) = q0, q̇(0) = v0; an error when the effective matrix
    /// is not positive definite, or M is not and the start needs it.
    pub fn new(
        model: &'a Model,
        loads: &'a Loads<'a>,
        sim: &Simulation,
        q0: &[f64],
        v0: &[f64],
    ) -> Result<Self, SimulationError> {
        let (dt, beta, gamma) = (sim.time_step_s, sim.newmark.beta, sim.newmark.gamma);
        let (alpha, beta_rayleigh) = (sim.rayleigh.alpha, sim.rayleigh.beta);
        let effective = (
            1.0 + gamma * dt * alpha,
            gamma * dt * beta_rayleigh + beta * dt * dt,
        );
        let dampers = model.servo_damping();
        let mut s_matrix = model.mass.combine(effective.0, &model.stiffness, effective.1);
        for &(i, kd) in &dampers {
            s_matrix.add(i, i, gamma * dt * kd);
        }
        let factor = s_matrix.cholesky().ok_or(SimulationError::EffectiveMatrix)?;
        let mut s = Self {
            model,
            loads,
            factor,
            effective,
            alpha,
            beta_rayleigh,
            dampers,
            dt,
            beta,
            gamma,
            step: 0,
            inputs: ActuatorInputs::default(),
            q: q0.to_vec(),
            v: v0.to_vec(),
            a: vec![0.0; q0.len()],
        };
        // Consistent start: M q̈₀ = F(0) − C q̇₀ − K q₀. At rest in the
        // static equilibrium (or at rest without gravity) K q₀ = F_g + the
        // feed-forward's hold exactly, so only the actuators' forces at
        // t = 0 less that hold remain (the sum would leave the equilibrium
        // solve's roundoff); zero without a force at t = 0 (a sine, a
        // servo's hold), and M is then not factored, as it may not factor
        // where S does.
        let (q, v) = (s.q.clone(), s.v.clone());
        let resting = v.iter().all(|&x| x == 0.0)
            && loads
                .equilibrium()
                .map_or(q.iter().all(|&x| x == 0.0), |e| e == q.as_slice());
        let rhs = if resting {
            let mut f = vec![0.0; q.len()];
            s.add_actuator_forces(0.0, &mut f);
            f.iter_mut().zip(loads.gravity_hold()).for_each(|(f, h)| *f -= h);
            f
        } else {
            s.residual_force(0.0, &q, &v)
        };
        if rhs.iter().any(|&f| f != 0.0) {
            s.a = model
                .mass
                .cholesky()
                .ok_or(SimulationError::MassMatrix)?
                .solve(&rhs);
        }
        Ok(s)
    }

    /// F(t) − C v − K q = F − M(α v) − K(β_R v + q), F the actuator forces
    /// on the θ_k and gravity's F_g; keeps the actuator inputs at t.
    fn residual_force(&mut self, t: f64, q: &[f64], v: &[f64]) -> Vec<f64> {
        let av: Vec<f64> = v.iter().map(|x| self.alpha * x).collect();
        let kq: Vec<f64> = v.iter().zip(q).map(|(x, y)| self.beta_rayleigh * x + y).collect();
        let (m, k) = (self.model.mass.mul(&av), self.model.stiffness.mul(&kq));
        let mut f: Vec<f64> = m.iter().zip(&k).map(|(a, b)| -a - b).collect();
        if let Some((_, weight)) = self.loads.gravity() {
            f.iter_mut().zip(weight).for_each(|(f, w)| *f += w);
        }
        for &(i, kd) in &self.dampers {
            f[i] -= kd * v[i];
        }
        self.add_actuator_forces(t, &mut f);
        f
    }

    /// f += the actuator forces f_k(t) on the θ_k; keeps the actuator
    /// inputs at t.
    fn add_actuator_forces(&mut self, t: f64, f: &mut [f64]) {
        let mut forces = vec![0.0; self.model.dofs.theta.len()];
        self.loads.inputs(t, &mut self.inputs);
        self.loads.forces(&self.inputs, &mut forces);
        for (theta, tau) in self.model.dofs.theta.iter().zip(forces) {
            if let Some(i) = theta {
                f[*i] += tau;
            }
        }
    }
}

impl DirectNewmark<'_> {
    /// S⁻¹ r with one step of iterative refinement (a += S⁻¹(r − S a)).
    ///
    /// Needed on fine meshes: for ωΔt ≫ 1 the average-acceleration
    /// amplification matrix is nearly defective at −1, so the forward error
    /// of a plain solve with S (condition ~βΔt²λ_max, 1e8 at 1000 elements
    /// per link and Δt = 1e-4) moves its eigenvalues off the unit circle
    /// and the response grows exponentially (the paper arm blew up after
    /// 2.5 s that way). One refinement step brings the error to roundoff.
    fn solve_refined(&self, r: &[f64]) -> Vec<f64> {
        let mut a = self.factor.solve(r);
        let (m, k) = (self.model.mass.mul(&a), self.model.stiffness.mul(&a));
        let (cm, ck) = self.effective;
        let mut residual: Vec<f64> = (0..r.len()).map(|i| r[i] - cm * m[i] - ck * k[i]).collect();
        for &(i, kd) in &self.dampers {
            residual[i] -= self.gamma * self.dt * kd * a[i];
        }
        for (ai, d) in a.iter_mut().zip(self.factor.solve(&residual)) {
            *ai += d;
        }
        a
    }
}

impl Stepper for DirectNewmark<'_> {
    fn advance(&mut self) {
        self.step += 1;
        let (dt, b, g) = (self.dt, self.beta, self.gamma);
        let qp: Vec<f64> = (0..self.q.len())
            .map(|i| self.q[i] + dt * self.v[i] + dt * dt * (0.5 - b) * self.a[i])
            .collect();
        let vp: Vec<f64> = (0..self.q.len())
            .map(|i| self.v[i] + dt * (1.0 - g) * self.a[i])
            .collect();
        let t = self.time_s();
        let rhs = self.residual_force(t, &qp, &vp);
        self.a = self.solve_refined(&rhs);
        for i in 0..self.q.len() {
            self.q[i] = qp[i] + b * dt * dt * self.a[i];
            self.v[i] = vp[i] + g * dt * self.a[i];
        }
    }

    fn time_s(&self) -> f64 {
        self.step as f64 * self.dt
    }

    fn state(&self) -> &[f64] {
        &self.q
    }

    fn velocity(&self) -> &[f64] {
        &self.v
    }

    fn acceleration(&self) -> &[f64] {
        &self.a
    }

    fn inputs(&self) -> &ActuatorInputs {
        &self.inputs
    }
}
