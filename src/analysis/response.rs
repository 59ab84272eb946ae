//! The outputs of a run (docs/model.md, "Outputs") and the driver that
//! produces them from either Newmark integrator: modal coordinates when the
//! basis is complete, physical coordinates otherwise.
//!
//! [`integrate`] hands every step's outputs to a sink as a [`Sample`], so a
//! caller keeps only what it needs (a CSV row, running metrics, a plot
//! envelope) and memory does not grow with the number of steps;
//! [`simulate`] is the sink that keeps everything, as a [`Response`].

use nalgebra::DMatrix;

use super::modal::ModalBasis;
use super::newmark::ModalNewmark;
use super::newmark_direct::DirectNewmark;
use super::settings::Simulation;
use super::torque::TorqueProfile;
use crate::model::{Model, SparseRow};

/// Why a simulation stopped.
#[derive(Debug, thiserror::Error)]
pub enum SimulationError {
    #[error("the response is not finite at t = {time_s} s (the model's numbers overflow double precision)")]
    NonFinite { time_s: f64 },
    #[error("the effective matrix M + γΔt C + βΔt² K is not positive definite")]
    EffectiveMatrix,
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
    /// Absolute lateral position of the arm's tip, Y_N.
    pub y_tip_m: f64,
}

/// Time histories of the outputs of interest.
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

impl Response {
    /// The samples in order.
    pub fn samples(&self) -> impl Iterator<Item = OwnedSample> + '_ {
        (0..self.time_s.len()).map(|i| OwnedSample {
            step: i,
            time_s: self.time_s[i],
            theta_rad: self.theta_rad.iter().map(|x| x[i]).collect(),
            tip_m: self.tip_m.iter().map(|x| x[i]).collect(),
            y_tip_m: self.y_tip_m[i],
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
}

impl OwnedSample {
    pub fn view(&self) -> Sample<'_> {
        Sample {
            step: self.step,
            time_s: self.time_s,
            theta_rad: &self.theta_rad,
            tip_m: &self.tip_m,
            y_tip_m: self.y_tip_m,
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
}

/// θ₁…θ_N, w_1(L_1)…w_N(L_N), Y_N as sparse rows over q.
fn output_rows(model: &Model) -> Vec<SparseRow> {
    let mut rows: Vec<SparseRow> = model
        .dofs
        .theta
        .iter()
        .map(|t| t.map(|i| vec![(i, 1.0)]).unwrap_or_default())
        .collect();
    rows.extend((0..model.arm.links.len()).map(|k| vec![(model.dofs.tip_deflection(k), 1.0)]));
    rows.push(model.kinematics.tip_position.last().cloned().unwrap_or_default());
    rows
}

/// Integrates from rest over the simulation window and gives the outputs
/// of every step, t = 0 included, to `sink`: modal Newmark with a complete
/// basis and proportional damping, profile-factored physical Newmark
/// otherwise (the same scheme; servo dampers make C non-proportional, and
/// dropping the modal coupling they cause would not be exact).
/// Stops at the first non-finite output or the first error of the sink.
pub fn integrate(
    model: &Model,
    basis: &ModalBasis,
    torques: &[TorqueProfile],
    sim: &Simulation,
    sink: &mut dyn FnMut(Sample<'_>) -> Result<(), SimulationError>,
) -> Result<(), SimulationError> {
    let zero = vec![0.0; model.len()];
    let rows = output_rows(model);
    let links = model.arm.links.len();
    if basis.is_complete() && model.servo_damping().is_empty() {
        // Outputs over modal coordinates, row-major: O = R Φ.
        let n = basis.eigenvalues.len();
        let mut o = DMatrix::zeros(rows.len(), n);
        for (r, row) in rows.iter().enumerate() {
            for &(i, c) in row {
                for j in 0..n {
                    o[(r, j)] += c * basis.vectors[(i, j)];
                }
            }
        }
        let dense: Vec<f64> = o.transpose().iter().copied().collect();
        let mut stepper = ModalNewmark::new(model, basis, torques, sim, &zero, &zero);
        record(&mut stepper, sim, links, sink, |state, out| {
            for (v, row) in out.iter_mut().zip(dense.chunks_exact(n)) {
                *v = row.iter().zip(state).map(|(a, b)| a * b).sum();
            }
        })
    } else {
        let mut stepper =
            DirectNewmark::new(model, torques, sim, &zero, &zero).ok_or(SimulationError::EffectiveMatrix)?;
        record(&mut stepper, sim, links, sink, |state, out| {
            for (v, row) in out.iter_mut().zip(&rows) {
                *v = row.iter().map(|&(i, c)| c * state[i]).sum();
            }
        })
    }
}

/// The whole response in memory (one value per output and step).
pub fn simulate(
    model: &Model,
    basis: &ModalBasis,
    torques: &[TorqueProfile],
    sim: &Simulation,
) -> Result<Response, SimulationError> {
    let links = model.arm.links.len();
    let steps = sim.steps() + 1;
    let mut response = Response {
        time_s: Vec::with_capacity(steps),
        theta_rad: vec![Vec::with_capacity(steps); links],
        tip_m: vec![Vec::with_capacity(steps); links],
        y_tip_m: Vec::with_capacity(steps),
        excitation_end_s: excitation_end_s(torques),
    };
    integrate(model, basis, torques, sim, &mut |s| {
        response.time_s.push(s.time_s);
        for k in 0..links {
            response.theta_rad[k].push(s.theta_rad[k]);
            response.tip_m[k].push(s.tip_m[k]);
        }
        response.y_tip_m.push(s.y_tip_m);
        Ok(())
    })?;
    Ok(response)
}

fn record(
    stepper: &mut dyn Stepper,
    sim: &Simulation,
    links: usize,
    sink: &mut dyn FnMut(Sample<'_>) -> Result<(), SimulationError>,
    outputs: impl Fn(&[f64], &mut [f64]),
) -> Result<(), SimulationError> {
    let mut values = vec![0.0; 2 * links + 1];
    for step in 0..=sim.steps() {
        if step > 0 {
            stepper.advance();
        }
        outputs(stepper.state(), &mut values);
        let time_s = stepper.time_s();
        if !values.iter().all(|v| v.is_finite()) {
            return Err(SimulationError::NonFinite { time_s });
        }
        sink(Sample {
            step,
            time_s,
            theta_rad: &values[..links],
            tip_m: &values[links..2 * links],
            y_tip_m: values[2 * links],
        })?;
    }
    Ok(())
}
