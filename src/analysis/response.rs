//! The outputs of a run (docs/model.md, "Outputs") and the driver that
//! produces them from either Newmark integrator: modal coordinates when the
//! basis is complete, physical coordinates otherwise.
//!
//! [`integrate`] hands every step's outputs to a sink as a [`Sample`], so a
//! caller keeps only what it needs (a CSV row, running metrics, a plot
//! envelope) and memory does not grow with the number of steps;
//! [`simulate`] is the sink that keeps everything, as a [`Response`].

use super::actuation::{ActuatorInputs, Loads};
use super::modal::ModalBasis;
use super::newmark::ModalNewmark;
use super::newmark_direct::DirectNewmark;
use super::rows::Rows;
use super::settings::{Equations, Simulation};
use super::stress::{PeakStress, StressMax};
use super::torque::TorqueProfile;
use crate::model::{Drive, Model, SparseRow};
use crate::number::trimmed;

/// Why a simulation stopped.
#[derive(Debug, thiserror::Error)]
pub enum SimulationError {
    #[error(
        "the response is not finite at t = {} s (the model's numbers overflow double precision)",
        trimmed(*.time_s, 7)
    )]
    NonFinite { time_s: f64 },
    #[error("the effective matrix M + γΔt C + βΔt² K is not positive definite")]
    EffectiveMatrix,
    /// M itself is needed (the start's accelerations, the nonlinear model's
    /// chord) and does not factor: its condition grows as the elements
    /// shorten and the links add lever arms (about 1e15 at 20 links of 100
    /// elements), past what double precision resolves.
    #[error(
        "the mass matrix M does not factor to double precision (its condition grows with shorter elements and more links); use fewer elements per link"
    )]
    MassMatrix,
    #[error("under gravity every joint must be held: the stiffness matrix is singular")]
    Unheld,
    #[error(
        "the nonlinear model's Newton iterations did not converge at t = {} s: after {iterations} iterations the correction was {correction:.3e} and not shrinking to {tolerance:e} of the acceleration; a smaller time_step_s, or numerical damping (newmark gamma > 0.5), may help",
        trimmed(*.time_s, 7)
    )]
    Newton {
        time_s: f64,
        iterations: usize,
        correction: f64,
        tolerance: f64,
    },
    /// The nonlinear model's start under gravity ([`super::NewtonNewmark::new`]):
    /// its relaxed fixed-point iterations converge to stable equilibria
    /// only, so this says none lies near the pose that they reach.
    #[error(
        "the nonlinear model's static equilibrium under gravity, where its run starts, was not found: {iterations} relaxed fixed-point iterations on K came no closer than a change of {change:.3e} (link lengths, radians) to the tolerance {tolerance:.1e}; the arm may be too soft for its weight (servos or links: no stable equilibrium near the pose; `flexarm static` gives the linear model's sag): stiffer servos or links, or a pose nearer the arm's equilibrium"
    )]
    Equilibrium {
        iterations: usize,
        change: f64,
        tolerance: f64,
    },
    #[error(
        "the nonlinear run diverged by t = {} s: its coordinates grew to {size:.3e} (rad, or link lengths); a smaller time_step_s, or numerical damping (newmark gamma > 0.5), may help",
        trimmed(*.time_s, 7)
    )]
    Diverged { time_s: f64, size: f64 },
    /// Settings or loads built in code out of their ranges (a problem
    /// file's are refused, located, before a run).
    #[error("invalid simulation input: {0}")]
    Invalid(String),
    /// A sink failed (e.g. writing `response.csv`).
    #[error("recording the response failed")]
    Sink(#[source] std::io::Error),
}

/// The outputs at one instant.
#[derive(Debug, Clone, Copy)]
pub struct Sample<'a> {
    /// Step number, 0 at t = 0.
    pub step: usize,
    pub time_s: f64,
    /// θ_k, one per actuator.
    pub theta_rad: &'a [f64],
    /// w_k(L_k) in link k's moving frame, one per link.
    pub tip_m: &'a [f64],
    /// Lateral position of the arm's tip, Y_N: its displacement along the
    /// base frame's Y in the linear model, absolute in the nonlinear one.
    pub y_tip_m: f64,
    /// The nonlinear model's absolute X of the arm's tip (`None` for the linear model).
    pub x_tip_m: Option<f64>,
    /// The torque each actuator applies: the PD law with feed-forward for
    /// servos, `[[torques]]` for free actuators, the holding torque of a brake.
    pub tau_nm: &'a [f64],
    /// θ_ref of each actuator (0: a hold, or no servo).
    pub theta_ref_rad: &'a [f64],
    /// Per link, the largest outer-fibre bending stress up to this sample
    /// (empty when not computed).
    pub peak_stress: &'a [Option<StressMax>],
}

/// Time histories of the outputs of interest.
#[derive(Debug, Clone, PartialEq)]
pub struct Response {
    pub time_s: Vec<f64>,
    /// θ_k(t), one history per actuator.
    pub theta_rad: Vec<Vec<f64>>,
    /// w_k(L_k, t) in link k's moving frame, one history per link.
    pub tip_m: Vec<Vec<f64>>,
    /// Lateral position of the arm's tip, Y_N(t) (see [`Sample::y_tip_m`]).
    pub y_tip_m: Vec<f64>,
    /// Absolute X of the arm's tip (nonlinear model only, else empty).
    pub x_tip_m: Vec<f64>,
    /// τ_k(t), one history per actuator (see [`Sample::tau_nm`]).
    pub tau_nm: Vec<Vec<f64>>,
    /// θ_ref,k(t), one history per actuator.
    pub theta_ref_rad: Vec<Vec<f64>>,
    /// End of the excitation: the latest torque window or move.
    pub excitation_end_s: f64,
}

impl Response {
    /// The samples in order.
    pub fn samples(&self) -> impl Iterator<Item = OwnedSample> + '_ {
        (0..self.time_s.len()).map(|i| OwnedSample {
            step: i,
            time_s: self.time_s[i],
            theta_rad: self.theta_rad.iter().map(|x| x[i]).collect(),
            tip_m: self.tip_m.iter().map(|x| x[i]).collect(),
            y_tip_m: self.y_tip_m[i],
            x_tip_m: self.x_tip_m.get(i).copied(),
            tau_nm: self.tau_nm.iter().map(|x| x[i]).collect(),
            theta_ref_rad: self.theta_ref_rad.iter().map(|x| x[i]).collect(),
        })
    }
}

/// A [`Sample`] that owns its values.
#[derive(Debug, Clone)]
pub struct OwnedSample {
    pub step: usize,
    pub time_s: f64,
    pub theta_rad: Vec<f64>,
    pub tip_m: Vec<f64>,
    pub y_tip_m: f64,
    pub x_tip_m: Option<f64>,
    pub tau_nm: Vec<f64>,
    pub theta_ref_rad: Vec<f64>,
}

impl OwnedSample {
    pub fn view(&self) -> Sample<'_> {
        Sample {
            step: self.step,
            time_s: self.time_s,
            theta_rad: &self.theta_rad,
            tip_m: &self.tip_m,
            y_tip_m: self.y_tip_m,
            x_tip_m: self.x_tip_m,
            tau_nm: &self.tau_nm,
            theta_ref_rad: &self.theta_ref_rad,
            peak_stress: &[],
        }
    }
}

/// End of the excitation window of `torques`: the latest T_e.
pub fn excitation_end_s(torques: &[TorqueProfile]) -> f64 {
    torques.iter().map(TorqueProfile::end_s).fold(0.0, f64::max)
}

/// A time integrator whose state maps linearly to the outputs.
pub trait Stepper {
    fn advance(&mut self);
    fn time_s(&self) -> f64;
    /// The coordinates the output rows apply to (η or q).
    fn state(&self) -> &[f64];
    /// Their rates (η̇ or q̇).
    fn velocity(&self) -> &[f64];
    /// Their accelerations (η̈ or q̈).
    fn acceleration(&self) -> &[f64];
    /// The actuator inputs at [`Self::time_s`] (what the step's forces used).
    fn inputs(&self) -> &ActuatorInputs;
}

/// θ₁…θ_N, w_1(L_1)…w_N(L_N), Y_N as sparse rows over q.
fn output_rows(model: &Model) -> Vec<SparseRow> {
    let mut rows: Vec<SparseRow> = theta_rows(model);
    rows.extend((0..model.arm.links.len()).map(|k| vec![(model.dofs.tip_deflection(k), 1.0)]));
    rows.push(model.kinematics.tip_y.clone());
    rows
}

/// θ_k as rows over q (empty for a removed θ_k).
fn theta_rows(model: &Model) -> Vec<SparseRow> {
    model
        .dofs
        .theta
        .iter()
        .map(|t| t.map(|i| vec![(i, 1.0)]).unwrap_or_default())
        .collect()
}

/// The brake torque of each locked actuator as a row over q̈ (and, with
/// mass-proportional damping, over α q̇): row θ_k of the mass matrix of the
/// arm with the joint released, where θ_k ≡ 0; and the weight it holds,
/// −F_g[θ_k] of the released arm under gravity `g_m_s2`. Empty rows and
/// zeros elsewhere.
pub(super) fn brake_rows(model: &Model, g_m_s2: f64) -> (Vec<SparseRow>, Vec<f64>) {
    let n = model.arm.links.len();
    let mut rows = vec![SparseRow::new(); n];
    let mut released = model.arm.clone();
    released.drives = (0..n)
        .map(|k| match model.arm.drive(k) {
            Drive::Locked => Drive::Free,
            d => d,
        })
        .collect();
    let full = Model::new(released);
    let weight = crate::model::gravity_load(&full, g_m_s2);
    let mut held = vec![0.0; n];
    // Reduced index → released index: the nodal blocks shift, θ maps by actuator.
    let mut map = vec![0; model.len()];
    for k in 0..n {
        if let (Some(i), Some(j)) = (model.dofs.theta[k], full.dofs.theta[k]) {
            map[i] = j;
        }
        for d in 0..2 * model.dofs.elements[k] {
            map[model.dofs.first_nodal[k] + d] = full.dofs.first_nodal[k] + d;
        }
    }
    for (k, row) in rows.iter_mut().enumerate() {
        if model.arm.drive(k) != Drive::Locked {
            continue;
        }
        let Some(t) = full.dofs.theta[k] else {
            continue;
        };
        held[k] = -weight[t];
        *row = (0..model.len())
            .map(|i| (i, full.mass.get(t, map[i])))
            .filter(|&(_, v)| v != 0.0)
            .collect();
    }
    (rows, held)
}

/// Integrates from rest over the simulation window and gives the outputs
/// of every step, t = 0 included, to `sink`. The nonlinear model runs
/// Newton–Newmark ([`super::NewtonNewmark`]); the linear one modal Newmark with a complete
/// basis (the servo dampers' modal coupling kept exactly, see
/// [`ModalNewmark`]), profile-factored physical Newmark otherwise (the
/// same scheme).
/// Stops at the first non-finite output or the first error of the sink.
pub fn integrate(
    model: &Model,
    basis: &ModalBasis,
    loads: &Loads<'_>,
    sim: &Simulation,
    sink: &mut dyn FnMut(Sample<'_>) -> Result<(), SimulationError>,
) -> Result<(), SimulationError> {
    check(model, loads, sim)?;
    integrate_checked(model, basis, loads, sim, sink)
}

/// [`integrate`] of settings and loads already checked.
fn integrate_checked(
    model: &Model,
    basis: &ModalBasis,
    loads: &Loads<'_>,
    sim: &Simulation,
    sink: &mut dyn FnMut(Sample<'_>) -> Result<(), SimulationError>,
) -> Result<(), SimulationError> {
    if sim.model == Equations::Nonlinear {
        return super::nonlinear::integrate_nonlinear(model, loads, sim, sink);
    }
    let zero = vec![0.0; model.len()];
    // Under gravity the run starts at rest in the static equilibrium.
    let start = match loads.gravity() {
        None => zero.clone(),
        Some(_) => loads.equilibrium().ok_or(SimulationError::Unheld)?.to_vec(),
    };
    if basis.is_complete() {
        let mut stepper = ModalNewmark::new(model, basis, loads, sim, &start, &zero);
        record(&mut stepper, model, Some(basis), loads, sim, sink)
    } else {
        let mut stepper = DirectNewmark::new(model, loads, sim, &start, &zero)?;
        record(&mut stepper, model, None, loads, sim, sink)
    }
}

/// Settings and loads in their ranges ([`Simulation::invalid`],
/// [`Loads::invalid`]): those built in code are checked before a run as a
/// problem file's are.
fn check(model: &Model, loads: &Loads<'_>, sim: &Simulation) -> Result<(), SimulationError> {
    match sim.invalid().or_else(|| loads.invalid(model)) {
        Some(why) => Err(SimulationError::Invalid(why)),
        None => Ok(()),
    }
}

/// The whole response to open-loop torques in memory (servos hold at 0).
pub fn simulate(
    model: &Model,
    basis: &ModalBasis,
    torques: &[TorqueProfile],
    sim: &Simulation,
) -> Result<Response, SimulationError> {
    simulate_driven(
        model,
        basis,
        &Loads::open_loop(model, torques),
        excitation_end_s(torques),
        sim,
    )
}

/// The whole response in memory (one value per output and step);
/// `excitation_end_s` marks where the residual window starts.
pub fn simulate_driven(
    model: &Model,
    basis: &ModalBasis,
    loads: &Loads<'_>,
    excitation_end_s: f64,
    sim: &Simulation,
) -> Result<Response, SimulationError> {
    check(model, loads, sim)?;
    let links = model.arm.links.len();
    let steps = sim.steps() + 1;
    let mut response = Response {
        time_s: Vec::with_capacity(steps),
        theta_rad: vec![Vec::with_capacity(steps); links],
        tip_m: vec![Vec::with_capacity(steps); links],
        y_tip_m: Vec::with_capacity(steps),
        x_tip_m: Vec::new(),
        tau_nm: vec![Vec::with_capacity(steps); links],
        theta_ref_rad: vec![Vec::with_capacity(steps); links],
        excitation_end_s,
    };
    integrate_checked(model, basis, loads, sim, &mut |s| {
        response.time_s.push(s.time_s);
        for k in 0..links {
            response.theta_rad[k].push(s.theta_rad[k]);
            response.tip_m[k].push(s.tip_m[k]);
            response.tau_nm[k].push(s.tau_nm[k]);
            response.theta_ref_rad[k].push(s.theta_ref_rad[k]);
        }
        response.y_tip_m.push(s.y_tip_m);
        response.x_tip_m.extend(s.x_tip_m);
        Ok(())
    })?;
    Ok(response)
}

fn record(
    stepper: &mut dyn Stepper,
    model: &Model,
    basis: Option<&ModalBasis>,
    loads: &Loads<'_>,
    sim: &Simulation,
    sink: &mut dyn FnMut(Sample<'_>) -> Result<(), SimulationError>,
) -> Result<(), SimulationError> {
    let links = model.arm.links.len();
    let outputs = Rows::new(output_rows(model), basis);
    let mut stresses = PeakStress::new(model, basis);
    let thetas = Rows::new(theta_rows(model), basis);
    let locked = (0..links).any(|k| model.arm.drive(k) == Drive::Locked);
    let g_m_s2 = loads.gravity().map_or(0.0, |(g, _)| g);
    let (brakes, held) = if locked {
        let (rows, held) = brake_rows(model, g_m_s2);
        (Some(Rows::new(rows, basis)), held)
    } else {
        (None, vec![0.0; links])
    };
    // θ̇ enters only the servos' PD law.
    let servo = (0..links).any(|k| matches!(model.arm.drive(k), Drive::Servo { .. }));
    let alpha = sim.rayleigh.alpha;
    let mut values = vec![0.0; 2 * links + 1];
    let mut theta_dot = vec![0.0; links];
    let (mut brake_a, mut brake_v) = (vec![0.0; links], vec![0.0; links]);
    let (mut tau, mut reference) = (vec![0.0; links], vec![0.0; links]);
    for step in 0..=sim.steps() {
        if step > 0 {
            stepper.advance();
        }
        let time_s = stepper.time_s();
        outputs.apply(stepper.state(), &mut values);
        stresses.update(stepper.state(), time_s);
        if servo {
            thetas.apply(stepper.velocity(), &mut theta_dot);
        }
        if let Some(brakes) = &brakes {
            brakes.apply(stepper.acceleration(), &mut brake_a);
            brakes.apply(stepper.velocity(), &mut brake_v);
        }
        let inputs = stepper.inputs();
        for k in 0..links {
            tau[k] = brake_a[k] + alpha * brake_v[k] + held[k];
            reference[k] = inputs.reference[k].0;
        }
        loads.actuator_torques(model, inputs, &values[..links], &theta_dot, &mut tau);
        if !(values.iter().all(|v| v.is_finite()) && tau.iter().all(|v| v.is_finite())) {
            return Err(SimulationError::NonFinite { time_s });
        }
        sink(Sample {
            step,
            time_s,
            theta_rad: &values[..links],
            tip_m: &values[links..2 * links],
            y_tip_m: values[2 * links],
            x_tip_m: None,
            tau_nm: &tau,
            theta_ref_rad: &reference,
            peak_stress: stresses.peaks(),
        })?;
    }
    Ok(())
}
