//! What drives the arm at time t: the applied torques of `[[torques]]`, the
//! servo references and the rigid-arm feed-forward (docs/model.md, "Drives").
//!
//! A servo on θ_k applies τ_k = k_p (θ_ref − θ_k) + k_d (θ̇_ref − θ̇_k) +
//! τ_ff,k + τ_k(t). Its −k_p θ_k and −k_d θ̇_k parts are in K and C; the
//! rest is the generalized force f_k = k_p θ_ref + k_d θ̇_ref + τ_ff,k +
//! τ_k(t) on θ_k. A free actuator's force is τ_k(t).
//!
//! Rigid feed-forward: the torque that makes the rigid arm (w ≡ 0, the same
//! masses: M restricted to the joint angles, M_θθ) follow the servos'
//! references exactly, the free actuators moving under their own torques:
//! with P the servos and F the free actuators,
//!
//! ```text
//! θ̈_F = M_FF⁻¹ (τ_F(t) + G_F − M_FP θ̈_P,ref),   τ_ff,P = M_PP θ̈_P,ref + M_PF θ̈_F − G_P − τ_P(t)
//! ```
//!
//! with G = F_g[θ] the rigid arm's weight on the joint angles at the pose
//! (zero without gravity): a servo with feed-forward holds its share of
//! the weight itself instead of sagging by it, as the nonlinear model's
//! rigid inverse dynamics does.

use nalgebra::{DMatrix, DVector};

use super::moves::Move;
use super::torque::{SineAt, TorqueProfile};
use crate::model::{Drive, Model};

/// The servo references of a problem: per actuator an optional move and
/// whether rigid feed-forward is added. Empty lists mean holds without
/// feed-forward.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct Actuation {
    pub moves: Vec<Option<Move>>,
    pub feedforward: Vec<bool>,
}

impl Actuation {
    /// The move of actuator k, if any.
    pub fn move_of(&self, k: usize) -> Option<&Move> {
        self.moves.get(k).and_then(Option::as_ref)
    }

    /// When the last move has arrived (0 without moves).
    pub fn end_s(&self) -> f64 {
        self.moves.iter().flatten().map(Move::end_s).fold(0.0, f64::max)
    }

    pub fn has_moves(&self) -> bool {
        self.moves.iter().any(Option::is_some)
    }
}

/// The rigid arm's inertia over the moving joint angles, partitioned.
#[derive(Debug, Clone)]
struct RigidInverse {
    /// Actuator numbers of the servos (P) and the free actuators (F).
    servos: Vec<usize>,
    free: Vec<usize>,
    m_pp: DMatrix<f64>,
    m_pf: DMatrix<f64>,
    m_fp: DMatrix<f64>,
    m_ff_inv: DMatrix<f64>,
    /// G_P and G_F: F_g on the angles (zeros without gravity).
    weight_p: DVector<f64>,
    weight_f: DVector<f64>,
}

impl RigidInverse {
    /// τ_P, the torques on the servos that make the rigid arm follow the
    /// servos' accelerations `acc_p` with `tau_f` on the free actuators.
    fn servo_torques(&self, acc_p: &DVector<f64>, tau_f: DVector<f64>) -> DVector<f64> {
        let acc_f = &self.m_ff_inv * (tau_f + &self.weight_f - &self.m_fp * acc_p);
        &self.m_pp * acc_p + &self.m_pf * acc_f - &self.weight_p
    }
}

/// Gravity as a constant load, with the equilibrium it gives.
#[derive(Debug, Clone)]
struct Gravity {
    g_m_s2: f64,
    force: Vec<f64>,
    /// Over q: the feed-forward's part at rest (the weight the servos with
    /// feed-forward hold) on their angles, zeros elsewhere.
    hold: Vec<f64>,
    equilibrium: Option<Vec<f64>>,
}

impl Gravity {
    /// F_g plus the hold.
    fn load(&self) -> Vec<f64> {
        self.force.iter().zip(&self.hold).map(|(f, h)| f + h).collect()
    }
}

/// What the actuators are given at one instant, per actuator: τ_k(t) of
/// `[[torques]]`, the reference (θ_ref, θ̇_ref, θ̈_ref) and the rigid
/// feed-forward τ_ff,k (0 where none). An integrator evaluates them once per
/// step, for its forces and for the torques it reports.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ActuatorInputs {
    pub applied_nm: Vec<f64>,
    pub reference: Vec<(f64, f64, f64)>,
    pub feedforward_nm: Vec<f64>,
}

/// The generalized actuator forces f_k(t) of a run.
#[derive(Debug, Clone)]
pub struct Loads<'a> {
    torques: &'a [TorqueProfile],
    actuation: &'a Actuation,
    /// (k_p, k_d) per actuator.
    gains: Vec<(f64, f64)>,
    rigid: Option<RigidInverse>,
    /// When the arm works in a vertical plane: g (m/s²), its generalized
    /// force F_g over q, and the static equilibrium K q = F_g + the
    /// feed-forward's hold that a run starts from.
    gravity: Option<Gravity>,
}

impl<'a> Loads<'a> {
    /// Why these loads cannot drive `model`, if they cannot: more torques,
    /// moves or feed-forward flags than actuators, or a profile or move out
    /// of its range (loads built in code are checked here; a problem
    /// file's before).
    pub fn invalid(&self, model: &Model) -> Option<String> {
        let actuators = model.arm.links.len();
        let a = self.actuation;
        let lists = [
            ("torques", self.torques.len()),
            ("moves", a.moves.len()),
            ("feed-forward flags", a.feedforward.len()),
        ];
        if let Some((what, n)) = lists.iter().find(|(_, n)| *n > actuators) {
            return Some(format!(
                "{n} {what} for {actuators} actuators (the hub, then each joint)"
            ));
        }
        let torque = self
            .torques
            .iter()
            .enumerate()
            .find_map(|(k, t)| t.invalid().map(|why| format!("torques[{}]: {why}", k + 1)));
        torque.or_else(|| {
            a.moves.iter().enumerate().find_map(|(k, m)| {
                m.as_ref()?
                    .invalid()
                    .map(|why| format!("move of actuator {}: {why}", k + 1))
            })
        })
    }

    /// Open-loop torques only (no servo references).
    pub fn open_loop(model: &Model, torques: &'a [TorqueProfile]) -> Self {
        static NONE: Actuation = Actuation {
            moves: Vec::new(),
            feedforward: Vec::new(),
        };
        Self::new(model, torques, &NONE)
    }

    pub fn new(model: &Model, torques: &'a [TorqueProfile], actuation: &'a Actuation) -> Self {
        let n = model.arm.links.len();
        let gains = (0..n)
            .map(|k| {
                let d = model.arm.drive(k);
                (d.stiffness_nm_rad(), d.damping_nms_rad())
            })
            .collect();
        let wants_ff = actuation.feedforward.iter().any(|&f| f);
        let rigid = wants_ff.then(|| rigid_inverse(model)).flatten();
        Self {
            torques,
            actuation,
            gains,
            rigid,
            gravity: None,
        }
    }

    /// The same loads with gravity `g_m_s2` along −Y (none for 0): the
    /// constant generalized force F_g of [`crate::model::gravity_load`] and
    /// the linear model's static equilibrium under [`Self::static_load`]
    /// (none when a free joint
    /// cannot hold it: the linear model then refuses to run, the nonlinear
    /// one lets the arm fall).
    pub fn with_gravity(mut self, model: &Model, g_m_s2: f64) -> Self {
        if g_m_s2 > 0.0 {
            let force = crate::model::gravity_load(model, g_m_s2);
            let mut hold = vec![0.0; model.len()];
            let wants: Vec<bool> = (0..self.gains.len()).map(|k| self.wants_feedforward(k)).collect();
            if let Some(r) = &mut self.rigid {
                let on_angles = |ks: &[usize]| {
                    DVector::from_iterator(
                        ks.len(),
                        ks.iter().map(|&k| model.dofs.theta[k].map_or(0.0, |i| force[i])),
                    )
                };
                r.weight_p = on_angles(&r.servos);
                r.weight_f = on_angles(&r.free);
                let at_rest = r.servo_torques(&DVector::zeros(r.servos.len()), DVector::zeros(r.free.len()));
                for (i, &k) in r.servos.iter().enumerate() {
                    if let (true, Some(d)) = (wants[k], model.dofs.theta[k]) {
                        hold[d] = at_rest[i];
                    }
                }
            }
            let mut gravity = Gravity {
                g_m_s2,
                force,
                hold,
                equilibrium: None,
            };
            gravity.equilibrium = model.stiffness.cholesky().map(|k| k.solve(&gravity.load()));
            self.gravity = Some(gravity);
        }
        self
    }

    /// The constant load of the arm at rest under gravity, over q: F_g plus
    /// the weight the servos with feed-forward hold (none without gravity).
    pub fn static_load(&self) -> Option<Vec<f64>> {
        self.gravity.as_ref().map(Gravity::load)
    }

    /// The feed-forward's part at rest over q (see [`Self::static_load`]);
    /// empty without gravity.
    pub fn gravity_hold(&self) -> &[f64] {
        self.gravity.as_ref().map_or(&[], |g| g.hold.as_slice())
    }

    /// g and F_g, when there is gravity.
    pub fn gravity(&self) -> Option<(f64, &[f64])> {
        self.gravity.as_ref().map(|g| (g.g_m_s2, g.force.as_slice()))
    }

    /// The static equilibrium under gravity (q over the model), if any.
    pub fn equilibrium(&self) -> Option<&[f64]> {
        self.gravity.as_ref().and_then(|g| g.equilibrium.as_deref())
    }

    /// τ_k(t) of `[[torques]]`.
    pub fn applied_nm(&self, k: usize, t: f64) -> f64 {
        self.applied_sharing_nm(k, t, &mut SineAt::default())
    }

    /// [`Self::applied_nm`], sharing the sine of equal durations at t.
    fn applied_sharing_nm(&self, k: usize, t: f64, sine: &mut SineAt) -> f64 {
        self.torques.get(k).map_or(0.0, |p| p.torque_sharing_nm(t, sine))
    }

    /// (θ_ref, θ̇_ref, θ̈_ref) of actuator k (a hold at 0 without a move).
    pub fn reference(&self, k: usize, t: f64) -> (f64, f64, f64) {
        self.actuation.move_of(k).map_or((0.0, 0.0, 0.0), |m| m.at(t))
    }

    /// The actuator inputs at t into `out`: every τ_k(t), reference and
    /// feed-forward evaluated once.
    pub fn inputs(&self, t: f64, out: &mut ActuatorInputs) {
        let n = self.gains.len();
        out.applied_nm.clear();
        let mut sine = SineAt::default();
        out.applied_nm
            .extend((0..n).map(|k| self.applied_sharing_nm(k, t, &mut sine)));
        out.reference.clear();
        out.reference.extend((0..n).map(|k| self.reference(k, t)));
        out.feedforward_nm.clear();
        out.feedforward_nm.resize(n, 0.0);
        let Some(r) = &self.rigid else {
            return;
        };
        let acc_p = DVector::from_iterator(r.servos.len(), r.servos.iter().map(|&k| out.reference[k].2));
        let tau_f = DVector::from_iterator(r.free.len(), r.free.iter().map(|&k| out.applied_nm[k]));
        let tau_p = r.servo_torques(&acc_p, tau_f);
        for (i, &k) in r.servos.iter().enumerate() {
            if self.wants_feedforward(k) {
                out.feedforward_nm[k] = tau_p[i] - out.applied_nm[k];
            }
        }
    }

    /// f_k on θ_k for every actuator: τ_k(t) + k_p θ_ref + k_d θ̇_ref + τ_ff,k.
    pub fn forces(&self, inputs: &ActuatorInputs, out: &mut [f64]) {
        for (k, f) in out.iter_mut().enumerate() {
            *f =
                self.reference_force(k, inputs.applied_nm[k], inputs.reference[k]) + inputs.feedforward_nm[k];
        }
    }

    /// f_k(t) without the feed-forward: τ_k(t) + k_p θ_ref + k_d θ̇_ref.
    pub fn reference_forces(&self, t: f64, out: &mut [f64]) {
        for (k, f) in out.iter_mut().enumerate() {
            *f = self.reference_force(k, self.applied_nm(k, t), self.reference(k, t));
        }
    }

    fn reference_force(&self, k: usize, applied_nm: f64, (r, dr, _): (f64, f64, f64)) -> f64 {
        let (kp, kd) = self.gains[k];
        applied_nm + kp * r + kd * dr
    }

    /// Whether actuator k adds rigid feed-forward.
    pub fn wants_feedforward(&self, k: usize) -> bool {
        self.actuation.feedforward.get(k).copied().unwrap_or(false)
    }

    /// The actuator torques τ_k given θ_k and θ̇_k (servos: the PD law with
    /// its feed-forward; free: τ_k(t)) at the instant of `inputs`; locked
    /// actuators are left as they are.
    pub fn actuator_torques(
        &self,
        model: &Model,
        inputs: &ActuatorInputs,
        theta: &[f64],
        theta_dot: &[f64],
        out: &mut [f64],
    ) {
        for k in 0..out.len() {
            match model.arm.drive(k) {
                Drive::Locked => {}
                Drive::Free => out[k] = inputs.applied_nm[k],
                Drive::Servo {
                    stiffness_nm_rad,
                    damping_nms_rad,
                } => {
                    let (r, dr, _) = inputs.reference[k];
                    out[k] = stiffness_nm_rad * (r - theta[k])
                        + damping_nms_rad * (dr - theta_dot[k])
                        + inputs.feedforward_nm[k]
                        + inputs.applied_nm[k];
                }
            }
        }
    }
}

/// M_θθ partitioned into servos and free actuators; `None` without servos.
fn rigid_inverse(model: &Model) -> Option<RigidInverse> {
    let n = model.arm.links.len();
    let present: Vec<(usize, usize)> = (0..n)
        .filter_map(|k| model.dofs.theta[k].map(|i| (k, i)))
        .collect();
    let servos: Vec<(usize, usize)> = present
        .iter()
        .copied()
        .filter(|&(k, _)| matches!(model.arm.drive(k), Drive::Servo { .. }))
        .collect();
    let free: Vec<(usize, usize)> = present
        .iter()
        .copied()
        .filter(|&(k, _)| model.arm.drive(k) == Drive::Free)
        .collect();
    if servos.is_empty() {
        return None;
    }
    let block = |a: &[(usize, usize)], b: &[(usize, usize)]| {
        DMatrix::from_fn(a.len(), b.len(), |r, c| model.mass.get(a[r].1, b[c].1))
    };
    let m_ff = block(&free, &free);
    let m_ff_inv = if free.is_empty() {
        m_ff
    } else {
        m_ff.cholesky()?.inverse()
    };
    Some(RigidInverse {
        weight_p: DVector::zeros(servos.len()),
        weight_f: DVector::zeros(free.len()),
        m_pp: block(&servos, &servos),
        m_pf: block(&servos, &free),
        m_fp: block(&free, &servos),
        m_ff_inv,
        servos: servos.iter().map(|s| s.0).collect(),
        free: free.iter().map(|s| s.0).collect(),
    })
}
