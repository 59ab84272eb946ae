//! Drives (docs/problem-file.md, `[[drives]]`): servo stiffness and
//! locked joints against the exact continuous chain with torsional springs,
//! damped modes against analytic values and their own characteristic
//! equation, servo dynamics against an independent integrator.

use std::f64::consts::{PI, TAU};

use flexarm::analysis::{
    Actuation, ActuatorInputs, DirectNewmark, Loads, ModalBasis, Move, MoveShape, Rayleigh, Simulation,
    Stepper, TorqueProfile, damped_modes, damping_matrix, simulate, simulate_driven,
};
use flexarm::model::{Arm, Drive, Hub, Link, LumpedBody, Model};
use nalgebra::{Complex, DMatrix, DVector};

use crate::exact;

const E: f64 = 69.0e9;
const RHO: f64 = 2766.7;
const D: f64 = 0.01;

fn servo(kp: f64, kd: f64) -> Drive {
    Drive::Servo {
        stiffness_nm_rad: kp,
        damping_nms_rad: kd,
    }
}

fn one_link(elements: usize, hub_j: f64, drive: Drive) -> Arm {
    Arm {
        links: vec![Link::uniform(1.0, elements, E, RHO, D)],
        hub: Hub::Free { inertia_kg_m2: hub_j },
        joints: vec![],
        payload: LumpedBody::default(),
        drives: vec![drive],
        pose_rad: Vec::new(),
    }
}

/// Relative differences of the lowest `n` frequencies (rad/s).
fn worst(fe: &[f64], exact: &[f64], n: usize) -> f64 {
    (0..n)
        .map(|i| ((fe[i] - exact[i]) / exact[i]).abs())
        .fold(0.0, f64::max)
}

/// 100 elements: the fourth mode's Hermite error (κh)⁴/720 is ~2e-7.
const MESH_TOL: f64 = 1e-6;

/// A servo hub on a slewing link across the transition from free to
/// clamped (EI/L = 3.4 N·m/rad): the exact spring-hub frequency equation.
#[test]
fn servo_hub_matches_the_exact_spring_hub_across_the_transition() {
    for kp in [0.34, 3.4, 34.0] {
        let arm = one_link(100, 0.003, servo(kp, 0.0));
        let model = Model::new(arm.clone());
        assert_eq!(model.rigid_coordinates().len(), 0, "a servo leaves no rigid mode");
        let fe = ModalBasis::solve(&model, 4).unwrap().omega_rad_s();
        let exact = exact::natural_omegas(&arm, 4, 0.05 * fe[0]);
        assert!(
            worst(&fe, &exact, 4) < MESH_TOL,
            "k_p = {kp}: {:e}",
            worst(&fe, &exact, 4)
        );
    }
}

/// The limits by closed forms: k_p → 0 is the free slewing link (a slow
/// spring mode ω² = k_p / J₀, then the pinned-free roots tan x = tanh x),
/// k_p → ∞ the cantilever (βL = 1.8751, 4.6941, 7.8548).
#[test]
fn servo_hub_limits_are_the_free_and_the_clamped_link() {
    let m = RHO * PI * D * D / 4.0;
    let ei = E * PI * D.powi(4) / 64.0;
    let omega = |x: f64| x * x * (ei / m).sqrt();
    let kp = 1e-9;
    let fe = ModalBasis::solve(&Model::new(one_link(100, 0.0, servo(kp, 0.0))), 4)
        .unwrap()
        .omega_rad_s();
    let j0 = m / 3.0;
    assert!(
        (fe[0] - (kp / j0).sqrt()).abs() < 1e-6 * fe[0],
        "spring mode {}",
        fe[0]
    );
    for (i, x) in [
        3.926_602_312_047_919,
        7.068_582_745_628_732,
        10.210_176_122_813_031,
    ]
    .iter()
    .enumerate()
    {
        assert!(
            (fe[i + 1] - omega(*x)).abs() < MESH_TOL * omega(*x),
            "free mode {}",
            i + 1
        );
    }
    let fe = ModalBasis::solve(&Model::new(one_link(100, 0.0, servo(1e9, 0.0))), 3)
        .unwrap()
        .omega_rad_s();
    for (i, x) in [
        1.875_104_068_711_961,
        4.694_091_132_974_175,
        7.854_757_438_237_613,
    ]
    .iter()
    .enumerate()
    {
        assert!(
            (fe[i] - omega(*x)).abs() < MESH_TOL * omega(*x),
            "clamped mode {}: {}",
            i + 1,
            fe[i]
        );
    }
}

/// Two links: servos at hub and joint; a servo hub with a locked joint; a
/// locked hub with a servo joint; each against the exact chain.
#[test]
fn two_link_drives_match_the_exact_chain() {
    let body = |m: f64, j: f64| LumpedBody {
        mass_kg: m,
        inertia_kg_m2: j,
    };
    for drives in [
        vec![servo(40.0, 0.0), servo(8.0, 0.0)],
        vec![servo(40.0, 0.0), Drive::Locked],
        vec![Drive::Locked, servo(3.0, 0.0)],
        vec![Drive::Free, servo(3.0, 0.0)],
    ] {
        let arm = Arm {
            links: vec![
                Link::uniform(1.0, 100, E, RHO, 0.012),
                Link::uniform(0.8, 100, E, RHO, 0.008),
            ],
            hub: Hub::Free { inertia_kg_m2: 0.02 },
            joints: vec![body(0.1, 2e-4)],
            payload: body(0.05, 1e-5),
            drives: drives.clone(),
            pose_rad: Vec::new(),
        };
        let model = Model::new(arm.clone());
        let fe = ModalBasis::solve(&model, 4).unwrap().omega_rad_s();
        let exact = exact::natural_omegas(&arm, 4, 0.05 * fe[0]);
        assert!(
            worst(&fe, &exact, 4) < MESH_TOL,
            "{drives:?}: {:e}",
            worst(&fe, &exact, 4)
        );
    }
}

fn small_arm(drives: Vec<Drive>) -> Arm {
    Arm {
        links: vec![Link::uniform(1.0, 6, E, RHO, D), Link::uniform(1.0, 6, E, RHO, D)],
        hub: Hub::Free { inertia_kg_m2: 0.003 },
        joints: vec![LumpedBody {
            mass_kg: 0.004,
            inertia_kg_m2: 0.0,
        }],
        payload: LumpedBody {
            mass_kg: 0.009,
            inertia_kg_m2: 0.0,
        },
        drives,
        pose_rad: Vec::new(),
    }
}

/// Rayleigh damping alone is proportional: ζ_i = α/(2ω_i) + βω_i/2 of the
/// undamped modes, to roundoff of the dense solves (1e-8).
#[test]
fn rayleigh_damping_ratios_are_the_closed_form() {
    let model = Model::new(small_arm(vec![servo(20.0, 0.0), servo(5.0, 0.0)]));
    let rayleigh = Rayleigh {
        alpha: 0.8,
        beta: 2e-5,
    };
    let omega = ModalBasis::solve(&model, 8).unwrap().omega_rad_s();
    let damped = damped_modes(&model, &rayleigh, 10).unwrap().unwrap();
    for i in 0..8 {
        let zeta = rayleigh.damping_ratio(omega[i]);
        assert!(
            (damped[i].damping_ratio - zeta).abs() < 1e-8 * zeta.max(1e-3),
            "mode {}",
            i + 1
        );
        assert!((damped[i].natural_hz * TAU - omega[i]).abs() < 1e-8 * omega[i]);
    }
}

/// Rayleigh damping's closed-form roots, per mode, against the real Schur
/// form of the whole state-space matrix (the path servo dampers take), on
/// the seed arm: light damping, damping that overdamps the lowest modes
/// (α) or the highest (β), and both. Every eigenvalue pairs with one of
/// the other set to 1e-12 of the largest |s| (measured: 1.6e-14 at worst,
/// the Schur form's roundoff).
#[test]
fn proportional_damping_in_closed_form_is_the_schur_form() {
    let text =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/problems/paper_sine.toml")).unwrap();
    let model = Model::new(flexarm::problem::Problem::parse_str(&text).unwrap().arm);
    let basis = ModalBasis::dense(&model).unwrap();
    // (α, β, whether every elastic mode stays oscillatory)
    for (alpha, beta, light) in [
        (0.5, 1e-6, true),
        (400.0, 0.0, false),
        (0.0, 5e-4, false),
        (300.0, 2e-4, false),
    ] {
        let rayleigh = Rayleigh { alpha, beta };
        let closed = flexarm::analysis::proportional_eigenvalues(&basis, &rayleigh);
        let schur = flexarm::analysis::schur_eigenvalues(&model, &basis, &rayleigh).unwrap();
        assert_eq!(closed.len(), schur.len());
        let scale = schur.iter().fold(0.0f64, |m, s| m.max(s.norm()));
        // Each closed-form root with its nearest Schur eigenvalue not yet taken.
        let mut free = schur.clone();
        let mut worst = 0.0f64;
        for s in &closed {
            let (i, d) = free
                .iter()
                .map(|t| (s - t).norm())
                .enumerate()
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap();
            worst = worst.max(d);
            free.swap_remove(i);
        }
        assert!(worst < 1e-12 * scale, "α {alpha}, β {beta}: {:e}", worst / scale);
        // Light damping leaves every elastic mode oscillatory; the heavy
        // ones overdamp some (each then has two real roots), not all.
        let oscillatory = closed.iter().filter(|s| s.im > 0.0).count();
        let elastic = basis.eigenvalues.len() - basis.rigid;
        if light {
            assert_eq!(oscillatory, elastic, "α {alpha}, β {beta}");
        } else {
            assert!(
                0 < oscillatory && oscillatory < elastic,
                "α {alpha}, β {beta}: {oscillatory} of {elastic}"
            );
        }
    }
}

/// Servo dampers are not proportional. Every reported damped mode s is a
/// root of det(s²M + sC + K): the smallest singular value of that complex
/// matrix vanishes (relative to its largest) — an independent check of the
/// state-space solve; and a nearly rigid link on a PD hub is the damped
/// pendulum ω² = k_p/J, ζ = k_d / (2√(k_p J)).
#[test]
fn servo_damped_modes_solve_the_quadratic_eigenproblem() {
    let model = Model::new(small_arm(vec![servo(20.0, 0.4), servo(5.0, 0.05)]));
    let rayleigh = Rayleigh {
        alpha: 0.0,
        beta: 1e-6,
    };
    let (m, k, c) = (
        model.mass.to_dense(),
        model.stiffness.to_dense(),
        damping_matrix(&model, &rayleigh),
    );
    let damped = damped_modes(&model, &rayleigh, 10).unwrap().unwrap();
    assert!(damped.len() >= 10);
    for (i, d) in damped.iter().take(10).enumerate() {
        let w = d.natural_hz * TAU;
        let s = Complex::new(-d.damping_ratio * w, d.damped_hz * TAU);
        let q = DMatrix::from_fn(m.nrows(), m.ncols(), |r, col| {
            s * s * m[(r, col)] + s * c[(r, col)] + Complex::new(k[(r, col)], 0.0)
        });
        let sv = q.singular_values();
        let ratio = sv.min() / sv.max();
        assert!(ratio < 1e-10, "mode {}: σ_min/σ_max = {ratio:e}", i + 1);
    }
    // The damped pendulum: E × 1e6 makes the link rigid to (ω/ω_elastic)² ~ 1e-9.
    let (kp, kd) = (50.0, 0.6);
    let mut arm = one_link(8, 0.003, servo(kp, kd));
    arm.links[0].youngs_modulus_pa *= 1e6;
    let model = Model::new(arm.clone());
    let j = 0.003 + arm.links[0].mass_kg() / 3.0;
    let first = damped_modes(&model, &Rayleigh::default(), 1).unwrap().unwrap()[0];
    let (w, zeta) = ((kp / j).sqrt(), kd / (2.0 * (kp * j).sqrt()));
    assert!(
        (first.natural_hz * TAU - w).abs() < 1e-6 * w,
        "{} vs {w}",
        first.natural_hz * TAU
    );
    assert!(
        (first.damping_ratio - zeta).abs() < 1e-6 * zeta,
        "{} vs {zeta}",
        first.damping_ratio
    );
}

/// The RK4 reference for open-loop torques (see [`rk4_forced`]).
fn rk4(model: &Model, c: &DMatrix<f64>, torques: &[TorqueProfile], end: f64, dt: f64) -> DVector<f64> {
    let force = |t: f64| {
        let mut f = DVector::zeros(model.len());
        for (th, p) in model.dofs.theta.iter().zip(torques) {
            if let Some(i) = th {
                f[*i] = p.torque_nm(t);
            }
        }
        f
    };
    rk4_forced(model, c, &force, end, dt)
}

/// A servo-held arm (PD at both joints, non-proportional damping) under a
/// sine torque on top of the servos: Newmark on the physical coordinates
/// converges to the RK4 reference at second order, and the energy balance
/// (work of the torques = kinetic + elastic + dissipated) holds to the
/// scheme's O(Δt²).
#[test]
fn servo_dynamics_converge_to_an_independent_integrator() {
    let model = Model::new(small_arm(vec![servo(20.0, 0.3), servo(5.0, 0.05)]));
    let torques = [
        TorqueProfile::Sine {
            amplitude_nm: 0.5,
            duration_s: 0.4,
        },
        TorqueProfile::Sine {
            amplitude_nm: 0.1,
            duration_s: 0.4,
        },
    ];
    let rayleigh = Rayleigh {
        alpha: 0.0,
        beta: 1e-5,
    };
    let c = damping_matrix(&model, &rayleigh);
    let end = 0.5;
    let reference = rk4(&model, &c, &torques, end, 2e-6);
    let zero = vec![0.0; model.len()];
    let loads = Loads::open_loop(&model, &torques);
    let mut errors = Vec::new();
    for dt in [4e-4, 2e-4, 1e-4] {
        let sim = Simulation {
            end_time_s: end,
            time_step_s: dt,
            rayleigh,
            ..Simulation::default()
        };
        let mut nm = DirectNewmark::new(&model, &loads, &sim, &zero, &zero).unwrap();
        let (mut work, mut dissipated) = (0.0, 0.0);
        let power = |nm: &DirectNewmark, t: f64| -> (f64, f64) {
            let v = DVector::from_column_slice(&nm.v);
            let p: f64 = model
                .dofs
                .theta
                .iter()
                .zip(&torques)
                .filter_map(|(th, tq)| th.map(|i| tq.torque_nm(t) * nm.v[i]))
                .sum();
            (p, v.dot(&(&c * &v)))
        };
        let steps = (end / dt).round() as usize;
        let (mut p0, mut d0) = power(&nm, 0.0);
        for _ in 0..steps {
            nm.advance();
            let (p1, d1) = power(&nm, nm.time_s());
            work += 0.5 * dt * (p0 + p1);
            dissipated += 0.5 * dt * (d0 + d1);
            (p0, d0) = (p1, d1);
        }
        let q = DVector::from_column_slice(nm.state());
        errors.push((&q - &reference).amax() / reference.amax());
        let v = DVector::from_column_slice(&nm.v);
        let energy =
            0.5 * v.dot(&(model.mass.to_dense() * &v)) + 0.5 * q.dot(&(model.stiffness.to_dense() * &q));
        let balance = (work - energy - dissipated).abs() / work.abs();
        assert!(balance < 1e-3, "Δt = {dt}: energy balance off by {balance:e}");
    }
    for w in errors.windows(2) {
        let order = (w[0] / w[1]).log2();
        assert!((order - 2.0).abs() < 0.3, "errors {errors:?}: order {order}");
    }
    assert!(errors[2] < 1e-3, "{errors:?}");
}

fn cycloid(angle_rad: f64, duration_s: f64) -> Move {
    Move {
        angle_rad,
        duration_s,
        start_s: 0.1,
        shape: MoveShape::Cycloidal,
    }
}

/// Rigid feed-forward makes the rigid arm follow the reference exactly, so
/// a very stiff arm (E × 10⁴: its lowest mode ~100 × the move's content)
/// tracks it to < 1e-4 of the move with every shape, servos at both joints.
#[test]
fn a_stiff_arm_with_rigid_feedforward_tracks_its_moves() {
    for shape in [
        MoveShape::Cycloidal,
        MoveShape::Quintic,
        MoveShape::Trapezoidal { ramp_fraction: 0.3 },
    ] {
        let mut arm = small_arm(vec![servo(20.0, 0.5), servo(5.0, 0.1)]);
        arm.links.iter_mut().for_each(|l| l.youngs_modulus_pa *= 1e4);
        let model = Model::new(arm);
        let basis = ModalBasis::for_dynamics(&model, 6).unwrap();
        let moves = [(0.8, 1.0), (-0.5, 0.8)].map(|(a, d)| {
            Some(Move {
                shape,
                ..cycloid(a, d)
            })
        });
        let actuation = Actuation {
            moves: moves.to_vec(),
            feedforward: vec![true, true],
        };
        let torques = [TorqueProfile::None, TorqueProfile::None];
        let loads = Loads::new(&model, &torques, &actuation);
        let sim = Simulation {
            end_time_s: 1.5,
            time_step_s: 1e-4,
            ..Simulation::default()
        };
        let r = simulate_driven(&model, &basis, &loads, 1.1, &sim).unwrap();
        for (k, &(angle, _)) in [(0.8f64, 1.0), (-0.5, 0.8)].iter().enumerate() {
            let worst = r.theta_rad[k]
                .iter()
                .zip(&r.theta_ref_rad[k])
                .fold(0.0f64, |m, (th, rf)| m.max((th - rf).abs()));
            assert!(
                worst < 1e-4 * angle.abs(),
                "{shape:?} actuator {}: {worst:e}",
                k + 1
            );
            assert!((r.theta_ref_rad[k].last().unwrap() - angle).abs() < 1e-15);
        }
    }
}

/// Under gravity rigid feed-forward holds the rigid arm's weight too (the
/// torque that makes it follow θ_ref exactly), as the nonlinear model's
/// inverse dynamics does. The stiff arm of the test above, raised at
/// θ = (0.4, −0.3) in a vertical plane, servo-held with feed-forward and
/// no move: it starts at rest with its angles at the reference and stays
/// there, each servo's feed-forward (τ_k + k_p θ_k) being the weight's
/// moment about its joint in closed form (φ the absolute angles) to 1e-9.
/// The linear model holds the angles to 1e-9 of the 0.2–0.3 rad it sags
/// without feed-forward; the nonlinear one to 1e-5, its links bending by
/// ~1e-5 m under their weight, which moves the weight's lever arms (the
/// rigid feed-forward does not see that; measured 1.6e-6 of the sag).
/// Without the weight in the feed-forward the linear servos sagged by that
/// moment over k_p while the nonlinear ones held.
#[test]
fn rigid_feedforward_holds_the_weight_in_a_vertical_plane() {
    let g = 9.81;
    let (kp, pose) = ([20.0, 5.0], [0.4, -0.3]);
    let mut arm = small_arm(vec![servo(kp[0], 0.5), servo(kp[1], 0.1)]);
    arm.links.iter_mut().for_each(|l| l.youngs_modulus_pa *= 1e4);
    arm.pose_rad = pose.to_vec();
    let (m1, m2) = (arm.links[0].mass_kg(), arm.links[1].mass_kg());
    let (mj, mp) = (arm.joints[0].mass_kg, arm.payload.mass_kg);
    let (c1, c2) = (pose[0].cos(), (pose[0] + pose[1]).cos());
    // Links of 1 m: the moments of the outer link and the payload about
    // the joint, then everything about the hub.
    let elbow = g * (m2 * 0.5 + mp) * c2;
    let shoulder = g * (m1 * 0.5 + mj + m2 + mp) * c1 + elbow;
    let model = Model::new(arm);
    let actuation = Actuation {
        moves: vec![None, None],
        feedforward: vec![true, true],
    };
    let torques = [TorqueProfile::None, TorqueProfile::None];
    let loads = Loads::new(&model, &torques, &actuation).with_gravity(&model, g);
    // `static` under the same loads: the angles stay at the pose, the
    // links bend as when the servos sag (w is measured in the links' frames).
    let held = flexarm::analysis::solve_statics_under(&model, &loads.static_load().unwrap()).unwrap();
    let sagging = flexarm::analysis::solve_statics(&model, g).unwrap();
    for k in 0..2 {
        let sag = [shoulder, elbow][k] / kp[k];
        assert!(
            (sagging.theta_rad[k] + sag).abs() < 1e-9 * sag,
            "{} vs {}",
            sagging.theta_rad[k],
            -sag
        );
        assert!(
            held.theta_rad[k].abs() < 1e-12 * sag,
            "static θ{}: {}",
            k + 1,
            held.theta_rad[k]
        );
        let (a, b) = (held.tip_deflection_m[k], sagging.tip_deflection_m[k]);
        assert!((a - b).abs() < 1e-12 * b.abs(), "tip {}: {a} vs {b}", k + 1);
    }
    for (sim, angle_tolerance) in [
        (Simulation::default(), 1e-9),
        (
            Simulation {
                model: flexarm::analysis::Equations::Nonlinear,
                ..Simulation::default()
            },
            1e-5,
        ),
    ] {
        let sim = Simulation {
            end_time_s: 0.2,
            time_step_s: 1e-3,
            ..sim
        };
        let basis = ModalBasis::for_dynamics(&model, 6).unwrap();
        let r = simulate_driven(&model, &basis, &loads, 0.0, &sim).unwrap();
        for (k, moment) in [shoulder, elbow].into_iter().enumerate() {
            let sag = moment / kp[k];
            let turned = r.theta_rad[k].iter().fold(0.0f64, |m, v| m.max(v.abs()));
            assert!(
                turned < angle_tolerance * sag,
                "{:?} θ{}: {turned:e} of a {sag} rad sag",
                sim.model,
                k + 1
            );
            let feedforward = r.tau_nm[k][0] + kp[k] * r.theta_rad[k][0];
            assert!(
                (feedforward - moment).abs() < 1e-9 * moment,
                "{:?} τ_ff{}: {feedforward} vs {moment} N·m",
                sim.model,
                k + 1
            );
        }
    }
}

/// A servo move with feed-forward on the flexible arm: Newmark converges
/// to an independent RK4 integration of the same forced system at second
/// order, in the joint angles and tip deflections.
#[test]
fn a_servo_move_converges_to_an_independent_integrator() {
    let model = Model::new(small_arm(vec![servo(20.0, 0.3), servo(5.0, 0.05)]));
    let actuation = Actuation {
        moves: vec![Some(cycloid(0.4, 0.3)), Some(cycloid(-0.2, 0.3))],
        feedforward: vec![true, true],
    };
    let torques = [TorqueProfile::None, TorqueProfile::None];
    let loads = Loads::new(&model, &torques, &actuation);
    let n = model.arm.links.len();
    let force = |t: f64| {
        let (mut f, mut inputs) = (vec![0.0; n], ActuatorInputs::default());
        loads.inputs(t, &mut inputs);
        loads.forces(&inputs, &mut f);
        let mut q = DVector::zeros(model.len());
        for (th, v) in model.dofs.theta.iter().zip(f) {
            if let Some(i) = th {
                q[*i] = v;
            }
        }
        q
    };
    let c = damping_matrix(&model, &Rayleigh::default());
    let end = 0.5;
    let reference = rk4_forced(&model, &c, &force, end, 2e-6);
    let zero = vec![0.0; model.len()];
    let mut errors = Vec::new();
    for dt in [1e-4, 5e-5, 2.5e-5] {
        let sim = Simulation {
            end_time_s: end,
            time_step_s: dt,
            ..Simulation::default()
        };
        let mut nm = DirectNewmark::new(&model, &loads, &sim, &zero, &zero).unwrap();
        for _ in 0..(end / dt).round() as usize {
            nm.advance();
        }
        let q = nm.state();
        // Angles relative to the larger move (0.4 rad), tip deflections
        // relative to the larger of the two at the end.
        let thetas: Vec<usize> = model.dofs.theta.iter().flatten().copied().collect();
        let tips: Vec<usize> = (0..2).map(|k| model.dofs.tip_deflection(k)).collect();
        let tip_scale = tips.iter().fold(0.0f64, |m, &i| m.max(reference[i].abs()));
        let err_theta = thetas
            .iter()
            .fold(0.0f64, |m, &i| m.max((q[i] - reference[i]).abs() / 0.4));
        let err_tip = tips
            .iter()
            .fold(0.0f64, |m, &i| m.max((q[i] - reference[i]).abs() / tip_scale));
        errors.push((err_theta, err_tip));
    }
    // Measured: angles 7.2e-6, 1.5e-6, 4.1e-7 (orders 2.3, 1.9); tips
    // 1.5e-3, 3.0e-4, 4.7e-5 (2.4, 2.7: the modes the move's jerk excites
    // are still entering the asymptotic range, so the ratio overshoots).
    for w in errors.windows(2) {
        let (order_theta, order_tip) = ((w[0].0 / w[1].0).log2(), (w[0].1 / w[1].1).log2());
        assert!(
            (order_theta - 2.0).abs() < 0.3,
            "errors {errors:?}: angle order {order_theta}"
        );
        assert!(order_tip > 1.7, "errors {errors:?}: tip order {order_tip}");
    }
}

/// A locked joint's column is the brake's holding torque: on a nearly
/// rigid arm turned by a hub torque, M₂₁ θ̈₁ of the rigid arm with
/// θ̈₁ = τ / J (by hand: the outer link and payload about the hub and the
/// joint), within 1e-3 (the arm's flexibility).
#[test]
fn the_brake_torque_of_a_locked_joint_is_the_rigid_coupling() {
    let mut arm = small_arm(vec![Drive::Free, Drive::Locked]);
    arm.links.iter_mut().for_each(|l| l.youngs_modulus_pa *= 1e4);
    let (l1, l2) = (1.0, 1.0);
    let (m1, m2) = (arm.links[0].mass_kg(), arm.links[1].mass_kg());
    let (mj, mp, jh) = (arm.joints[0].mass_kg, arm.payload.mass_kg, 0.003);
    let j_total = jh
        + m1 * l1 * l1 / 3.0
        + mj * l1 * l1
        + m2 * (l1 * l1 + l1 * l2 + l2 * l2 / 3.0)
        + mp * (l1 + l2).powi(2);
    let m21 = m2 * (l1 * l2 / 2.0 + l2 * l2 / 3.0) + mp * l2 * (l1 + l2);
    let model = Model::new(arm);
    let basis = ModalBasis::for_dynamics(&model, 6).unwrap();
    let tau = 0.3;
    // A ramp to τ, and stiffness-proportional damping that removes the
    // stiff arm's vibration (its modes are overdamped), leave the rigid motion.
    let torques = [
        TorqueProfile::Table {
            times_s: vec![0.0, 0.1, 0.5],
            values_nm: vec![0.0, tau, tau],
        },
        TorqueProfile::None,
    ];
    let sim = Simulation {
        end_time_s: 0.4,
        time_step_s: 1e-4,
        rayleigh: Rayleigh {
            alpha: 0.0,
            beta: 1e-5,
        },
        ..Simulation::default()
    };
    let r = simulate(&model, &basis, &torques, &sim).unwrap();
    let expected = m21 * tau / j_total;
    let at = r.time_s.iter().position(|&t| t >= 0.3).unwrap();
    let brake = r.tau_nm[1][at];
    assert!(
        (brake - expected).abs() < 1e-3 * expected,
        "{brake} vs {expected}"
    );
    assert!(
        (r.tau_nm[0][at] - tau).abs() < 1e-15,
        "a free actuator's torque is its profile"
    );
}

/// q̇ = v, M v̇ = f(t) − C v − K q by classical RK4 at a step far below
/// the highest mode's period: the independent reference for Newmark.
fn rk4_forced(
    model: &Model,
    c: &DMatrix<f64>,
    force: &dyn Fn(f64) -> DVector<f64>,
    end: f64,
    dt: f64,
) -> DVector<f64> {
    let n = model.len();
    let m = model.mass.to_dense().cholesky().unwrap();
    let k = model.stiffness.to_dense();
    let rhs = |t: f64, q: &DVector<f64>, v: &DVector<f64>| (v.clone(), m.solve(&(force(t) - c * v - &k * q)));
    let (mut q, mut v) = (DVector::zeros(n), DVector::zeros(n));
    for s in 0..(end / dt).round() as usize {
        let t = s as f64 * dt;
        let (k1q, k1v) = rhs(t, &q, &v);
        let (k2q, k2v) = rhs(t + dt / 2.0, &(&q + &k1q * (dt / 2.0)), &(&v + &k1v * (dt / 2.0)));
        let (k3q, k3v) = rhs(t + dt / 2.0, &(&q + &k2q * (dt / 2.0)), &(&v + &k2v * (dt / 2.0)));
        let (k4q, k4v) = rhs(t + dt, &(&q + &k3q * dt), &(&v + &k3v * dt));
        q += (k1q + k2q * 2.0 + k3q * 2.0 + k4q) * (dt / 6.0);
        v += (k1v + k2v * 2.0 + k3v * 2.0 + k4v) * (dt / 6.0);
    }
    q
}

/// Modal Newmark with the servo dampers' coupling (Woodbury) is the same
/// scheme as physical Newmark with C = βK + D: their responses agree to
/// roundoff (1e-9 of the peak over 4000 steps).
#[test]
fn coupled_modal_newmark_equals_physical_newmark() {
    let model = Model::new(small_arm(vec![servo(20.0, 0.3), servo(5.0, 0.05)]));
    let basis = ModalBasis::for_dynamics(&model, 6).unwrap();
    assert!(basis.is_complete());
    let actuation = Actuation {
        moves: vec![Some(cycloid(0.4, 0.3)), Some(cycloid(-0.2, 0.3))],
        feedforward: vec![true, false],
    };
    let torques = [
        TorqueProfile::Sine {
            amplitude_nm: 0.1,
            duration_s: 0.2,
        },
        TorqueProfile::None,
    ];
    let loads = Loads::new(&model, &torques, &actuation);
    let sim = Simulation {
        end_time_s: 0.4,
        time_step_s: 1e-4,
        rayleigh: Rayleigh {
            alpha: 0.3,
            beta: 1e-5,
        },
        ..Simulation::default()
    };
    let zero = vec![0.0; model.len()];
    let (worst, peak) = modal_and_physical_gap(&model, &basis, &loads, &sim, &zero, 4000);
    assert!(worst < 1e-9 * peak, "{worst:e} of {peak:e}");
}

/// Modal and physical-coordinate Newmark from rest at `start` over `steps`
/// steps: the largest gap between their coordinates, and the largest
/// motion away from `start`.
fn modal_and_physical_gap(
    model: &Model,
    basis: &ModalBasis,
    loads: &Loads,
    sim: &Simulation,
    start: &[f64],
    steps: usize,
) -> (f64, f64) {
    let zero = vec![0.0; model.len()];
    let mut modal = flexarm::analysis::ModalNewmark::new(model, basis, loads, sim, start, &zero);
    let mut direct = DirectNewmark::new(model, loads, sim, start, &zero).unwrap();
    let (mut worst, mut peak) = (0.0f64, 0.0f64);
    for _ in 0..steps {
        modal.advance();
        Stepper::advance(&mut direct);
        let (q, _) = modal.physical_state();
        for ((a, b), s) in q.iter().zip(direct.state()).zip(start) {
            worst = worst.max((a - b).abs());
            peak = peak.max((b - s).abs());
        }
    }
    (worst, peak)
}

/// Under gravity too: the physical-coordinate integrator (models past
/// 500 unknowns) left gravity out of its forces, so a vertical arm started
/// in its sagged equilibrium sprang up and drifted (the tube arm at 200
/// elements per link: θ₁ from −0.0127 to −6.3 rad in 4 s, where the modal
/// path holds it). Both integrators from the equilibrium under a sine
/// disturbance agree to roundoff, and without one the direct path stays
/// in the equilibrium; with the servos sagging, or holding the weight by
/// feed-forward (which also cancels a known torque on a servo: there the
/// disturbance is a move).
#[test]
fn physical_newmark_carries_gravity_as_modal_newmark_does() {
    for feedforward in [false, true] {
        physical_newmark_under_gravity(feedforward);
    }
}

fn physical_newmark_under_gravity(feedforward: bool) {
    let model = Model::new(small_arm(vec![servo(20.0, 0.3), servo(5.0, 0.05)]));
    let basis = ModalBasis::for_dynamics(&model, 6).unwrap();
    assert!(basis.is_complete());
    let hold = Actuation {
        moves: vec![None, None],
        feedforward: vec![feedforward; 2],
    };
    let torques = [
        TorqueProfile::Sine {
            amplitude_nm: 0.1,
            duration_s: 0.2,
        },
        TorqueProfile::None,
    ];
    let sim = Simulation {
        end_time_s: 0.4,
        time_step_s: 1e-4,
        ..Simulation::default()
    };
    let zero = vec![0.0; model.len()];
    let still = Loads::new(&model, &[], &hold).with_gravity(&model, 9.81);
    let start = still.equilibrium().unwrap().to_vec();
    let mut resting = DirectNewmark::new(&model, &still, &sim, &start, &zero).unwrap();
    let sag = start.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    for _ in 0..4000 {
        Stepper::advance(&mut resting);
    }
    let moved = resting
        .state()
        .iter()
        .zip(&start)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(
        moved < 1e-12 * sag,
        "{feedforward}: moved {moved:e} of a sag of {sag:e}"
    );
    let moving = Actuation {
        moves: vec![None, feedforward.then(|| cycloid(0.2, 0.2))],
        ..hold.clone()
    };
    let loads = Loads::new(&model, &torques, &moving).with_gravity(&model, 9.81);
    let (worst, peak) = modal_and_physical_gap(&model, &basis, &loads, &sim, &start, 4000);
    assert!(worst < 1e-9 * peak, "{feedforward}: {worst:e} of {peak:e}");
}

/// The damped modes against the plain first-order form of the same M, K
/// and C, [0 I; −M⁻¹K −M⁻¹C], by a dense general eigensolver (nalgebra's
/// real Schur form; the library's own solve uses the modal form instead).
/// The plain form is non-normal with a spread of ω_max², so its
/// eigenvalues carry ~1e-7 of roundoff (measured); two Newton steps on
/// det(s²M + sC + K) = 0 (s ← s − 1/tr(Q⁻¹ Q′)) take them to roundoff
/// before the comparison. Measured agreement then: ω to 8e-13, ζ to 1.4e-12.
#[test]
fn damping_ratios_match_the_plain_first_order_system() {
    const FIRST_ORDER_TOL: f64 = 1e-10;
    let model = Model::new(small_arm(vec![servo(20.0, 0.4), servo(5.0, 0.05)]));
    let rayleigh = Rayleigh {
        alpha: 0.3,
        beta: 1e-6,
    };
    let (m, k, c) = (
        model.mass.to_dense(),
        model.stiffness.to_dense(),
        damping_matrix(&model, &rayleigh),
    );
    let n = m.nrows();
    let m_inv = m.try_inverse().unwrap();
    let (mk, mc) = (&m_inv * &k, &m_inv * &c);
    let a = DMatrix::from_fn(2 * n, 2 * n, |r, col| match (r < n, col < n) {
        (true, true) => 0.0,
        (true, false) => f64::from(u8::from(col - n == r)),
        (false, true) => -mk[(r - n, col)],
        (false, false) => -mc[(r - n, col - n)],
    });
    let mut s: Vec<Complex<f64>> = a
        .complex_eigenvalues()
        .iter()
        .copied()
        .filter(|s| s.im > 1e-6)
        .collect();
    s.sort_by(|x, y| x.norm().total_cmp(&y.norm()));
    let complex = |a: &DMatrix<f64>| a.map(|v| Complex::new(v, 0.0));
    let (mc_, cc, kc) = (
        complex(&model.mass.to_dense()),
        complex(&c),
        complex(&model.stiffness.to_dense()),
    );
    let newton = |mut s: Complex<f64>| {
        for _ in 0..2 {
            let q = &mc_ * (s * s) + &cc * s + &kc;
            let dq = &mc_ * (s * 2.0) + &cc;
            let step = q.lu().solve(&dq).unwrap().trace();
            s -= Complex::new(1.0, 0.0) / step;
        }
        s
    };
    let damped = damped_modes(&model, &rayleigh, 8).unwrap().unwrap();
    for (i, (d, s)) in damped.iter().zip(&s).take(8).enumerate() {
        let plain = *s;
        let s = newton(plain);
        // The plain form alone is off by ~1e-7: the refinement matters.
        assert!((plain - s).norm() < 1e-5 * s.norm());
        let (w, zeta) = (s.norm(), -s.re / s.norm());
        let dw = (d.natural_hz * TAU - w).abs() / w;
        let dz = (d.damping_ratio - zeta).abs() / zeta;
        assert!(
            dw < FIRST_ORDER_TOL && dz < FIRST_ORDER_TOL,
            "mode {}: {dw:e}, {dz:e}",
            i + 1
        );
    }
}

/// Large models get their damped modes from a projection on the lowest
/// undamped modes, enlarged until it converges: on the servo-held seed arm
/// at 40 elements per link (162 unknowns, past the dense limit) with
/// stiffness-proportional damping on top, the lowest eight agree with the
/// dense state-space solve on the complete basis. And a model far past
/// the projection's largest basis (2002 unknowns) gets its damping ratios.
#[test]
fn projected_damped_modes_of_a_large_model_match_the_complete_basis() {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/problems/servo_hold.toml"))
        .unwrap()
        .replace("elements = 10", "elements = 40");
    let problem = flexarm::problem::Problem::parse_str(&text).unwrap();
    let model = Model::new(problem.arm.clone());
    assert!(model.len() > flexarm::analysis::DENSE_MAX_DOFS);
    let rayleigh = Rayleigh {
        alpha: 0.0,
        beta: 2e-6,
    };
    let projected = damped_modes(&model, &rayleigh, 8).unwrap().unwrap();
    let complete =
        flexarm::analysis::state_space_modes(&model, &ModalBasis::dense(&model).unwrap(), &rayleigh).unwrap();
    for i in 0..8 {
        let (p, c) = (projected[i], complete[i]);
        let df = (p.natural_hz - c.natural_hz).abs() / c.natural_hz;
        let dz = (p.damping_ratio - c.damping_ratio).abs() / c.damping_ratio;
        assert!(
            df < PROJECTED_DAMPED_TOL && dz < PROJECTED_DAMPED_TOL,
            "mode {}: {df:e}, {dz:e}",
            i + 1
        );
    }
    let fine = text.replace("elements = 40", "elements = 500");
    let model = Model::new(flexarm::problem::Problem::parse_str(&fine).unwrap().arm);
    let fine = damped_modes(&model, &rayleigh, 6)
        .unwrap()
        .expect("the projection converges");
    for i in 0..6 {
        // The same arm, converged in the mesh to ~1e-6 at these modes.
        let rel = (fine[i].natural_hz - projected[i].natural_hz).abs() / projected[i].natural_hz;
        assert!(rel < 1e-4, "mode {}: {rel:e}", i + 1);
    }
}
/// Measured: 2.8e-10 in f and 6.2e-10 in ζ at worst; the dense
/// state-space solve on the complete basis (324 × 324, entries up to
/// ω_max) is the noisier of the two (successive projections agree to
/// 4e-11).
const PROJECTED_DAMPED_TOL: f64 = 1e-8;
