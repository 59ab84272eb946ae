//! The time histories of a run (SPEC §1 outputs, §5 `response.csv`) and
//! the driver that records them from either Newmark integrator: modal
//! coordinates when the basis is complete, physical coordinates otherwise.

use nalgebra::DMatrix;

use super::modal::ModalBasis;
use super::newmark::ModalNewmark;
use super::newmark_direct::DirectNewmark;
use super::settings::Simulation;
use super::torque::TorqueProfile;
use crate::model::{Model, SparseRow};

/// Steps between two calls of the progress callback.
pub const PROGRESS_EVERY: usize = 1000;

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
    rows.push(
        model
            .kinematics
            .tip_position
            .last()
            .expect("an arm has links")
            .clone(),
    );
    rows
}

/// Integrates from rest over the simulation window and records the outputs
/// at every step: modal Newmark with a complete basis, profile-factored
/// physical Newmark otherwise (the same scheme). `progress(done, total)` is
/// called every [`PROGRESS_EVERY`] steps.
pub fn simulate(
    model: &Model,
    basis: &ModalBasis,
    torques: &[TorqueProfile],
    sim: &Simulation,
    progress: &mut dyn FnMut(usize, usize),
) -> Response {
    let zero = vec![0.0; model.len()];
    let rows = output_rows(model);
    if basis.is_complete() {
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
        record(
            &mut stepper,
            torques,
            sim,
            model.arm.links.len(),
            progress,
            |state, out| {
                for (v, row) in out.iter_mut().zip(dense.chunks_exact(n)) {
                    *v = row.iter().zip(state).map(|(a, b)| a * b).sum();
                }
            },
        )
    } else {
        let mut stepper = DirectNewmark::new(model, torques, sim, &zero, &zero)
            .expect("M and the effective matrix of a valid model are positive definite");
        record(
            &mut stepper,
            torques,
            sim,
            model.arm.links.len(),
            progress,
            |state, out| {
                for (v, row) in out.iter_mut().zip(&rows) {
                    *v = row.iter().map(|&(i, c)| c * state[i]).sum();
                }
            },
        )
    }
}

fn record(
    stepper: &mut dyn Stepper,
    torques: &[TorqueProfile],
    sim: &Simulation,
    links: usize,
    progress: &mut dyn FnMut(usize, usize),
    outputs: impl Fn(&[f64], &mut [f64]),
) -> Response {
    let steps = sim.steps();
    let mut response = Response {
        time_s: Vec::with_capacity(steps + 1),
        theta_rad: vec![Vec::with_capacity(steps + 1); links],
        tip_m: vec![Vec::with_capacity(steps + 1); links],
        y_tip_m: Vec::with_capacity(steps + 1),
        excitation_end_s: torques.iter().map(TorqueProfile::end_s).fold(0.0, f64::max),
    };
    let mut values = vec![0.0; 2 * links + 1];
    for step in 0..=steps {
        if step > 0 {
            stepper.advance();
        }
        outputs(stepper.state(), &mut values);
        response.time_s.push(stepper.time_s());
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
