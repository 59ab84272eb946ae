//! Statics under gravity (docs/model.md, "Statics"): the FE equilibrium
//! against beam closed forms and a servo's hand-derived sag.

use std::f64::consts::PI;

use flexarm::analysis::{ModalBasis, solve_statics, weight_stiffness};
use flexarm::model::{Arm, Drive, Hub, Link, LumpedBody, Model};

const G: f64 = 9.81;
const E: f64 = 69e9;
const RHO: f64 = 2766.7;
const D: f64 = 0.01;

/// Hermite elements with consistent loads give the exact nodal
/// deflections of a beam under polynomial loads (the cubic interpolates
/// the exact solution at the nodes); what remains is the solve's roundoff,
/// eps · κ(K) with κ ~ (elements)⁴ ≈ 3e6 at 40 elements: ~5e-10
/// (measured 1.4e-10).
const NODAL_TOL: f64 = 1e-9;

fn body(mass_kg: f64) -> LumpedBody {
    LumpedBody {
        mass_kg,
        inertia_kg_m2: 0.0,
    }
}

fn arm(links: Vec<Link>, hub: Hub, joints: Vec<LumpedBody>, payload: f64, drives: Vec<Drive>) -> Arm {
    Arm {
        links,
        hub,
        joints,
        payload: body(payload),
        drives,
        pose_rad: Vec::new(),
    }
}

/// A horizontal cantilever under its weight q = ρAg and a tip mass P/g:
/// w(L) = −(qL⁴/8EI + PL³/3EI) and root stress (qL²/2 + PL) c / I. The
/// root moment is the element end's, linear in an element against the
/// exact quadratic: off by about q h²/12 (measured 4e-5 relative at 40
/// elements, h = 2.5 cm).
#[test]
fn cantilever_under_self_weight_and_a_tip_load() {
    const ROOT_STRESS_TOL: f64 = 1e-4;
    let (len, tip_mass) = (1.2, 0.15);
    let a = arm(
        vec![Link::uniform(len, 40, E, RHO, D)],
        Hub::Clamped,
        vec![],
        tip_mass,
        vec![],
    );
    let s = solve_statics(&Model::new(a), G).unwrap();
    let (area, inertia) = (PI * D * D / 4.0, PI * D.powi(4) / 64.0);
    let (q, p) = (RHO * area * G, tip_mass * G);
    let tip = -(q * len.powi(4) / (8.0 * E * inertia) + p * len.powi(3) / (3.0 * E * inertia));
    assert!(
        (s.tip_deflection_m[0] - tip).abs() < NODAL_TOL * tip.abs(),
        "{} vs {tip}",
        s.tip_deflection_m[0]
    );
    let root = (q * len * len / 2.0 + p * len) * (D / 2.0) / inertia;
    let peak = s.peak_stress(0).unwrap();
    assert_eq!(peak.x_m, 0.0);
    let rel = (peak.stress_pa.abs() - root).abs() / root;
    assert!(rel < ROOT_STRESS_TOL, "{} vs {root} ({rel:e})", peak.stress_pa);
    // Bending down: w'' = −qL²/2EI − PL/EI < 0 at the root, and M, σ
    // signed like it.
    assert!(peak.moment_nm < 0.0 && peak.stress_pa < 0.0);
}

/// A locked joint is a rigid connection: two equal links in line with the
/// joint locked are one cantilever of length 2L with a point mass m_j at
/// L: w(2L) = −(q(2L)⁴/8EI + m_j g · 5L³/6EI + m_p g (2L)³/3EI).
#[test]
fn a_locked_joint_makes_one_cantilever() {
    let (len, joint, tip_mass) = (0.7, 0.2, 0.05);
    let link = Link::uniform(len, 20, E, RHO, D);
    let a = arm(
        vec![link.clone(), link],
        Hub::Clamped,
        vec![body(joint)],
        tip_mass,
        vec![Drive::Free, Drive::Locked],
    );
    let s = solve_statics(&Model::new(a), G).unwrap();
    let ei = E * PI * D.powi(4) / 64.0;
    let q = RHO * PI * D * D / 4.0 * G;
    let total = 2.0 * len;
    // Link 2's tip deflection in its frame, plus link 1's tip motion
    // carried along: with the joint locked the frames stay aligned, so
    // the absolute tip is w_1(L) + L w_1'(L) + w_2(L).
    let tip_abs = s
        .points
        .iter()
        .rfind(|p| p.link == 0)
        .map(|p| p.w_m + len * p.slope_rad)
        .unwrap()
        + s.tip_deflection_m[1];
    let exact = -(q * total.powi(4) / (8.0 * ei)
        + joint * G * 5.0 * len.powi(3) / (6.0 * ei)
        + tip_mass * G * total.powi(3) / (3.0 * ei));
    assert!(
        (tip_abs - exact).abs() < NODAL_TOL * exact.abs(),
        "{tip_abs} vs {exact}"
    );
}

/// A nearly rigid link (E × 1e6) on a servo hub sags by the gravity
/// moment over the servo stiffness: θ = −g (m L/2 + m_p L) / k_p, the
/// link's own bending adding (k_p L / EI)-small corrections (~1e-7).
#[test]
fn a_servo_hub_sags_by_the_gravity_moment_over_its_stiffness() {
    let (len, kp, tip_mass) = (0.8, 40.0, 0.1);
    let a = arm(
        vec![Link::uniform(len, 10, E * 1e6, RHO, D)],
        Hub::Free { inertia_kg_m2: 0.01 },
        vec![],
        tip_mass,
        vec![Drive::Servo {
            stiffness_nm_rad: kp,
            damping_nms_rad: 0.0,
        }],
    );
    let model = Model::new(a);
    let m = model.arm.links[0].mass_kg();
    let s = solve_statics(&model, G).unwrap();
    let sag = -G * (m * len / 2.0 + tip_mass * len) / kp;
    assert!(
        (s.theta_rad[0] - sag).abs() < 1e-6 * sag.abs(),
        "{} vs {sag}",
        s.theta_rad[0]
    );
    // A free hub cannot hold the arm.
    let mut free = model.arm.clone();
    free.drives = vec![Drive::Free];
    assert!(solve_statics(&Model::new(free), G).is_err());
}

/// The weight's stiffness (docs/model.md, "Range of the linear model"),
/// which the linear model leaves out, against three closed forms. A nearly
/// rigid link (E × 1e4) on a servo hub, upright and hanging, is a
/// pendulum: ω² = (k_p ∓ k*)/J with k* = g (m L/2 + m_p L) and
/// J = J_h + m L²/3 + m_p L² (the bending lowers ω² by (k_p L/EI)-small
/// amounts: 3.5e-4 at E × 100, 4e-6 at E × 1e4, as 1/E), and upright
/// below k* the pose is unstable. A light
/// column (ρ = 1, its mass 2e-5 of the tip's) clamped upright under a tip
/// mass has the lateral stiffness P α / (tan αL − αL), α² = P/EI: stable
/// below Euler's P_cr = π² EI/4L², not above. Level, the weight has no
/// stiffness at the pose. The second differences carry ~1e-8.
#[test]
fn the_weight_stiffens_a_hanging_arm_softens_an_upright_one_and_buckles_a_column() {
    const PENDULUM_TOL: f64 = 1e-5;
    const COLUMN_TOL: f64 = 1e-4;
    let omega2 = |a: Arm| {
        let model = Model::new(a);
        let basis = ModalBasis::solve(&model, 6).unwrap();
        weight_stiffness(&model, &basis, G).unwrap()
    };
    let (len, j_hub, tip_mass) = (0.8, 0.01, 0.1);
    let pendulum = |pose: f64, kp: f64| {
        let mut a = arm(
            vec![Link::uniform(len, 10, E * 1e4, RHO, D)],
            Hub::Free { inertia_kg_m2: j_hub },
            vec![],
            tip_mass,
            vec![Drive::Servo {
                stiffness_nm_rad: kp,
                damping_nms_rad: 0.0,
            }],
        );
        a.pose_rad = vec![pose];
        a
    };
    let m = pendulum(0.0, 1.0).links[0].mass_kg();
    let k_star = G * (m * len / 2.0 + tip_mass * len);
    let j = j_hub + m * len * len / 3.0 + tip_mass * len * len;
    for (pose, sign) in [(PI / 2.0, -1.0), (-PI / 2.0, 1.0)] {
        let kp = 2.0 * k_star;
        let w = omega2(pendulum(pose, kp));
        let exact = (kp + sign * k_star) / j;
        assert!(
            (w.with_weight / exact - 1.0).abs() < PENDULUM_TOL,
            "pose {pose}: {} vs {exact}",
            w.with_weight
        );
        assert!((w.without / (kp / j) - 1.0).abs() < PENDULUM_TOL, "{w:?}");
    }
    assert!(omega2(pendulum(PI / 2.0, 0.9 * k_star)).with_weight < 0.0);
    let level = omega2(pendulum(0.0, 2.0 * k_star));
    assert!(
        (level.with_weight / level.without - 1.0).abs() < 1e-6,
        "{level:?}"
    );
    let ei = E * PI * D.powi(4) / 64.0;
    let p_cr = PI * PI * ei / (4.0 * len * len);
    let column = |p: f64| {
        let mut a = arm(
            vec![Link::uniform(len, 20, E, 1.0, D)],
            Hub::Clamped,
            vec![],
            p / G,
            vec![],
        );
        a.pose_rad = vec![PI / 2.0];
        omega2(a).with_weight
    };
    for share in [0.3, 0.8] {
        let p = share * p_cr;
        let alpha = (p / ei).sqrt();
        let exact = p * alpha / ((alpha * len).tan() - alpha * len) / (p / G);
        let found = column(p);
        assert!(
            (found / exact - 1.0).abs() < COLUMN_TOL,
            "P = {share} P_cr: {found} vs {exact}"
        );
    }
    assert!(column(0.95 * p_cr) > 0.0 && column(1.05 * p_cr) < 0.0);
}

/// At a pose the weight acts on the lateral direction by cos ψ: a
/// cantilever raised by 45° deflects cos 45° times as much as the level
/// one, and a vertical one not at all (its weight is axial, and the
/// linear model's links are axially rigid).
#[test]
fn a_raised_cantilever_carries_the_lateral_part_of_its_weight() {
    let tip = |pose: f64| {
        let mut a = arm(
            vec![Link::uniform(1.0, 16, E, RHO, D)],
            Hub::Clamped,
            vec![],
            0.1,
            vec![],
        );
        a.pose_rad = vec![pose];
        solve_statics(&Model::new(a), G).unwrap().tip_deflection_m[0]
    };
    let level = tip(0.0);
    let raised = tip(std::f64::consts::FRAC_PI_4);
    assert!((raised - level * std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-12 * level.abs());
    assert!(tip(std::f64::consts::FRAC_PI_2).abs() < 1e-15 * level.abs());
}

mod dynamics_under_gravity {
    use super::*;
    use flexarm::analysis::{Actuation, Loads, ModalBasis, Simulation, TorqueProfile, simulate_driven};

    /// A two-link arm in a vertical plane: servo hub, locked or servo joint.
    fn vertical(joint: Drive) -> Arm {
        arm(
            vec![Link::uniform(0.8, 8, E, RHO, D), Link::uniform(0.6, 6, E, RHO, D)],
            Hub::Free { inertia_kg_m2: 0.02 },
            vec![body(0.05)],
            0.03,
            vec![
                Drive::Servo {
                    stiffness_nm_rad: 60.0,
                    damping_nms_rad: 0.5,
                },
                joint,
            ],
        )
    }

    fn sim() -> Simulation {
        Simulation {
            end_time_s: 0.5,
            time_step_s: 1e-4,
            ..Simulation::default()
        }
    }

    /// Released at rest in its static equilibrium, the arm stays there:
    /// the response is the static solution at every step (roundoff), and
    /// the locked joint's brake holds the weight outboard of it, g (m₂L₂/2
    /// + m_p L₂), by hand.
    #[test]
    fn at_rest_in_equilibrium_the_arm_stays_and_the_brake_holds_the_weight() {
        let model = Model::new(vertical(Drive::Locked));
        let basis = ModalBasis::for_dynamics(&model, 6).unwrap();
        let none = vec![TorqueProfile::None; 2];
        let actuation = Actuation::default();
        let loads = Loads::new(&model, &none, &actuation).with_gravity(&model, G);
        let r = simulate_driven(&model, &basis, &loads, 0.0, &sim()).unwrap();
        let st = solve_statics(&model, G).unwrap();
        let last = r.time_s.len() - 1;
        assert!((r.theta_rad[0][last] - st.theta_rad[0]).abs() < 1e-12 * st.theta_rad[0].abs());
        for k in 0..2 {
            assert!((r.tip_m[k][last] - st.tip_deflection_m[k]).abs() < 1e-10 * st.tip_deflection_m[k].abs());
        }
        let m2 = model.arm.links[1].mass_kg();
        let weight = G * (m2 * 0.6 / 2.0 + 0.03 * 0.6);
        // The brake's torque balances the weight's moment about the joint
        // (in the linear model, about the straight configuration).
        let brake = r.tau_nm[1][last];
        // Exact loads; q̈ is roundoff at rest.
        assert!((brake - weight).abs() < 1e-9 * weight, "{brake} vs {weight}");
    }

    /// Each link's peak stress over a run, recorded from the samples.
    fn peak_stress(
        model: &Model,
        basis: &ModalBasis,
        loads: &Loads<'_>,
        sim: &Simulation,
    ) -> Vec<flexarm::analysis::StressPeak> {
        use flexarm::analysis::{MetricsRecorder, integrate};
        let links = model.arm.links.len();
        let yields = model.arm.links.iter().map(|l| l.yield_strength_pa).collect();
        let mut m = MetricsRecorder::new(links, 0.0, sim.time_step_s, 1e-4, &[])
            .with_stress(flexarm::model::stress_rows(model).0, yields);
        integrate(model, basis, loads, sim, &mut |s| {
            m.push(s);
            Ok(())
        })
        .unwrap();
        m.finish().peak_stress
    }

    /// At rest in its static equilibrium the run's peak stress of each
    /// link is the static peak stress (checked against the beam closed
    /// forms above), at the same point, with the safety factor against the
    /// yield strength. Tolerance 1e-8: the stress is a second derivative,
    /// summed over the complete modal basis, where the stiff modes' terms
    /// cancel (measured 2e-9; the tip deflections agree to 1e-10).
    #[test]
    fn at_rest_the_peak_stress_is_the_static_stress() {
        let mut a = vertical(Drive::Locked);
        a.links[0].yield_strength_pa = Some(2.4e8);
        let model = Model::new(a);
        let basis = ModalBasis::for_dynamics(&model, 6).unwrap();
        let none = vec![TorqueProfile::None; 2];
        let actuation = Actuation::default();
        let loads = Loads::new(&model, &none, &actuation).with_gravity(&model, G);
        let peaks = peak_stress(&model, &basis, &loads, &sim());
        let st = solve_statics(&model, G).unwrap();
        for (k, p) in peaks.iter().enumerate() {
            let s = st.peak_stress(k).unwrap();
            assert_eq!(p.link, k + 1);
            assert!(
                (p.stress_pa - s.stress_pa).abs() < 1e-8 * s.stress_pa.abs(),
                "{} vs {}",
                p.stress_pa,
                s.stress_pa
            );
            assert_eq!(p.x_m, s.x_m);
        }
        let f = peaks[0].safety_factor.unwrap();
        assert!((f - 2.4e8 / peaks[0].stress_pa.abs()).abs() < 1e-12 * f);
        assert!(peaks[1].safety_factor.is_none());
    }

    /// Under a torque, the peak stresses from modal Newmark (complete
    /// basis), physical Newmark on the profile factor (a truncated basis
    /// sends the run there) and the nonlinear model at a small amplitude
    /// agree: the first two are the same scheme (1e-8, as the responses),
    /// the nonlinear one differs by the neglected terms, of the squared
    /// amplitude (1e-4 here).
    #[test]
    fn peak_stresses_agree_across_the_integrators() {
        let model = Model::new(vertical(Drive::Servo {
            stiffness_nm_rad: 12.0,
            damping_nms_rad: 0.1,
        }));
        let torques = vec![
            TorqueProfile::BangBang {
                amplitude_nm: 0.01,
                duration_s: 0.2,
            },
            TorqueProfile::None,
        ];
        let actuation = Actuation::default();
        let loads = Loads::new(&model, &torques, &actuation);
        let complete = ModalBasis::for_dynamics(&model, 6).unwrap();
        let truncated = ModalBasis::solve(&model, 6).unwrap();
        assert!(complete.is_complete() && !truncated.is_complete());
        let modal = peak_stress(&model, &complete, &loads, &sim());
        let direct = peak_stress(&model, &truncated, &loads, &sim());
        let nonlinear = peak_stress(
            &model,
            &complete,
            &loads,
            &Simulation {
                model: flexarm::analysis::Equations::Nonlinear,
                ..sim()
            },
        );
        for k in 0..2 {
            let s = modal[k].stress_pa;
            assert!(s.abs() > 0.0);
            assert!(
                (direct[k].stress_pa - s).abs() < 1e-8 * s.abs(),
                "{} vs {s}",
                direct[k].stress_pa
            );
            assert_eq!((direct[k].x_m, direct[k].time_s), (modal[k].x_m, modal[k].time_s));
            assert!(
                (nonlinear[k].stress_pa - s).abs() < 1e-4 * s.abs(),
                "{} vs {s}",
                nonlinear[k].stress_pa
            );
        }
    }

    /// Linear superposition: under gravity plus a torque the response is
    /// the static equilibrium plus the response to the torque alone.
    #[test]
    fn gravity_superposes_on_the_response_to_torques() {
        let model = Model::new(vertical(Drive::Servo {
            stiffness_nm_rad: 12.0,
            damping_nms_rad: 0.1,
        }));
        let basis = ModalBasis::for_dynamics(&model, 6).unwrap();
        let torques = vec![
            TorqueProfile::BangBang {
                amplitude_nm: 0.3,
                duration_s: 0.2,
            },
            TorqueProfile::None,
        ];
        let actuation = Actuation::default();
        let plain = Loads::new(&model, &torques, &actuation);
        let heavy = Loads::new(&model, &torques, &actuation).with_gravity(&model, G);
        let a = simulate_driven(&model, &basis, &plain, 0.2, &sim()).unwrap();
        let b = simulate_driven(&model, &basis, &heavy, 0.2, &sim()).unwrap();
        let st = solve_statics(&model, G).unwrap();
        for k in 0..2 {
            let peak = a.tip_m[k].iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for (x, y) in a.tip_m[k].iter().zip(&b.tip_m[k]) {
                assert!((y - st.tip_deflection_m[k] - x).abs() < 1e-9 * peak);
            }
            let peak = a.theta_rad[k].iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for (x, y) in a.theta_rad[k].iter().zip(&b.theta_rad[k]) {
                assert!((y - st.theta_rad[k] - x).abs() < 1e-9 * peak);
            }
        }
    }
}

/// The stress tracker skips the points whose bound (snapshot stress plus
/// the drift of the modal coordinates since) cannot beat the peak; the
/// peaks it reports must be those of evaluating every point at every step.
/// Here the states are a sum of modal oscillations whose amplitudes grow,
/// shrink and grow again (new peaks, long quiet stretches, peaks moving
/// between points), and the reference evaluates every stress row over
/// q = Φη at every step. Tolerance 1e-12: the two differ in the order of
/// their sums only (Φ applied first, or folded into the rows).
#[test]
fn the_bounded_stress_peaks_are_the_peaks_over_every_point() {
    use flexarm::analysis::{ModalBasis, PeakStress};
    use flexarm::model::{evaluate, stress_rows};
    let model = Model::new(arm(
        vec![Link::uniform(0.8, 8, E, RHO, D), Link::uniform(0.6, 6, E, RHO, D)],
        Hub::Free { inertia_kg_m2: 0.02 },
        vec![body(0.05)],
        0.03,
        vec![Drive::Free, Drive::Free],
    ));
    let basis = ModalBasis::for_dynamics(&model, 6).unwrap();
    assert!(basis.is_complete());
    let n = basis.eigenvalues.len();
    let (points, rows) = stress_rows(&model);
    let mut tracker = PeakStress::new(&model, Some(&basis));
    let mut brute: Vec<Option<(f64, f64, usize)>> = vec![None; 2];
    let dt = 1e-4;
    for step in 0..20_000 {
        let t = step as f64 * dt;
        let envelope = 1.0 + 0.8 * (2.0 * PI * 0.7 * t).sin() + 0.3 * (t - 1.0).max(0.0);
        let eta: Vec<f64> = (0..n)
            .map(|j| {
                let omega = basis.eigenvalues[j].sqrt().max(3.0);
                envelope * 1e-3 / (1.0 + j as f64).powi(2) * (omega * t + j as f64).sin()
            })
            .collect();
        tracker.update(&eta, t);
        let q = &basis.vectors * nalgebra::DVector::from_column_slice(&eta);
        for (i, (p, row)) in points.iter().zip(&rows).enumerate() {
            let sigma = evaluate(row, q.as_slice());
            let peak = &mut brute[p.link];
            if peak.is_none_or(|(v, _, _)| sigma.abs() > v.abs()) {
                *peak = Some((sigma, t, i));
            }
        }
    }
    for (k, (ours, theirs)) in tracker.peaks().iter().zip(&brute).enumerate() {
        let (ours, (stress, time, point)) = (ours.unwrap(), theirs.unwrap());
        assert!(
            (ours.stress_pa - stress).abs() < 1e-12 * stress.abs(),
            "link {k}: {} vs {stress}",
            ours.stress_pa
        );
        assert_eq!((ours.time_s, ours.point), (time, point), "link {k}");
    }
}
