//! Newmark dynamics against closed-form solutions, conservation laws and
//! limits.

use std::f64::consts::TAU;
use std::path::Path;

use flexarm::analysis::{
    Loads, ModalBasis, ModalNewmark, Rayleigh, Response, Simulation, TorqueProfile, simulate,
};
use flexarm::model::{Model, kinetic_energy, strain_energy};
use flexarm::problem::Problem;
use nalgebra::{DMatrix, DVector};

fn paper_sine() -> Problem {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/paper_sine.toml");
    Problem::load(&path).unwrap()
}

fn run(p: &Problem, dt: f64) -> (Model, ModalBasis, Response) {
    let model = Model::new(p.arm.clone());
    let basis = ModalBasis::dense(&model).unwrap();
    let sim = Simulation {
        time_step_s: dt,
        ..p.simulation
    };
    let r = simulate(&model, &basis, &p.torques, &sim).unwrap();
    (model, basis, r)
}

/// The closed-form modal solution for sine torques τ_k = τ_mk sin(Ωt) on
/// [0, T] (Ω = 2π/T), zero after, from rest, undamped: per mode
/// η̈ + λη = F sin Ωt with F = Σ_k Φ[θ_k, i] τ_mk gives
/// - λ = 0: η = F (t/Ω − sin Ωt / Ω²);
/// - λ = ω²: η = F/(ω² − Ω²) (sin Ωt − (Ω/ω) sin ωt);
///
/// and after T free motion from η(T), η̇(T).
fn exact_sine_outputs(model: &Model, basis: &ModalBasis, torques: &[TorqueProfile], t: f64) -> Vec<f64> {
    let mut period = 0.0;
    let amps: Vec<f64> = torques
        .iter()
        .map(|p| match *p {
            TorqueProfile::Sine {
                amplitude_nm,
                duration_s,
            } => {
                period = duration_s;
                amplitude_nm
            }
            _ => 0.0,
        })
        .collect();
    let eta: Vec<f64> = (0..model.len())
        .map(|i| {
            let f: f64 = model
                .dofs
                .theta
                .iter()
                .zip(&amps)
                .filter_map(|(th, a)| th.map(|j| a * basis.vectors[(j, i)]))
                .sum();
            modal_sine_response(f, basis.eigenvalues[i], period, t)
        })
        .collect();
    let q = &basis.vectors * DVector::from_vec(eta);
    let mut out: Vec<f64> = model
        .dofs
        .theta
        .iter()
        .map(|th| th.map_or(0.0, |i| q[i]))
        .collect();
    out.extend((0..model.arm.links.len()).map(|k| q[model.dofs.tip_deflection(k)]));
    out
}

/// η(t) of η̈ + λη = F sin(Ωt) on [0, T], 0 after, from rest.
fn modal_sine_response(f: f64, lambda: f64, period: f64, t: f64) -> f64 {
    let big = TAU / period;
    let forced = |s: f64| -> (f64, f64) {
        if lambda == 0.0 {
            (
                f * (s / big - (big * s).sin() / (big * big)),
                f * (1.0 - (big * s).cos()) / big,
            )
        } else {
            let w = lambda.sqrt();
            let c = f / (lambda - big * big);
            (
                c * ((big * s).sin() - big / w * (w * s).sin()),
                c * big * ((big * s).cos() - (w * s).cos()),
            )
        }
    };
    if t <= period {
        return forced(t).0;
    }
    let ((x, v), s) = (forced(period), t - period);
    if lambda == 0.0 {
        x + v * s
    } else {
        let w = lambda.sqrt();
        x * (w * s).cos() + v / w * (w * s).sin()
    }
}

/// Largest deviation from the exact solution over the run, for the angles
/// (relative to each angle's peak) and the tips (relative to each tip's peak).
fn errors(model: &Model, basis: &ModalBasis, p: &Problem, r: &Response) -> (f64, f64) {
    let n = p.arm.links.len();
    let (mut angle, mut tip) = (0.0f64, 0.0f64);
    let peak = |x: &[f64]| x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let stride = 10;
    for (s, &t) in r.time_s.iter().enumerate().step_by(stride) {
        let exact = exact_sine_outputs(model, basis, &p.torques, t);
        for k in 0..n {
            angle = angle.max((r.theta_rad[k][s] - exact[k]).abs() / peak(&r.theta_rad[k]));
            tip = tip.max((r.tip_m[k][s] - exact[n + k]).abs() / peak(&r.tip_m[k]));
        }
    }
    (angle, tip)
}

/// The bounds at Δt = 1e-4: angles 1e-5 relative, tips 5e-3 of
/// their amplitude. Average acceleration's phase error is (ωΔt)²/12 per
/// radian: 1.3e-5 for mode 1, so after 80 cycles ~7e-3 rad on the small
/// vibrating part of the tip signal.
#[test]
fn newmark_matches_closed_form_modal_solution_for_sine_torques() {
    let p = paper_sine();
    let (model, basis, r) = run(&p, 1e-4);
    let (angle, tip) = errors(&model, &basis, &p, &r);
    assert!(angle < 1e-5, "angle error {angle:e}");
    assert!(tip < 5e-3, "tip error {tip:e}");
}

/// Second order: halving Δt divides the error by 4, mode by mode (the
/// rigid modes and elastic modes 1–3; 3.5…4.5 allows the next-order terms).
/// The check is per mode because the physical outputs also carry stiff
/// modes whose phase no practical Δt resolves (ω₆Δt·ωt/12 > 1 at 1e-4 s
/// over 4 s): their small, saturated phase error does not shrink with Δt,
/// which blurs the order of the summed output but is bounded by the
/// accuracy test above.
#[test]
fn newmark_error_falls_as_dt_squared() {
    let p = paper_sine();
    let model = Model::new(p.arm.clone());
    let basis = ModalBasis::dense(&model).unwrap();
    let zero = vec![0.0; model.len()];
    let modes = basis.rigid + 3;
    let mut errors = Vec::new();
    for dt in [1e-4, 5e-5] {
        let sim = Simulation {
            time_step_s: dt,
            ..p.simulation
        };
        let loads = Loads::open_loop(&model, &p.torques);
        let mut nm = ModalNewmark::new(&model, &basis, &loads, &sim, &zero, &zero);
        let mut err = vec![0.0f64; modes];
        let mut peak = vec![0.0f64; modes];
        for _ in 0..sim.steps() {
            nm.advance();
            for i in 0..modes {
                let f: f64 = model
                    .dofs
                    .theta
                    .iter()
                    .zip([0.2, 0.04])
                    .map(|(th, a)| a * basis.vectors[(th.unwrap(), i)])
                    .sum();
                let exact = modal_sine_response(f, basis.eigenvalues[i], 2.0, nm.time_s());
                err[i] = err[i].max((nm.eta[i] - exact).abs());
                peak[i] = peak[i].max(exact.abs());
            }
        }
        errors.push(err.iter().zip(&peak).map(|(e, p)| e / p).collect::<Vec<f64>>());
    }
    for (i, (coarse, fine)) in errors[0].iter().zip(&errors[1]).enumerate() {
        let ratio = coarse / fine;
        assert!(
            (3.5..4.5).contains(&ratio),
            "mode {i}: ratio {ratio} ({coarse:e} → {fine:e})"
        );
    }
}

/// Newmark in modal coordinates equals Newmark in physical coordinates
/// (one LU of M + γΔtC + βΔt²K, then a solve per step) to roundoff.
#[test]
fn modal_newmark_equals_physical_newmark() {
    let mut p = paper_sine();
    p.simulation.rayleigh = Rayleigh {
        alpha: 0.5,
        beta: 2e-5,
    };
    p.simulation.newmark = flexarm::analysis::Newmark {
        beta: 0.3025,
        gamma: 0.6,
    };
    p.simulation.end_time_s = 2.5;
    p.simulation.time_step_s = 1e-3;
    let model = Model::new(p.arm.clone());
    let basis = ModalBasis::dense(&model).unwrap();
    let sim = p.simulation;
    let r = simulate(&model, &basis, &p.torques, &sim).unwrap();
    let (md, kd) = (model.mass.to_dense(), model.stiffness.to_dense());
    let (m, k) = (&md, &kd);
    let c = m * sim.rayleigh.alpha + k * sim.rayleigh.beta;
    let (dt, b, g) = (sim.time_step_s, sim.newmark.beta, sim.newmark.gamma);
    let lu = (m + &c * (g * dt) + k * (b * dt * dt)).lu();
    let force = |t: f64| {
        let mut f = DVector::zeros(model.len());
        for (th, prof) in model.dofs.theta.iter().zip(&p.torques) {
            if let Some(i) = th {
                f[*i] = prof.torque_nm(t);
            }
        }
        f
    };
    let mut q = DVector::zeros(model.len());
    let mut v = DVector::zeros(model.len());
    let mut a = m.clone().lu().solve(&force(0.0)).unwrap();
    let th = model.dofs.theta[1].unwrap();
    let tip = model.dofs.tip_deflection(1);
    let mut worst = 0.0f64;
    for step in 1..=sim.steps() {
        let t = step as f64 * dt;
        let qp = &q + &v * dt + &a * (dt * dt * (0.5 - b));
        let vp = &v + &a * (dt * (1.0 - g));
        a = lu.solve(&(force(t) - &c * &vp - k * &qp)).unwrap();
        q = qp + &a * (b * dt * dt);
        v = vp + &a * (g * dt);
        worst = worst.max((q[th] - r.theta_rad[1][step]).abs() / 0.86);
        worst = worst.max((q[tip] - r.tip_m[1][step]).abs() / 1.5e-3);
    }
    // Roundoff of two different factorizations over 2500 steps.
    assert!(worst < 1e-9, "modal vs physical: {worst:e}");
}

/// Undamped free vibration from an initial deformation: average
/// acceleration conserves the energy of a linear system exactly, so the
/// total energy, evaluated field by field from the physical state, stays
/// constant to roundoff (1e-10 relative over 10⁴ steps).
#[test]
fn average_acceleration_conserves_energy_of_free_vibration() {
    let p = paper_sine();
    let model = Model::new(p.arm.clone());
    let basis = ModalBasis::dense(&model).unwrap();
    let mut q0 = vec![0.0; model.len()];
    for k in 0..2 {
        let h = p.arm.links[k].element_length_m();
        for j in 1..=p.arm.links[k].elements() {
            let x = j as f64 * h;
            let i = model.dofs.first_nodal[k] + 2 * (j - 1);
            q0[i] = 1e-3 * (x * x - 0.3 * x * x * x);
            q0[i + 1] = 1e-3 * (2.0 * x - 0.9 * x * x);
        }
    }
    let v0 = vec![0.0; model.len()];
    let torques = vec![TorqueProfile::None; 2];
    let sim = Simulation {
        time_step_s: 1e-4,
        end_time_s: 1.0,
        ..Simulation::default()
    };
    let loads = Loads::open_loop(&model, &torques);
    let mut nm = ModalNewmark::new(&model, &basis, &loads, &sim, &q0, &v0);
    let energy = |nm: &ModalNewmark| {
        let (q, v) = nm.physical_state();
        strain_energy(&model, &q) + kinetic_energy(&model, &v)
    };
    let e0 = energy(&nm);
    // Φ Φᵀ M q₀ = q₀ exactly; its roundoff, amplified by the curvature's
    // 1/h², leaves ~1e-10 in V.
    assert!(
        (e0 - strain_energy(&model, &q0)).abs() < 1e-9 * e0,
        "start from the given deformation"
    );
    let mut worst = 0.0f64;
    for step in 1..=10_000 {
        nm.advance();
        if step % 500 == 0 {
            worst = worst.max((energy(&nm) - e0).abs() / e0);
        }
    }
    assert!(worst < 1e-10, "energy drift {worst:e}");
}

/// Very stiff links (E × 10⁶) move as rigid bodies: θ = M_rr⁻¹ τ_m
/// (t/Ω − sin Ωt/Ω²) on the window, M_rr the rigid inertia matrix (the θθ
/// block of M). The flexible correction scales as 1/E (1e-8 left of a
/// percent-level effect) and Newmark's as (ΩΔt)² ≈ 1e-7; 1e-6 of the peak.
#[test]
fn very_stiff_links_follow_the_rigid_body_solution() {
    let mut p = paper_sine();
    p.arm.links.iter_mut().for_each(|l| l.youngs_modulus_pa *= 1e6);
    let (model, _, r) = run(&p, 1e-4);
    let idx: Vec<usize> = model.dofs.theta.iter().map(|t| t.unwrap()).collect();
    let m_rr = DMatrix::from_fn(2, 2, |i, j| model.mass.get(idx[i], idx[j]));
    let inv = m_rr.try_inverse().unwrap();
    let tau = DVector::from_vec(vec![0.2, 0.04]);
    let big = TAU / 2.0;
    let mut worst = 0.0f64;
    let peak = [
        r.theta_rad[0].iter().fold(0.0f64, |m, v| m.max(v.abs())),
        r.theta_rad[1].iter().fold(0.0f64, |m, v| m.max(v.abs())),
    ];
    for (s, &t) in r.time_s.iter().enumerate().step_by(50) {
        let tt = t.min(2.0);
        let theta = &inv * &tau * (tt / big - (big * tt).sin() / (big * big));
        for k in 0..2 {
            worst = worst.max((r.theta_rad[k][s] - theta[k]).abs() / peak[k]);
        }
    }
    assert!(worst < 1e-6, "rigid limit {worst:e}");
}

/// Zero-impulse profiles leave the generalized momenta p = M q̇ of the
/// joint angles at zero after the window: dp_θk/dt = τ_k (V does not depend
/// on the joint angles), and the trapezoidal impulse of Newmark's average
/// acceleration rule is exact for these profiles on this grid. Zero
/// relative to the momentum's peak, to roundoff (1e-9).
#[test]
fn zero_impulse_profiles_leave_no_rigid_momentum() {
    let base = paper_sine();
    for profile in ["sine", "bang-bang", "triangular", "trapezoidal"] {
        let mut p = base.clone();
        p.torques = base
            .torques
            .iter()
            .map(|t| {
                let (a, d) = (t.peak_nm(), t.end_s());
                match profile {
                    "sine" => TorqueProfile::Sine {
                        amplitude_nm: a,
                        duration_s: d,
                    },
                    "bang-bang" => TorqueProfile::BangBang {
                        amplitude_nm: a,
                        duration_s: d,
                    },
                    "triangular" => TorqueProfile::Triangular {
                        amplitude_nm: a,
                        duration_s: d,
                    },
                    _ => TorqueProfile::Trapezoidal {
                        amplitude_nm: a,
                        duration_s: d,
                        ramp_fraction: 0.25,
                    },
                }
            })
            .collect();
        let model = Model::new(p.arm.clone());
        let basis = ModalBasis::dense(&model).unwrap();
        let sim = Simulation {
            time_step_s: 1e-3,
            end_time_s: 3.0,
            ..p.simulation
        };
        let zero = vec![0.0; model.len()];
        let loads = Loads::open_loop(&model, &p.torques);
        let mut nm = ModalNewmark::new(&model, &basis, &loads, &sim, &zero, &zero);
        let mut peak = [0.0f64; 2];
        let mut after = [0.0f64; 2];
        for _ in 0..sim.steps() {
            nm.advance();
            let (_, v) = nm.physical_state();
            let mom = model.mass.mul(&v);
            for k in 0..2 {
                let pk = mom[model.dofs.theta[k].unwrap()];
                peak[k] = peak[k].max(pk.abs());
                if nm.time_s() > 2.0 + 1e-9 {
                    after[k] = after[k].max(pk.abs());
                }
            }
        }
        for k in 0..2 {
            assert!(
                after[k] < 1e-9 * peak[k],
                "{profile}: p_θ{} = {:e} of {:e}",
                k + 1,
                after[k],
                peak[k]
            );
        }
    }
}

/// Rayleigh damping: free vibration in one mode decays with logarithmic
/// decrement δ = 2πζ/√(1 − ζ²), ζ = α/(2ω) + βω/2. Measured over 20
/// cycles from the tip signal's peaks; sampling and Newmark's (ωΔt)²
/// errors leave 1e-3 relative in ζ.
#[test]
fn rayleigh_damping_decays_at_the_modal_rate() {
    let p = paper_sine();
    let model = Model::new(p.arm.clone());
    let basis = ModalBasis::dense(&model).unwrap();
    let rayleigh = Rayleigh {
        alpha: 2.0,
        beta: 1e-4,
    };
    for mode in 0..2 {
        let omega = basis.omega_rad_s()[mode];
        let zeta = rayleigh.damping_ratio(omega);
        let q0: Vec<f64> = basis.elastic_shape(mode).iter().map(|v| 1e-3 * v).collect();
        let zero = vec![0.0; model.len()];
        let torques = vec![TorqueProfile::None; 2];
        let sim = Simulation {
            time_step_s: 1e-5,
            end_time_s: 1.0,
            rayleigh,
            ..Simulation::default()
        };
        let loads = Loads::open_loop(&model, &torques);
        let mut nm = ModalNewmark::new(&model, &basis, &loads, &sim, &q0, &zero);
        let tip = model.dofs.tip_deflection(1);
        let sign = q0[tip].signum();
        let mut signal = vec![sign * q0[tip]];
        let cycles = 20.0;
        while nm.time_s() < (cycles + 1.5) * TAU / omega {
            nm.advance();
            signal.push(sign * nm.physical_state().0[tip]);
        }
        let peaks: Vec<f64> = (1..signal.len() - 1)
            .filter(|&i| signal[i] > signal[i - 1] && signal[i] >= signal[i + 1])
            .map(|i| signal[i])
            .collect();
        let first = signal[0];
        let delta = (first / peaks[cycles as usize - 1]).ln() / cycles;
        let measured = delta / (TAU * TAU + delta * delta).sqrt();
        assert!(
            (measured - zeta).abs() < 1e-3 * zeta,
            "mode {}: ζ {measured} vs {zeta}",
            mode + 1
        );
    }
}
