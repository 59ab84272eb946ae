//! Time integration of the nonlinear model ([`crate::model::Motion`],
//! docs/model.md, "The nonlinear model"): Newmark's scheme with Newton
//! iterations on the end-of-step acceleration.
//!
//! ```text
//! predictor  q̃ = q + Δt q̇ + Δt²(½ − β) q̈,   ṽ = q̇ + Δt (1 − γ) q̈
//! unknown    q̈'  with  q' = q̃ + βΔt² q̈',  q̇' = ṽ + γΔt q̈'
//! residual   r = Q(q', q̇', q̈') + C q̇' + K q' − F(t + Δt)
//! iteration  q̈' ← q̈' − S⁻¹ r,   S = M_t + γΔt C + βΔt² K
//! ```
//!
//! Q is the inertia of the exact kinematics (Coriolis, centripetal and
//! foreshortening terms included), C = α M₀ + β_R K + the servo dampers
//! (M₀ the mass matrix at the pose), F the actuator forces. S is a chord
//! matrix: M_t is the mass matrix at the frames of the last refresh, to
//! first order in the deflections, factored in the fill-free profile, and
//! refreshed when a joint has turned by [`TANGENT_REFRESH_RAD`] since or an
//! iteration converged slowly. The terms S leaves out (the rate-dependent
//! ones, O(Δt φ̇), and the deflection-dependent mass, O(w')) only slow
//! the convergence, and where they slow it much (deflections of several
//! per cent) Anderson's acceleration ([`super::anderson`]) takes over. A
//! step is accepted once its correction is below [`NEWTON_TOLERANCE`].

mod settle;

pub use settle::settled_tips_m;

use super::actuation::Loads;
use super::anderson::Anderson;
use super::response::{Sample, SimulationError, brake_rows};
use super::settings::Simulation;
use crate::model::{Drive, Inertia, Model, Motion, MotionState, ProfileCholesky};

/// Newton stops when the correction of the end-of-step acceleration is
/// below this share of the acceleration itself (max norms, angles and
/// slopes per 1 rad, deflections per link length). An error δq̈ leaves
/// γΔt δq̈ in the velocity, so a run's accumulated error stays at this
/// share of its velocity changes: about 1e-9 of the response for the
/// seed's runs, below what the time step resolves.
pub const NEWTON_TOLERANCE: f64 = 1e-8;

/// … or when the displacement correction βΔt² δq̈ is below this share of
/// max(1, |q|) (q per 1 rad or a link length; a step that barely
/// accelerates, or a hub that has turned many times): roundoff.
pub const NEWTON_FLOOR: f64 = 1e-14;

/// Iterations per step before the step is declared failed.
pub const NEWTON_MAX_ITERATIONS: usize = 40;

/// Joint rotation since the chord matrix was factored beyond which it is
/// refactored (the coupling terms vary as the cosines and sines of the joint angles: 2 % at 0.02 rad).
pub const TANGENT_REFRESH_RAD: f64 = 0.02;

/// Iterates Anderson's acceleration remembers (the chord leaves out a few
/// coupling vectors per link).
const ANDERSON_DEPTH: usize = 6;

/// A chord iteration contracting by less than this per step is left to
/// Anderson's acceleration.
const FAST_CONTRACTION: f64 = 0.05;

/// Growth of a correction over the smallest of its step beyond which the
/// chord matrix is refactored (and, the second time, the step fails).
const GROWTH: f64 = 1e3;

/// Iterations of one step above which the chord matrix is refactored.
const SLOW_ITERATIONS: usize = 4;
/// Newmark–Newton on the nonlinear model.
pub struct NewtonNewmark<'a> {
    motion: Motion<'a>,
    loads: &'a Loads<'a>,
    g_m_s2: f64,
    dt: f64,
    beta: f64,
    gamma: f64,
    alpha: f64,
    beta_rayleigh: f64,
    dampers: Vec<(usize, f64)>,
    /// K's nonzeros by rows (the residual's K q skips the profile's zeros).
    stiffness: Vec<crate::model::SparseRow>,
    /// Per coordinate: the length its correction is measured against, and
    /// its inverse.
    scale: Vec<f64>,
    inverse_scale: Vec<f64>,
    factor: ProfileCholesky,
    /// The frames' angles the chord matrix was built at.
    factored_at: Vec<f64>,
    step: usize,
    pub q: Vec<f64>,
    pub v: Vec<f64>,
    pub a: Vec<f64>,
    /// The kinematics and inertia of the accepted state.
    pub state: MotionState,
    pub inertia: Inertia,
    /// Servos with rigid feed-forward: the rigid arm's state along the references.
    rigid: Option<(MotionState, Inertia)>,
    /// The feed-forward torques of the current time (zeros without).
    feedforward: Vec<f64>,
    /// Newton iterations and factorizations so far.
    pub iterations: usize,
    pub factorizations: usize,
}

impl<'a> NewtonNewmark<'a> {
    /// Starts at rest: at the pose, or, under gravity `g_m_s2` with every
    /// actuator held, in the nonlinear static equilibrium;
    /// the consistent initial acceleration is solved by the same iteration.
    pub fn new(
        model: &'a Model,
        loads: &'a Loads<'a>,
        sim: &Simulation,
        g_m_s2: f64,
    ) -> Result<Self, SimulationError> {
        let motion = Motion::new(model);
        let n = model.len();
        let scale = coordinate_scales(model);
        let wants_ff = (0..model.arm.links.len()).any(|k| loads.wants_feedforward(k));
        let mut s = Self {
            motion,
            loads,
            g_m_s2,
            dt: sim.time_step_s,
            beta: sim.newmark.beta,
            gamma: sim.newmark.gamma,
            alpha: sim.rayleigh.alpha,
            beta_rayleigh: sim.rayleigh.beta,
            dampers: model.servo_damping(),
            stiffness: model.stiffness.sparse_rows(),
            inverse_scale: scale.iter().map(|s| 1.0 / s).collect(),
            scale,
            factor: model.mass.cholesky().ok_or(SimulationError::MassMatrix)?,
            factored_at: Vec::new(),
            step: 0,
            q: vec![0.0; n],
            v: vec![0.0; n],
            a: vec![0.0; n],
            state: MotionState::default(),
            inertia: Inertia::default(),
            rigid: wants_ff.then(|| (MotionState::default(), Inertia::default())),
            feedforward: vec![0.0; model.arm.links.len()],
            iterations: 0,
            factorizations: 0,
        };
        if g_m_s2 > 0.0 {
            s.settle_at(0.0)?;
        }
        // q̈(0): the same iteration with q and q̇ held (the chord M_t).
        s.refactor(0.0, 0.0)?;
        s.solve(0.0, &s.q.clone(), &s.v.clone(), 0.0, 0.0, s.a.clone())?;
        s.refactor(sim.newmark.gamma * s.dt, sim.newmark.beta * s.dt * s.dt)?;
        Ok(s)
    }

    pub fn time_s(&self) -> f64 {
        self.step as f64 * self.dt
    }

    /// Switches the foreshortening terms (see [`Motion::foreshortening`]).
    pub fn set_foreshortening(&mut self, on: bool) {
        self.motion.foreshortening = on;
    }

    /// The motion model (energies, momentum, positions of a state).
    pub fn motion(&self) -> &Motion<'a> {
        &self.motion
    }

    /// One step of Δt.
    pub fn advance(&mut self) -> Result<(), SimulationError> {
        self.step += 1;
        let (dt, b, g) = (self.dt, self.beta, self.gamma);
        let n = self.q.len();
        let qp: Vec<f64> = (0..n)
            .map(|i| self.q[i] + dt * self.v[i] + dt * dt * (0.5 - b) * self.a[i])
            .collect();
        let vp: Vec<f64> = (0..n).map(|i| self.v[i] + dt * (1.0 - g) * self.a[i]).collect();
        let turned = self
            .state
            .frames
            .iter()
            .zip(&self.factored_at)
            .any(|(f, a)| (f.angle_rad - a).abs() > TANGENT_REFRESH_RAD);
        if turned {
            self.refactor(g * dt, b * dt * dt)?;
        }
        let (t, c_q, c_v) = (self.time_s(), b * dt * dt, g * dt);
        let used = match self.solve(t, &qp, &vp, c_q, c_v, self.a.clone()) {
            Ok(used) => used,
            // A step the iterations lose from the last acceleration: a stiff
            // mode that a step load set ringing, whose predictor turns the
            // frames far beyond where the mode moves. Tried once more from
            // q̈ = −q̈_n, where such a mode's Newmark step lands
            // (q ≈ q_n + Δt q̇_n), on the chord at the step's start.
            Err(first @ (SimulationError::Newton { .. } | SimulationError::Diverged { .. })) => {
                self.refactor(c_v, c_q)?;
                let guess = self.a.iter().map(|x| -x).collect();
                self.solve(t, &qp, &vp, c_q, c_v, guess).map_err(|_| first)?
            }
            Err(e) => return Err(e),
        };
        if used > SLOW_ITERATIONS {
            self.refactor(g * dt, b * dt * dt)?;
        }
        Ok(())
    }

    /// Factors S = M_t + c_v C + c_q K at the current state's frames.
    fn refactor(&mut self, c_v: f64, c_q: f64) -> Result<(), SimulationError> {
        let (q, v, a) = (self.q.clone(), self.v.clone(), self.a.clone());
        self.refactor_at(&q, &v, &a, c_v, c_q)
    }

    /// Factors S at the frames of the state (q, v, a).
    fn refactor_at(
        &mut self,
        q: &[f64],
        v: &[f64],
        a: &[f64],
        c_v: f64,
        c_q: f64,
    ) -> Result<(), SimulationError> {
        let model = self.motion.model;
        if !q.iter().chain(v).all(|x| x.is_finite()) {
            return Err(SimulationError::NonFinite {
                time_s: self.time_s(),
            });
        }
        self.motion.evaluate(q, v, a, self.g_m_s2, &mut self.state);
        let mut s = self.motion.tangent_mass(&self.state);
        s = s.combine(1.0, &model.mass, c_v * self.alpha);
        s = s.combine(1.0, &model.stiffness, c_v * self.beta_rayleigh + c_q);
        for &(i, kd) in &self.dampers {
            s.add(i, i, c_v * kd);
        }
        // S = M_t + … is positive definite at any sensible state.
        let diverged = SimulationError::Diverged {
            time_s: self.time_s(),
            size: q_size(q, &self.scale),
        };
        self.factor = s.cholesky().ok_or(diverged)?;
        self.factored_at = self.state.frames.iter().map(|f| f.angle_rad).collect();
        self.factorizations += 1;
        Ok(())
    }

    /// Newton on q̈ at time t with q = q̃ + c_q q̈, q̇ = ṽ + c_v q̈; returns
    /// the iterations it took. The accepted state is left in q, v, a,
    /// `state` and `inertia`.
    fn solve(
        &mut self,
        t: f64,
        qp: &[f64],
        vp: &[f64],
        c_q: f64,
        c_v: f64,
        guess: Vec<f64>,
    ) -> Result<usize, SimulationError> {
        let model = self.motion.model;
        let n = qp.len();
        let forces = self.actuator_forces(t);
        let mut a = guess;
        let (mut q, mut v) = (vec![0.0; n], vec![0.0; n]);
        let (mut correction, mut previous) = (f64::INFINITY, f64::INFINITY);
        let (mut smallest, mut refreshed, mut done) = (f64::INFINITY, false, 0);
        let mut anderson = Anderson::new(ANDERSON_DEPTH, &self.scale);
        let (mut r, mut kq, mut step) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let (mut delta, mut work) = (vec![0.0; n], Vec::with_capacity(n));
        // At t = 0 (c_q = 0) the correction is measured on q̈ itself, Δt² scaled.
        let c = if c_q > 0.0 {
            c_q
        } else {
            self.beta * self.dt * self.dt
        };
        for iteration in 1..=NEWTON_MAX_ITERATIONS {
            done = iteration;
            for i in 0..n {
                q[i] = qp[i] + c_q * a[i];
                v[i] = vp[i] + c_v * a[i];
                kq[i] = q[i] + self.beta_rayleigh * v[i];
            }
            self.motion.evaluate(&q, &v, &a, self.g_m_s2, &mut self.state);
            self.motion.inertia(&self.state, &mut self.inertia);
            // r = Q + α M₀ v + K (q + β_R v) + D v − F.
            for (ri, row) in r.iter_mut().zip(&self.stiffness) {
                *ri = crate::model::evaluate(row, &kq);
            }
            if self.alpha != 0.0 {
                let av: Vec<f64> = v.iter().map(|x| self.alpha * x).collect();
                for (ri, m) in r.iter_mut().zip(model.mass.mul(&av)) {
                    *ri += m;
                }
            }
            for i in 0..n {
                r[i] += self.inertia.forces[i] - forces[i];
            }
            for &(i, kd) in &self.dampers {
                r[i] += kd * v[i];
            }
            self.factor.solve_into(&r, &mut delta, &mut work);
            // Max norms, per coordinate's scale.
            let (mut largest_delta, mut largest_a) = (0.0f64, 0.0f64);
            for i in 0..n {
                largest_delta = largest_delta.max((delta[i] * self.inverse_scale[i]).abs());
                largest_a = largest_a.max((a[i] * self.inverse_scale[i]).abs());
                step[i] = -delta[i];
            }
            let relative = largest_delta / largest_a;
            correction = c * largest_delta;
            // A correction that overflows: the iteration diverged (the
            // model's own numbers are finite, checked before the run). It is
            // looked for in δ itself: the max norms above skip NaN, and read
            // an all-NaN correction as 0, which was accepted.
            if delta.iter().any(|d| !d.is_finite()) {
                let correction = if correction.is_infinite() {
                    correction
                } else {
                    f64::NAN
                };
                return Err(SimulationError::Newton {
                    time_s: t,
                    iterations: iteration,
                    correction,
                    tolerance: NEWTON_TOLERANCE,
                });
            }
            let floor = NEWTON_FLOOR * q_size(&self.q, &self.scale).max(1.0);
            // Corrections that grow well past the smallest one: the chord
            // matrix is too far from this state. Refactor it here once; if
            // they keep growing, the step diverges.
            if iteration > 1 {
                smallest = smallest.min(correction);
            }
            if correction > GROWTH * smallest && correction > floor {
                if refreshed {
                    break;
                }
                self.refactor_at(&q, &v, &a, c_v, c_q)?;
                anderson.reset();
                refreshed = true;
                (smallest, previous) = (f64::INFINITY, f64::INFINITY);
                continue;
            }
            if relative <= NEWTON_TOLERANCE || correction <= floor {
                self.accept(q, v, a, iteration);
                return Ok(iteration);
            }
            // Plain chord steps while they contract fast; Anderson's
            // extrapolation when they do not (moderate deflections).
            anderson.push(&a, &step);
            if previous.is_finite() && relative > FAST_CONTRACTION * previous {
                a = anderson.next();
            } else {
                for i in 0..n {
                    a[i] += step[i];
                }
            }
            // Past the first correction (which removes the linear part) the
            // chord iteration contracts linearly by ρ, the ratio of two
            // corrections: once ρ/(1 − ρ) times this correction is within
            // the tolerance, the corrected q̈ is accepted without another
            // evaluation (the outputs keep this one's kinematics, off by
            // less than the tolerance).
            let rate = relative / previous;
            if previous.is_finite() && rate < 0.5 && relative * rate / (1.0 - rate) <= NEWTON_TOLERANCE {
                for i in 0..n {
                    q[i] = qp[i] + c_q * a[i];
                    v[i] = vp[i] + c_v * a[i];
                }
                self.accept(q, v, a, iteration);
                return Ok(iteration);
            }
            if iteration > 1 {
                previous = relative;
            }
        }
        Err(SimulationError::Newton {
            time_s: t,
            iterations: done,
            correction,
            tolerance: NEWTON_TOLERANCE,
        })
    }

    fn accept(&mut self, q: Vec<f64>, v: Vec<f64>, a: Vec<f64>, iterations: usize) {
        self.iterations += iterations;
        self.q = q;
        self.v = v;
        self.a = a;
    }

    /// F(t) over q: on each θ_k, τ_k(t) + k_p θ_ref + k_d θ̇_ref and, for
    /// servos with feed-forward, the rigid arm's inverse dynamics along the
    /// references (minus τ_k(t), which is applied anyway).
    fn actuator_forces(&mut self, t: f64) -> Vec<f64> {
        let model = self.motion.model;
        let links = model.arm.links.len();
        let mut per_actuator = vec![0.0; links];
        self.loads.reference_forces(t, &mut per_actuator);
        if self.rigid.is_some() {
            self.feedforward = self.rigid_feedforward_nm(t);
            for (f, x) in per_actuator.iter_mut().zip(&self.feedforward) {
                *f += x;
            }
        }
        let mut f = vec![0.0; model.len()];
        for (theta, tau) in model.dofs.theta.iter().zip(per_actuator) {
            if let Some(i) = theta {
                f[*i] = tau;
            }
        }
        f
    }

    /// The feed-forward torque of every actuator at the current time (0
    /// where none), as the last step applied it.
    pub fn feedforward_nm(&self) -> &[f64] {
        &self.feedforward
    }

    /// The feed-forward torque of every actuator at t (0 where none): the
    /// torque the rigid arm (w ≡ 0) needs to follow θ_ref, θ̇_ref, θ̈_ref
    /// exactly, gravity included, less τ_k(t).
    fn rigid_feedforward_nm(&mut self, t: f64) -> Vec<f64> {
        let model = self.motion.model;
        let links = model.arm.links.len();
        let Some((state, inertia)) = self.rigid.as_mut() else {
            return vec![0.0; links];
        };
        let n = model.len();
        let (mut q, mut v, mut a) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for k in 0..links {
            if let Some(i) = model.dofs.theta[k] {
                (q[i], v[i], a[i]) = self.loads.reference(k, t);
            }
        }
        self.motion.evaluate(&q, &v, &a, self.g_m_s2, state);
        self.motion.inertia(state, inertia);
        (0..links)
            .map(|k| {
                if self.loads.wants_feedforward(k) {
                    inertia.joint_torque_nm[k] - self.loads.applied_nm(k, t)
                } else {
                    0.0
                }
            })
            .collect()
    }
}

/// Each coordinate's scale: its link's length for a nodal deflection, 1
/// for angles and slopes (rad).
pub(crate) fn coordinate_scales(model: &Model) -> Vec<f64> {
    let mut scale = vec![1.0; model.len()];
    for (k, link) in model.arm.links.iter().enumerate() {
        for e in 0..link.elements() {
            scale[model.dofs.first_nodal[k] + 2 * e] = link.length_m;
        }
    }
    scale
}

/// max_i |q_i| / scale_i.
fn q_size(q: &[f64], scale: &[f64]) -> f64 {
    q.iter()
        .zip(scale)
        .map(|(x, s)| (x / s).abs())
        .fold(0.0, f64::max)
}

/// Integrates the nonlinear model from its start ([`NewtonNewmark::new`])
/// and gives every step's outputs to `sink`, as [`super::integrate`] does
/// for the linear model; `x_tip_m` and `y_tip_m` are the absolute
/// position of the last tip.
pub fn integrate_nonlinear(
    model: &Model,
    loads: &Loads<'_>,
    sim: &Simulation,
    sink: &mut dyn FnMut(Sample<'_>) -> Result<(), SimulationError>,
) -> Result<(), SimulationError> {
    let links = model.arm.links.len();
    let g_m_s2 = loads.gravity().map_or(0.0, |(g, _)| g);
    let mut stepper = NewtonNewmark::new(model, loads, sim, g_m_s2)?;
    let (mut theta, mut theta_dot, mut tips) = (vec![0.0; links], vec![0.0; links], vec![0.0; links]);
    let (mut tau, mut reference) = (vec![0.0; links], vec![0.0; links]);
    let mut stresses = super::stress::PeakStress::new(model, None);
    // A brake also holds the mass-proportional damping force on its angle,
    // α (M₀ q̇)[θ_k] of the arm with the joint released, as in the linear
    // model: the limit of a stiff servo, whose coordinate that force acts on.
    let locked = (0..links).any(|k| model.arm.drive(k) == Drive::Locked);
    let damped_brakes = (locked && sim.rayleigh.alpha != 0.0).then(|| brake_rows(model, 0.0).0);
    for step in 0..=sim.steps() {
        if step > 0 {
            stepper.advance()?;
        }
        let t = stepper.time_s();
        let ff = stepper.feedforward_nm();
        for k in 0..links {
            let at = |x: &[f64]| model.dofs.theta[k].map_or(0.0, |i| x[i]);
            theta[k] = at(&stepper.q);
            theta_dot[k] = at(&stepper.v);
            tips[k] = stepper.q[model.dofs.tip_deflection(k)];
            let (r, dr, _) = loads.reference(k, t);
            reference[k] = r;
            tau[k] = match model.arm.drive(k) {
                Drive::Locked => {
                    let damping = damped_brakes
                        .as_ref()
                        .map_or(0.0, |rows| crate::model::evaluate(&rows[k], &stepper.v));
                    stepper.inertia.joint_torque_nm[k] + sim.rayleigh.alpha * damping
                }
                Drive::Free => loads.applied_nm(k, t),
                Drive::Servo {
                    stiffness_nm_rad,
                    damping_nms_rad,
                } => {
                    stiffness_nm_rad * (r - theta[k])
                        + damping_nms_rad * (dr - theta_dot[k])
                        + ff[k]
                        + loads.applied_nm(k, t)
                }
            };
        }
        stresses.update(&stepper.q, t);
        let [x, y] = stepper.state.tip_m();
        let finite = x.is_finite() && y.is_finite();
        if !(finite && theta.iter().chain(&tips).chain(&tau).all(|v| v.is_finite())) {
            // The model's numbers are finite (checked before the run): the
            // step's iterations ran away.
            return Err(SimulationError::Diverged {
                time_s: t,
                size: q_size(&stepper.q, &stepper.scale),
            });
        }
        sink(Sample {
            step,
            time_s: t,
            theta_rad: &theta,
            tip_m: &tips,
            y_tip_m: y,
            x_tip_m: Some(x),
            tau_nm: &tau,
            theta_ref_rad: &reference,
            peak_stress: stresses.peaks(),
        })?;
    }
    Ok(())
}
