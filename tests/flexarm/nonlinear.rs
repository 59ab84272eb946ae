//! The nonlinear model (docs/model.md, "The nonlinear model") against
//! independent oracles: the linear model in the small-motion limit, the
//! closed-form rigid chain, conservation of energy and angular momentum,
//! the rotating-beam eigenvalues of a Ritz solution, the classic spin-up,
//! a link split by a locked joint (third order in the deflection), and the
//! integrator's order.

use std::path::Path;

use flexarm::analysis::{
    Actuation, Equations, Loads, ModalBasis, Move, MoveShape, NewtonNewmark, Response, Simulation,
    TorqueProfile, simulate_driven,
};
use flexarm::model::{Arm, Drive, Hub, Inertia, Link, Model, Motion, MotionState};
use flexarm::problem::Problem;
use nalgebra::{DMatrix, DVector};

fn paper(name: &str) -> Problem {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("problems").join(name);
    Problem::load(&path).unwrap()
}

fn nonlinear(sim: Simulation, dt: f64, end: f64) -> Simulation {
    Simulation {
        model: Equations::Nonlinear,
        time_step_s: dt,
        end_time_s: end,
        ..sim
    }
}

fn run(model: &Model, torques: &[TorqueProfile], sim: &Simulation) -> Response {
    let basis = ModalBasis::dense(model).unwrap();
    let loads = Loads::open_loop(model, torques);
    simulate_driven(model, &basis, &loads, 2.0, sim).unwrap()
}

fn scaled(torques: &[TorqueProfile], c: f64) -> Vec<TorqueProfile> {
    torques
        .iter()
        .map(|t| match *t {
            TorqueProfile::Sine {
                amplitude_nm,
                duration_s,
            } => TorqueProfile::Sine {
                amplitude_nm: c * amplitude_nm,
                duration_s,
            },
            ref other => other.clone(),
        })
        .collect()
}

/// max |a − b| over every angle and tip history, relative to max |b|.
fn difference(a: &Response, b: &Response) -> f64 {
    let series = |r: &Response| r.theta_rad.iter().chain(&r.tip_m).cloned().collect::<Vec<_>>();
    let (sa, sb) = (series(a), series(b));
    let mut worst: f64 = 0.0;
    for (x, y) in sa.iter().zip(&sb) {
        let scale = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let d = x.iter().zip(y).fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
        worst = worst.max(d / scale);
    }
    worst
}

/// In the small-motion limit the nonlinear model is the linear one. The
/// straight arm is symmetric (reversed torques give the mirrored motion),
/// so the neglected terms are cubic: their share of the response scales
/// with the squared amplitude. Halving the torques divides it by 4 (3.6
/// to 4.4), and at 1e-3 of the seed's torques it is below 1e-5.
#[test]
fn small_motion_limit_is_the_linear_model() {
    let p = paper("paper_sine.toml");
    let model = Model::new(p.arm.clone());
    let lin = Simulation {
        time_step_s: 1e-3,
        end_time_s: 3.0,
        ..p.simulation
    };
    let non = nonlinear(p.simulation, 1e-3, 3.0);
    let gap = |c: f64| {
        let t = scaled(&p.torques, c);
        difference(&run(&model, &t, &non), &run(&model, &t, &lin))
    };
    let (big, small) = (gap(1e-3), gap(5e-4));
    assert!(big < 1e-5, "relative gap at 1e-3 of the torques: {big:e}");
    let ratio = big / small;
    assert!(
        (ratio - 4.0).abs() < 0.4,
        "gap ratio {ratio} (gaps {big:e}, {small:e})"
    );
}

/// The rigid N-link chain in closed form (absolute angles φ, uniform rods,
/// point masses at the joints and the tip, rotary inertias turning with
/// φ_k): D(φ) φ̈ + Σ_j D_ij sin(φ_i − φ_j) φ̇_j² = Q, integrated by RK4.
struct RigidChain {
    /// D_ij without the cos(φ_i − φ_j) factor, and J_i on the diagonal.
    d: DMatrix<f64>,
    j: Vec<f64>,
}

impl RigidChain {
    fn new(arm: &Arm) -> Self {
        let n = arm.links.len();
        let mut d = DMatrix::zeros(n, n);
        let lengths: Vec<f64> = arm.links.iter().map(|l| l.length_m).collect();
        for (k, link) in arm.links.iter().enumerate() {
            let m = link.mass_kg();
            let l = lengths[k];
            for i in 0..k {
                for j in 0..k {
                    d[(i, j)] += m * lengths[i] * lengths[j];
                }
                d[(i, k)] += m * lengths[i] * l / 2.0;
                d[(k, i)] += m * lengths[i] * l / 2.0;
            }
            d[(k, k)] += m * l * l / 3.0;
            let point = if k + 1 < n {
                arm.joints[k].mass_kg
            } else {
                arm.payload.mass_kg
            };
            for i in 0..=k {
                for j in 0..=k {
                    d[(i, j)] += point * lengths[i] * lengths[j];
                }
            }
        }
        let mut j = vec![0.0; n];
        if let Hub::Free { inertia_kg_m2 } = arm.hub {
            j[0] += inertia_kg_m2;
        }
        for (jk, joint) in j.iter_mut().skip(1).zip(&arm.joints) {
            *jk += joint.inertia_kg_m2;
        }
        j[n - 1] += arm.payload.inertia_kg_m2;
        Self { d, j }
    }

    /// φ̈ given φ, φ̇ and the joint torques τ (τ_k between link k−1 and k).
    fn acceleration(&self, phi: &[f64], rate: &[f64], tau: &[f64]) -> Vec<f64> {
        let n = phi.len();
        let m = DMatrix::from_fn(n, n, |i, j| {
            self.d[(i, j)] * (phi[i] - phi[j]).cos() + if i == j { self.j[i] } else { 0.0 }
        });
        let rhs = DVector::from_fn(n, |i, _| {
            let q = tau[i] - tau.get(i + 1).copied().unwrap_or(0.0);
            q - (0..n)
                .map(|j| self.d[(i, j)] * (phi[i] - phi[j]).sin() * rate[j] * rate[j])
                .sum::<f64>()
        });
        m.lu().solve(&rhs).unwrap().iter().copied().collect()
    }

    /// Relative angles θ(t_end) from rest under torques, RK4 with step dt.
    fn run(&self, torques: &[TorqueProfile], end: f64, dt: f64) -> Vec<f64> {
        let n = self.j.len();
        let (mut phi, mut rate) = (vec![0.0; n], vec![0.0; n]);
        let steps = (end / dt).round() as usize;
        let f = |t: f64, p: &[f64], r: &[f64]| {
            let tau: Vec<f64> = torques.iter().map(|x| x.torque_nm(t)).collect();
            self.acceleration(p, r, &tau)
        };
        let add = |x: &[f64], d: &[f64], c: f64| x.iter().zip(d).map(|(a, b)| a + c * b).collect::<Vec<_>>();
        for s in 0..steps {
            let t = s as f64 * dt;
            let k1a = f(t, &phi, &rate);
            let k1p = rate.clone();
            let (p2, r2) = (add(&phi, &k1p, dt / 2.0), add(&rate, &k1a, dt / 2.0));
            let k2a = f(t + dt / 2.0, &p2, &r2);
            let (p3, r3) = (add(&phi, &r2, dt / 2.0), add(&rate, &k2a, dt / 2.0));
            let k3a = f(t + dt / 2.0, &p3, &r3);
            let (p4, r4) = (add(&phi, &r3, dt), add(&rate, &k3a, dt));
            let k4a = f(t + dt, &p4, &r4);
            for i in 0..n {
                phi[i] += dt / 6.0 * (k1p[i] + 2.0 * r2[i] + 2.0 * r3[i] + r4[i]);
                rate[i] += dt / 6.0 * (k1a[i] + 2.0 * k2a[i] + 2.0 * k3a[i] + k4a[i]);
            }
        }
        (0..n)
            .map(|k| if k == 0 { phi[0] } else { phi[k] - phi[k - 1] })
            .collect()
    }
}

/// Rigid limit: with E × 10⁴ the nonlinear flexible arm moves as the
/// closed-form rigid chain (RK4 at 1e-4 s, error ~1e-12). The elastic
/// slopes are then ~1e-4 of the seed's (~1e-8 rad) and Newmark's phase
/// error on the slow rigid motion (ω ≈ 2 rad/s) is (ωΔt)²/12 ~ 1e-7: agreement
/// to 1e-5 of the largest angle, against the 10–20 % by which the linear
/// model misses the same motion.
#[test]
fn rigid_limit_is_the_closed_form_chain() {
    let p = paper("paper_sine.toml");
    let mut arm = p.arm.clone();
    for l in &mut arm.links {
        l.youngs_modulus_pa *= 1e4;
    }
    let model = Model::new(arm.clone());
    let end = 3.0;
    let r = run(&model, &p.torques, &nonlinear(p.simulation, 1e-4, end));
    let rigid = RigidChain::new(&arm).run(&p.torques, end, 1e-4);
    let scale = rigid.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    for (k, exact) in rigid.iter().enumerate() {
        let got = *r.theta_rad[k].last().unwrap();
        assert!(
            (got - exact).abs() < 1e-5 * scale,
            "θ{}: {got} vs rigid {exact}",
            k + 1
        );
    }
    let lin = run(
        &model,
        &p.torques,
        &Simulation {
            end_time_s: end,
            ..p.simulation
        },
    );
    let off = (lin.theta_rad[1].last().unwrap() - rigid[1]).abs() / scale;
    assert!(
        off > 0.05,
        "the linear model should miss the large motion, off by {off}"
    );
}

/// T + ½ qᵀ K q + V_g of the stepper's accepted state.
fn total_energy(s: &NewtonNewmark, model: &Model) -> f64 {
    let (t, vg, _) = s.motion().energy_and_momentum(&s.state);
    let kq = model.stiffness.mul(&s.q);
    t + vg + 0.5 * kq.iter().zip(&s.q).map(|(a, b)| a * b).sum::<f64>()
}

/// A conserved quantity's drift at Δt and Δt/2: below `limit` at the finer
/// step, and falling by 4 (3 to 5): second order.
fn assert_second_order(what: &str, coarse: f64, fine: f64, limit: f64) {
    assert!(fine < limit, "{what}: relative drift {fine:e}");
    let ratio = coarse / fine;
    assert!(
        (3.0..5.0).contains(&ratio),
        "{what}: drift ratio {ratio} ({coarse:e}, {fine:e})"
    );
}

/// Energy E = T + ½ qᵀKq of the free arm after the torques stop, per step:
/// the largest relative change over [2, 4] s.
fn energy_drift(dt: f64) -> f64 {
    let p = paper("paper_sine.toml");
    let model = Model::new(p.arm.clone());
    let loads = Loads::open_loop(&model, &p.torques);
    let sim = nonlinear(p.simulation, dt, 4.0);
    let mut s = NewtonNewmark::new(&model, &loads, &sim, 0.0).unwrap();
    let energy = |s: &NewtonNewmark| total_energy(s, &model);
    let steps = (4.0 / dt).round() as usize;
    let start = (2.0 / dt).round() as usize;
    let (mut e0, mut worst) = (0.0, 0.0f64);
    for step in 1..=steps {
        s.advance().unwrap();
        if step == start {
            e0 = energy(&s);
        } else if step > start {
            worst = worst.max((energy(&s) - e0).abs() / e0);
        }
    }
    worst
}

/// After the torques stop the undamped arm keeps its energy to the
/// integrator's order: the average-acceleration rule's energy error on a
/// nonlinear system is O(Δt²), so halving Δt divides the drift by 4
/// (3 to 5), and at Δt = 5e-4 s it is below 1e-6. (Below ~2e-4 s the
/// drift, ~1e-8, is the Newton tolerance's, no longer the scheme's.)
#[test]
fn energy_is_conserved_after_the_torques_stop() {
    assert_second_order("energy", energy_drift(1e-3), energy_drift(5e-4), 1e-6);
}

/// A free hub with only the joint torque acting: the angular momentum
/// about the hub stays zero (it starts at rest). Its discrete error is
/// O(Δt²): at Δt = 5e-4 s below 1e-6 of the momentum link 2 carries, and
/// a quarter when Δt halves.
#[test]
fn angular_momentum_is_conserved_under_internal_torques() {
    let drift = |dt: f64| {
        let p = paper("paper_sine.toml");
        let model = Model::new(p.arm.clone());
        let torques = vec![TorqueProfile::None, p.torques[1].clone()];
        let loads = Loads::open_loop(&model, &torques);
        let sim = nonlinear(p.simulation, dt, 2.0);
        let mut s = NewtonNewmark::new(&model, &loads, &sim, 0.0).unwrap();
        let (mut worst, mut scale) = (0.0f64, 0.0f64);
        let joint = model.dofs.theta[1].unwrap();
        let (l2, payload) = (&p.arm.links[1], p.arm.payload);
        let j2 = l2.mass_kg() * l2.length_m.powi(2) / 3.0
            + payload.mass_kg * l2.length_m.powi(2)
            + payload.inertia_kg_m2;
        for _ in 0..(2.0 / dt).round() as usize {
            s.advance().unwrap();
            let h = s.motion().energy_and_momentum(&s.state).2;
            worst = worst.max(h.abs());
            // Link 2 alone, about its joint: ~ (its inertia) θ̇₂.
            scale = scale.max((j2 * s.v[joint]).abs());
        }
        worst / scale
    };
    assert_second_order("angular momentum", drift(1e-3), drift(5e-4), 1e-6);
}

/// Average acceleration is second order on the nonlinear model too: the
/// differences between runs at Δt, Δt/2 and Δt/4 fall by 4 (3.5 to 4.5)
/// in θ₁, θ₂ and the tips at t = 1 s. Stiffness-proportional damping
/// (β_R = 2e-4 s: ζ ≥ 0.5 above 5000 rad/s, 1 % on the first mode) keeps
/// the mesh's highest modes, which no Δt here resolves, from masking the order.
#[test]
fn newmark_newton_converges_at_second_order() {
    let p = paper("paper_sine.toml");
    let model = Model::new(p.arm.clone());
    let damped = Simulation {
        rayleigh: flexarm::analysis::Rayleigh {
            alpha: 0.0,
            beta: 2e-4,
        },
        ..p.simulation
    };
    let at = |dt: f64| {
        let r = run(&model, &p.torques, &nonlinear(damped, dt, 1.0));
        let mut v: Vec<f64> = r.theta_rad.iter().map(|x| *x.last().unwrap()).collect();
        v.extend(r.tip_m.iter().map(|x| *x.last().unwrap()));
        v
    };
    let (a, b, c) = (at(2e-4), at(1e-4), at(5e-5));
    for i in 0..a.len() {
        let ratio = (a[i] - b[i]) / (b[i] - c[i]);
        assert!((ratio - 4.0).abs() < 0.5, "output {i}: ratio {ratio}");
    }
}

/// A slender link spinning about its root (Kane, Ryan & Banerjee 1987:
/// L = 10 m, ρA = 1.2 kg/m, EI = 14 000 N·m², first frequency 3.8 rad/s).
fn spinning_link(elements: usize, hub: Drive) -> Arm {
    let d = 0.05_f64;
    let area = std::f64::consts::PI * d * d / 4.0;
    let second = std::f64::consts::PI * d.powi(4) / 64.0;
    Arm {
        links: vec![Link::uniform(10.0, elements, 14_000.0 / second, 1.2 / area, d)],
        hub: Hub::Free { inertia_kg_m2: 0.0 },
        joints: vec![],
        payload: Default::default(),
        drives: vec![hub],
        pose_rad: vec![],
    }
}

/// The in-plane (chordwise) eigenvalues of a uniform cantilever spinning
/// at Ω about its root, by Rayleigh–Ritz on w = Σ c_i ξ^i (i = 2..9) with
/// the integrals in closed form: K + K_G(Ω) − Ω² M, K_G from the
/// centrifugal tension N = ρAΩ²(L² − x²)/2. Returns λ = ω √(ρAL⁴/EI).
fn rotating_beam_lambda(spin: f64, in_plane: bool) -> f64 {
    let p: Vec<f64> = (2..=9).map(f64::from).collect();
    let n = p.len();
    let m = DMatrix::from_fn(n, n, |i, j| 1.0 / (p[i] + p[j] + 1.0));
    let k = DMatrix::from_fn(n, n, |i, j| {
        let (a, b) = (p[i], p[j]);
        a * (a - 1.0) * b * (b - 1.0) / (a + b - 3.0)
            + spin * spin / 2.0 * a * b * (1.0 / (a + b - 1.0) - 1.0 / (a + b + 1.0))
    });
    let k = if in_plane { k - &m * (spin * spin) } else { k };
    let l = m.cholesky().unwrap().l();
    let li = l.clone().try_inverse().unwrap();
    let s = &li * k * li.transpose();
    let eig = s.symmetric_eigen();
    eig.eigenvalues
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min)
        .sqrt()
}

/// The Ritz oracle reproduces the published flapwise eigenvalues of the
/// rotating cantilever (Wright, Smith, Thresher & Wang 1982: λ₁ = 3.6816
/// at Ω̄ = 1, 4.1373 at 2; 3.5160 at rest) to their 5 digits.
#[test]
fn rotating_beam_oracle_matches_the_literature() {
    for (spin, lambda) in [(0.0, 3.5160), (1.0, 3.6816), (2.0, 4.1373)] {
        let got = rotating_beam_lambda(spin, false);
        assert!((got - lambda).abs() < 1e-4, "Ω̄ = {spin}: {got} vs {lambda}");
    }
}

/// Centrifugal stiffening, exactly: the nonlinear model's stiffness about
/// steady spin at Ω (the Jacobian of its forces in the deflections, by
/// central differences at w = 0, the hub's rate Ω) gives the in-plane
/// eigenvalues of the rotating cantilever: λ₁ within 1e-5 of the Ritz
/// oracle at Ω̄ = 1, 3 and 5.555 (the spin-up's final rate), where the
/// classic floating-frame model without foreshortening has lost its
/// stability (λ² < 0 beyond Ω̄ = 3.516).
#[test]
fn stiffening_about_steady_spin_is_the_rotating_beam() {
    let arm = spinning_link(40, Drive::Free);
    let model = Model::new(arm);
    let scale = (14_000.0f64 / (1.2 * 1e4)).sqrt();
    let nodal: Vec<usize> = (1..model.len()).collect();
    let forces = |motion: &Motion, q: &[f64], spin: f64| {
        let mut v = vec![0.0; q.len()];
        v[0] = spin;
        let (mut st, mut out) = (MotionState::default(), Inertia::default());
        motion.evaluate(q, &v, &vec![0.0; q.len()], 0.0, &mut st);
        motion.inertia(&st, &mut out);
        out.forces
    };
    let lowest = |foreshortening: bool, bar: f64| {
        let mut motion = Motion::new(&model);
        motion.foreshortening = foreshortening;
        let spin = bar * scale;
        let n = nodal.len();
        let h = 1e-7;
        let stiffness = model.stiffness.to_dense();
        let mass = model.mass.to_dense();
        let mut k = DMatrix::zeros(n, n);
        for (c, &j) in nodal.iter().enumerate() {
            let mut q = vec![0.0; model.len()];
            q[j] = h;
            let fp = forces(&motion, &q, spin);
            q[j] = -h;
            let fm = forces(&motion, &q, spin);
            for (r, &i) in nodal.iter().enumerate() {
                k[(r, c)] = stiffness[(i, j)] + (fp[i] - fm[i]) / (2.0 * h);
            }
        }
        let k = (&k + k.transpose()) * 0.5;
        let m = DMatrix::from_fn(n, n, |r, c| mass[(nodal[r], nodal[c])]);
        let li = m.cholesky().unwrap().l().try_inverse().unwrap();
        let s = &li * k * li.transpose();
        let mu = s
            .symmetric_eigen()
            .eigenvalues
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        mu.signum() * mu.abs().sqrt() / scale
    };
    for bar in [1.0, 3.0, 5.555] {
        let (got, exact) = (lowest(true, bar), rotating_beam_lambda(bar, true));
        assert!(
            (got - exact).abs() < 1e-5 * exact,
            "Ω̄ = {bar}: {got} vs Ritz {exact}"
        );
    }
    assert!(
        lowest(false, 5.555) < 0.0,
        "without foreshortening the spinning link should be unstable"
    );
}

/// Spin-up (after Kane, Ryan & Banerjee 1987): the hub, held by a stiff
/// servo, accelerates the link uniformly at α = 0.4 rad/s² to Ω = 6 rad/s
/// in 15 s and keeps spinning, beyond the link's own first frequency
/// (3.8 rad/s). The step in acceleration at t = 0 bends the link to twice
/// its quasi-static deflection under the inertial load ρAαx, 2 × 11 ρAα
/// L⁵ / (120 EI) = 0.629 m (first mode dominant; within 2 %); through 30 s
/// it never goes beyond that. The classic floating-frame model without the
/// foreshortening softens by Ω² and diverges (beyond 10 m, or its
/// iterations fail), as that paper showed.
#[test]
fn a_fast_spin_up_stays_bounded_with_stiffening() {
    let servo = Drive::Servo {
        stiffness_nm_rad: 1e8,
        damping_nms_rad: 1e5,
    };
    let model = Model::new(spinning_link(10, servo));
    let (duration, ramp) = (100.0, 0.15);
    let spin_up = Move {
        angle_rad: 6.0 * duration * (1.0 - ramp),
        duration_s: duration,
        start_s: 0.0,
        shape: MoveShape::Trapezoidal { ramp_fraction: ramp },
    };
    let actuation = Actuation {
        moves: vec![Some(spin_up)],
        feedforward: vec![true],
    };
    let none = [TorqueProfile::None];
    let loads = Loads::new(&model, &none, &actuation);
    let sim = nonlinear(Simulation::default(), 2e-3, 30.0);
    // The largest |w(L)| before and after t = 5 s.
    let peaks = |foreshortening: bool| -> (f64, f64) {
        let Ok(mut s) = NewtonNewmark::new(&model, &loads, &sim, 0.0) else {
            return (f64::INFINITY, f64::INFINITY);
        };
        s.set_foreshortening(foreshortening);
        let tip = model.dofs.tip_deflection(0);
        let (mut early, mut late) = (0.0f64, 0.0f64);
        for step in 1..=sim.steps() {
            if s.advance().is_err() || !s.q[tip].is_finite() || s.q[tip].abs() > 10.0 {
                return (early, f64::INFINITY);
            }
            let w = s.q[tip].abs();
            if step as f64 * 2e-3 < 5.0 {
                early = early.max(w)
            } else {
                late = late.max(w)
            }
        }
        (early, late)
    };
    let quasi_static = 11.0 * 1.2 * 0.4 * 10.0f64.powi(5) / (120.0 * 14_000.0);
    let (early, late) = peaks(true);
    assert!(
        (early / (2.0 * quasi_static) - 1.0).abs() < 0.02,
        "first peak {early} m, 2× quasi-static {}",
        2.0 * quasi_static
    );
    assert!(late < early, "after 5 s the tip reached {late} m");
    let (_, classic) = peaks(false);
    assert!(
        classic > 10.0,
        "the model without stiffening stayed within {classic} m"
    );
}

/// A free link released horizontally in a vertical plane (the nonlinear
/// model carries the full weight): with E × 10⁴ it swings as the rigid
/// compound pendulum (J_h + mL²/3) θ̈ = −m g (L/2) cos θ (RK4, 1e-5 s) to
/// 1e-5 rad through its first swing; with the seed's E it keeps
/// T + V_elastic + V_gravity to 1e-6 of the swing's energy at Δt = 5e-4 s,
/// and a quarter of that when Δt halves.
#[test]
fn a_free_link_falls_as_a_pendulum_and_keeps_its_energy() {
    let link = |e: f64| Link::uniform(1.0, 8, e, 2766.7, 0.01);
    let arm = |e: f64| Arm {
        links: vec![link(e)],
        hub: Hub::Free { inertia_kg_m2: 0.01 },
        joints: vec![],
        payload: Default::default(),
        drives: vec![Drive::Free],
        pose_rad: vec![],
    };
    let g = 9.81;
    let none = [TorqueProfile::None];
    let swing = |e: f64, dt: f64, end: f64, each: &mut dyn FnMut(&NewtonNewmark, &Model)| {
        let model = Model::new(arm(e));
        let loads = Loads::open_loop(&model, &none).with_gravity(&model, g);
        let sim = nonlinear(Simulation::default(), dt, end);
        let mut s = NewtonNewmark::new(&model, &loads, &sim, g).unwrap();
        for _ in 0..sim.steps() {
            s.advance().unwrap();
            each(&s, &model);
        }
        s.q[0]
    };
    let stiff = swing(69e9 * 1e4, 1e-4, 1.0, &mut |_, _| {});
    let m = link(1.0).mass_kg();
    let j = 0.01 + m / 3.0;
    let (mut th, mut w, h) = (0.0f64, 0.0f64, 1e-5);
    let acc = |th: f64| -m * g * 0.5 * th.cos() / j;
    for _ in 0..100_000 {
        let (k1t, k1w) = (w, acc(th));
        let (k2t, k2w) = (w + h / 2.0 * k1w, acc(th + h / 2.0 * k1t));
        let (k3t, k3w) = (w + h / 2.0 * k2w, acc(th + h / 2.0 * k2t));
        let (k4t, k4w) = (w + h * k3w, acc(th + h * k3t));
        th += h / 6.0 * (k1t + 2.0 * k2t + 2.0 * k3t + k4t);
        w += h / 6.0 * (k1w + 2.0 * k2w + 2.0 * k3w + k4w);
    }
    assert!((stiff - th).abs() < 1e-5, "θ(1 s) = {stiff} vs pendulum {th}");
    let drift = |dt: f64| {
        let (mut e0, mut worst, mut scale) = (f64::NAN, 0.0f64, 0.0f64);
        swing(69e9, dt, 1.0, &mut |s, model| {
            let (e, t) = (total_energy(s, model), s.motion().energy_and_momentum(&s.state).0);
            if e0.is_nan() {
                e0 = e;
            }
            worst = worst.max((e - e0).abs());
            scale = scale.max(t);
        });
        worst / scale
    };
    assert_second_order("pendulum energy", drift(1e-3), drift(5e-4), 1e-6);
}

/// The nonlinear model's rigid feed-forward is the closed-form inverse
/// dynamics of the rigid two-link arm. With absolute angles a = ψ₁ + r₁,
/// b = ψ₁ + ψ₂ + r₁ + r₂ along the references r_k (w ≡ 0) and gravity g
/// along −Y, Lagrange's equations of
///
///     T = ½ A ȧ² + ½ B ḃ² + C ȧ ḃ cos(b − a),
///     V = g (G_a sin a + G_b sin b),
///     A = J_h + ∫₁ m x² + (m_j + m₂ + m_p) L₁²,  B = ∫₂ m x² + m_p L₂² + J_j + J_p,
///     C = (∫₂ m x + m_p L₂) L₁,  G_a = ∫₁ m x + (m_j + m₂ + m_p) L₁,  G_b = C / L₁,
///
/// give Q_a = A ä + C cos(b − a) b̈ − C sin(b − a) ḃ² + g G_a cos a and
/// Q_b = B b̈ + C cos(b − a) ä + C sin(b − a) ȧ² + g G_b cos b; the hub
/// works on a and the joint on b − a, so τ₁ = Q_a + Q_b and τ₂ = Q_b.
/// Link 1 a tube, link 2 a solid rod, a bent pose, joint mass and rotor
/// (turning with link 2's base), payload mass and rotary inertia, a
/// quintic hub move and a later cycloidal joint move, the references
/// written out here. Every step's feed-forward matches to 1e-12 of its
/// peak, 26 N·m (measured 2e-15: roundoff); the centripetal terms alone
/// reach a tenth of it, gravity most of it.
#[test]
fn rigid_feedforward_is_the_closed_form_inverse_dynamics_of_the_rigid_arm() {
    let text = r#"
        name = "ff"
        pose_rad = [0.4, -0.9]
        [[links]]
        length_m = 0.8
        elements = 6
        youngs_modulus_pa = 69.0e9
        density_kg_m3 = 2700.0
        diameter_m = 0.03
        section = { tube_wall_m = 0.002 }
        [[links]]
        length_m = 0.6
        elements = 5
        youngs_modulus_pa = 200.0e9
        density_kg_m3 = 7800.0
        diameter_m = 0.012
        [hub]
        inertia_kg_m2 = 0.02
        [[joints]]
        mass_kg = 0.15
        inertia_kg_m2 = 0.003
        [payload]
        mass_kg = 0.2
        inertia_kg_m2 = 0.001
        [[drives]]
        kind = "servo"
        stiffness_nm_rad = 300.0
        damping_nms_rad = 10.0
        move = { angle_rad = 1.3, duration_s = 0.7, start_s = 0.05, shape = "quintic" }
        feedforward = "rigid"
        [[drives]]
        kind = "servo"
        stiffness_nm_rad = 40.0
        damping_nms_rad = 2.0
        move = { angle_rad = -1.6, duration_s = 0.5, start_s = 0.2, shape = "cycloidal" }
        feedforward = "rigid"
        [gravity]
        acceleration_m_s2 = 9.81
    "#;
    let p = Problem::parse_str(text).unwrap();
    let g = p.gravity_m_s2;
    let model = Model::new(p.arm.clone());
    let loads = Loads::new(&model, &p.torques, &p.actuation).with_gravity(&model, g);
    let sim = nonlinear(Simulation::default(), 1e-3, 0.9);
    let mut s = NewtonNewmark::new(&model, &loads, &sim, g).unwrap();

    let (l1, l2) = (0.8, 0.6);
    let m1 = 2700.0 * std::f64::consts::PI * 0.002 * (0.03 - 0.002) * l1;
    let m2 = 7800.0 * std::f64::consts::PI * 0.012f64.powi(2) / 4.0 * l2;
    let (mj, jj, mp, jp, jh) = (0.15, 0.003, 0.2, 0.001, 0.02);
    let beyond = mj + m2 + mp;
    let a_ = jh + m1 * l1 * l1 / 3.0 + beyond * l1 * l1;
    let b_ = m2 * l2 * l2 / 3.0 + mp * l2 * l2 + jj + jp;
    let c_ = (m2 * l2 / 2.0 + mp * l2) * l1;
    let (ga, gb) = (m1 * l1 / 2.0 + beyond * l1, c_ / l1);
    // (r, ṙ, r̈) of a rest-to-rest move of `angle` over [start, start + duration].
    let quintic = |u: f64| {
        (
            10.0 * u.powi(3) - 15.0 * u.powi(4) + 6.0 * u.powi(5),
            30.0 * u * u - 60.0 * u.powi(3) + 30.0 * u.powi(4),
            60.0 * u - 180.0 * u * u + 120.0 * u.powi(3),
        )
    };
    let cycloidal = |u: f64| {
        let w = std::f64::consts::TAU;
        (u - (w * u).sin() / w, 1.0 - (w * u).cos(), w * (w * u).sin())
    };
    let reference =
        |shape: &dyn Fn(f64) -> (f64, f64, f64), angle: f64, start: f64, duration: f64, t: f64| {
            let u = ((t - start) / duration).clamp(0.0, 1.0);
            let (x, v, a) = shape(u);
            let moving = if (0.0..1.0).contains(&u) && t > start {
                1.0
            } else {
                0.0
            };
            (
                angle * x,
                moving * angle * v / duration,
                moving * angle * a / duration.powi(2),
            )
        };
    let (mut worst, mut peak, mut centripetal) = (0.0f64, 0.0f64, 0.0f64);
    for _ in 0..sim.steps() {
        s.advance().unwrap();
        let t = s.time_s();
        let (r1, v1, a1) = reference(&quintic, 1.3, 0.05, 0.7, t);
        let (r2, v2, a2) = reference(&cycloidal, -1.6, 0.2, 0.5, t);
        let (a, ad, add) = (0.4 + r1, v1, a1);
        let (b, bd, bdd) = (0.4 - 0.9 + r1 + r2, v1 + v2, a1 + a2);
        let (cos, sin) = ((b - a).cos(), (b - a).sin());
        let qa = a_ * add + c_ * cos * bdd - c_ * sin * bd * bd + g * ga * a.cos();
        let qb = b_ * bdd + c_ * cos * add + c_ * sin * ad * ad + g * gb * b.cos();
        let exact = [qa + qb, qb];
        for (k, &e) in exact.iter().enumerate() {
            worst = worst.max((s.feedforward_nm()[k] - e).abs());
            peak = peak.max(e.abs());
        }
        centripetal = centripetal.max((c_ * sin * bd * bd).abs().max((c_ * sin * ad * ad).abs()));
    }
    assert!(
        centripetal > 0.05 * peak,
        "the velocity terms reach only {centripetal:e} of {peak:e} N·m"
    );
    assert!(
        worst < 1e-12 * peak,
        "feed-forward off by {worst:e} of {peak:e} N·m"
    );
}

/// A brake is the limit of a stiff servo: the three-link arm with its
/// elbow locked, moved by the hub and shoulder servos (a pose bent at
/// both joints), against the same arm with the elbow held by a servo of
/// k_p = 1e9 N·m/rad (its angle then stays below 1e-7 rad). θ₁, θ₂ and
/// the tips agree to 1e-5 of their range, and the brake's torque (the
/// moment about the elbow of everything beyond it) is the servo's torque
/// to 1e-3 of its peak.
#[test]
fn a_locked_joint_is_the_limit_of_a_stiff_servo() {
    assert_brake_is_a_stiff_servo(0.0);
}

/// The same limit under mass-proportional damping α M₀ q̇, which acts on
/// the stiff servo's angle too: the brake holds that force as well (the
/// linear model's brake row). At α = 2 /s a brake that left it out was
/// off the servo by 0.92 N·m of its 3.7 N·m peak.
#[test]
fn a_damped_locked_joint_is_the_limit_of_a_stiff_servo() {
    assert_brake_is_a_stiff_servo(2.0);
}

fn assert_brake_is_a_stiff_servo(rayleigh_alpha: f64) {
    let mut p = paper("servo_arm_3link.toml");
    p.arm.pose_rad = vec![0.2, 0.6, -0.8];
    let moves = vec![
        Some(Move {
            angle_rad: 1.2,
            duration_s: 0.6,
            start_s: 0.0,
            shape: MoveShape::Cycloidal,
        }),
        Some(Move {
            angle_rad: -0.9,
            duration_s: 0.5,
            start_s: 0.1,
            shape: MoveShape::Quintic,
        }),
        None,
    ];
    let actuation = Actuation {
        moves,
        feedforward: vec![true, true, false],
    };
    let none = vec![TorqueProfile::None; 3];
    let mut sim = nonlinear(Simulation::default(), 2e-4, 1.0);
    sim.rayleigh.alpha = rayleigh_alpha;
    let response = |drive: Drive| {
        let mut arm = p.arm.clone();
        arm.drives[2] = drive;
        let model = Model::new(arm);
        let basis = ModalBasis::solve(&model, 4).unwrap();
        let loads = Loads::new(&model, &none, &actuation);
        simulate_driven(&model, &basis, &loads, 0.6, &sim).unwrap()
    };
    let locked = response(Drive::Locked);
    let stiff = response(Drive::Servo {
        stiffness_nm_rad: 1e9,
        damping_nms_rad: 0.0,
    });
    let peak = |x: &[f64]| x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(
        peak(&stiff.theta_rad[2]) < 1e-7,
        "the stiff elbow turned {}",
        peak(&stiff.theta_rad[2])
    );
    for (name, a, b) in [
        ("θ1", &locked.theta_rad[0], &stiff.theta_rad[0]),
        ("θ2", &locked.theta_rad[1], &stiff.theta_rad[1]),
        ("tip 1", &locked.tip_m[0], &stiff.tip_m[0]),
        ("tip 3", &locked.tip_m[2], &stiff.tip_m[2]),
    ] {
        let gap = a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
        assert!(gap < 1e-5 * peak(b), "{name}: gap {gap:e} of {:e}", peak(b));
    }
    let (brake, servo) = (&locked.tau_nm[2], &stiff.tau_nm[2]);
    let gap = brake
        .iter()
        .zip(servo)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    assert!(peak(servo) > 0.1, "the elbow carries {} N·m", peak(servo));
    assert!(
        gap < 1e-3 * peak(servo),
        "brake vs servo torque: gap {gap:e} of {:e}",
        peak(servo)
    );
}

/// Large deflections: 25 times the seed's hub torque as bang-bang bends
/// link 1 by ~9 % of its length within 0.4 s, where the chord
/// iteration alone diverges (its matrix leaves out the foreshortening's
/// coupling, O(w′)); with Anderson's acceleration every step converges,
/// and the energy the arm gains is the work of the torques, ∫ Σ τ_k θ̇_k dt
/// (trapezoidal on the steps), to 1e-5 of it over 0.4 s.
#[test]
fn large_deflections_converge_and_balance_the_work_of_the_torques() {
    let p = paper("paper_sine.toml");
    let model = Model::new(p.arm.clone());
    let torques = vec![
        TorqueProfile::BangBang {
            amplitude_nm: 5.0,
            duration_s: 2.0,
        },
        TorqueProfile::BangBang {
            amplitude_nm: 0.04,
            duration_s: 2.0,
        },
    ];
    let loads = Loads::open_loop(&model, &torques);
    let dt = 1e-4;
    let sim = nonlinear(p.simulation, dt, 0.4);
    let mut s = NewtonNewmark::new(&model, &loads, &sim, 0.0).unwrap();
    let power = |s: &NewtonNewmark, t: f64| -> f64 {
        (0..2)
            .map(|k| torques[k].torque_nm(t) * s.v[model.dofs.theta[k].unwrap()])
            .sum()
    };
    let (mut work, mut last_power, mut peak_tip) = (0.0, power(&s, 0.0), 0.0f64);
    for step in 1..=sim.steps() {
        s.advance().unwrap();
        let p_now = power(&s, step as f64 * dt);
        work += 0.5 * dt * (last_power + p_now);
        last_power = p_now;
        peak_tip = peak_tip.max(s.q[model.dofs.tip_deflection(0)].abs());
    }
    assert!(peak_tip > 0.08, "link 1 bent by only {peak_tip} m");
    let e = total_energy(&s, &model);
    assert!((e - work).abs() < 1e-5 * work, "energy {e} vs work {work}");
}

/// Under gravity with both joints servo-held (the vertical tube arm), the
/// nonlinear run starts in its own static equilibrium: at rest it stays
/// there (every coordinate within 1e-9 of its size over 0.3 s), and that
/// equilibrium is the linear model's (`static`) up to the deflections'
/// second-order effects: the servo sag angles agree to 1e-3 of themselves.
#[test]
fn under_gravity_the_held_arm_starts_and_stays_in_equilibrium() {
    let p = paper("tube_arm_vertical.toml");
    let model = Model::new(p.arm.clone());
    let g = p.gravity_m_s2;
    let none = vec![TorqueProfile::None; 2];
    let loads = Loads::open_loop(&model, &none).with_gravity(&model, g);
    let sim = nonlinear(p.simulation, 1e-3, 0.3);
    let mut s = NewtonNewmark::new(&model, &loads, &sim, g).unwrap();
    let q0 = s.q.clone();
    let size = q0.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let mut drift = 0.0f64;
    for _ in 0..sim.steps() {
        s.advance().unwrap();
        drift = drift.max(s.q.iter().zip(&q0).fold(0.0f64, |m, (a, b)| m.max((a - b).abs())));
    }
    assert!(drift < 1e-9 * size, "drift {drift:e} of {size:e}");
    let linear = flexarm::analysis::solve_statics(&model, g).unwrap();
    for k in 0..2 {
        let i = model.dofs.theta[k].unwrap();
        let (nl, lin) = (q0[i], linear.theta_rad[k]);
        assert!(
            (nl - lin).abs() < 1e-3 * lin.abs(),
            "sag θ{}: nonlinear {nl} vs linear {lin}",
            k + 1
        );
    }
}

/// A soft servo lets a link hang: the start's equilibrium under gravity
/// when the weight's moment changes with the angle faster than the servo's
/// spring. A nearly rigid link (E × 1e4) level at the pose on a hub servo
/// of k_p = m g c / 3 (c the centre of mass's distance): the rigid
/// equilibrium is θ = −3 cos θ, θ ≈ −1.17 rad, where the plain fixed-point
/// step multiplies the error by 3 |sin θ| ≈ 2.8 and diverges (the start was
/// refused as a Newton failure, advising a smaller time step). Relaxed,
/// it converges: θ is the closed form to 1e-6 (the link's bending under
/// its weight moves the lever arm by ~1e-6 m), the run stays there (a
/// stable equilibrium: to 1e-9 over 0.2 s) and the servo's torque balances
/// the weight's moment.
#[test]
fn a_soft_servo_starts_with_its_link_hanging_in_equilibrium() {
    let g = 9.81;
    let link = Link::uniform(1.0, 8, 69e9 * 1e4, 2766.7, 0.01);
    let moment = g * link.mass_kg() * 0.5;
    let ratio = 3.0;
    let kp = moment / ratio;
    let arm = Arm {
        links: vec![link],
        hub: Hub::Free { inertia_kg_m2: 0.01 },
        joints: vec![],
        payload: Default::default(),
        drives: vec![Drive::Servo {
            stiffness_nm_rad: kp,
            damping_nms_rad: 0.1,
        }],
        pose_rad: vec![],
    };
    let model = Model::new(arm);
    // θ + 3 cos θ = 0 by Newton from −1.
    let mut exact = -1.0f64;
    for _ in 0..50 {
        exact -= (exact + ratio * exact.cos()) / (1.0 - ratio * exact.sin());
    }
    assert!(
        ratio * exact.sin().abs() > 2.5,
        "the plain iteration would converge at {exact}"
    );
    let none = vec![TorqueProfile::None];
    let loads = Loads::open_loop(&model, &none).with_gravity(&model, g);
    let sim = nonlinear(Simulation::default(), 1e-3, 0.2);
    let mut s = NewtonNewmark::new(&model, &loads, &sim, g).unwrap();
    let i = model.dofs.theta[0].unwrap();
    let theta = s.q[i];
    assert!((theta - exact).abs() < 1e-6 * exact.abs(), "θ {theta} vs {exact}");
    let q0 = s.q.clone();
    let mut drift = 0.0f64;
    for _ in 0..sim.steps() {
        s.advance().unwrap();
        drift = drift.max(s.q.iter().zip(&q0).fold(0.0f64, |m, (a, b)| m.max((a - b).abs())));
    }
    assert!(drift < 1e-9 * theta.abs(), "drift {drift:e}");
    let servo = -kp * theta;
    let weight = moment * theta.cos();
    assert!((servo - weight).abs() < 1e-5 * weight, "{servo} vs {weight} N·m");
}

/// A locked joint splits a link without changing it. A 1 m link of ten
/// elements on a servo hub (a cycloidal move under gravity, payload), and
/// the same beam as links of 0.6 and 0.4 m (six and four elements, the
/// same nodes) with the joint between them locked: the same Hermite space.
/// The linear model's runs are then the same to roundoff. The nonlinear
/// model turns link 2's frame by the exact angle of link 1's tip slope
/// where the single link keeps it as a slope with second-order
/// foreshortening, so the two agree to third order in the deflection:
/// links 4× and 16× stiffer shrink the gaps in θ₁ and in the tip's
/// height by 60–67× and 3800–4400× (4³ = 64, 16³ = 4096; second order
/// would give 16 and 256). The linear gaps measured 1.8e-12 rad, 9e-13 m.
#[test]
fn a_locked_joint_splits_a_link_to_third_order_in_the_deflection() {
    let link = |length: f64, elements: usize, e: f64| {
        format!(
            "[[links]]\nlength_m = {length:?}\nelements = {elements}\nyoungs_modulus_pa = {e:?}\n\
             density_kg_m3 = 2700.0\ndiameter_m = 0.02\n"
        )
    };
    let servo = "[[drives]]\nkind = \"servo\"\nstiffness_nm_rad = 300.0\ndamping_nms_rad = 1.0\n\
                 move = { angle_rad = 0.5, duration_s = 0.3, shape = \"cycloidal\" }\n";
    let common =
        "[hub]\ninertia_kg_m2 = 0.01\n[payload]\nmass_kg = 0.3\n[gravity]\nacceleration_m_s2 = 9.81\n";
    let tmp = tempfile::tempdir().unwrap();
    // The largest gaps in θ1 (rad) and in the tip's Y (m) between the two
    // descriptions, and the tip's largest deflection.
    let gaps = |model: &str, e: f64| {
        let sim = format!("[simulation]\nmodel = \"{model}\"\nend_time_s = 0.6\ntime_step_s = 5e-4\n");
        let one = format!("{}{common}{servo}{sim}", link(1.0, 10, e));
        let two = format!(
            "{}{}{common}[[joints]]\nmass_kg = 0.0\n{servo}[[drives]]\nkind = \"locked\"\n{sim}",
            link(0.6, 6, e),
            link(0.4, 4, e)
        );
        let rows = |name: &str, text: &str| {
            let out = crate::run_problem("simulate", tmp.path(), name, text);
            let mut r = csv::Reader::from_path(out.join("response.csv")).unwrap();
            let header = r.headers().unwrap().clone();
            let column = |key: &str| header.iter().position(|h| h == key).unwrap();
            let (theta, y, tip) = (column("theta1_rad"), column("y_tip_m"), column("tip1_m"));
            r.records()
                .map(|row| {
                    let row = row.unwrap();
                    let v = |j: usize| row[j].parse::<f64>().unwrap();
                    [v(theta), v(y), v(tip)]
                })
                .collect::<Vec<_>>()
        };
        let (a, b) = (rows("one", &one), rows("two", &two));
        assert_eq!(a.len(), b.len());
        let gap = |j: usize| {
            a.iter()
                .zip(&b)
                .fold(0.0f64, |m, (u, v)| m.max((u[j] - v[j]).abs()))
        };
        (gap(0), gap(1), a.iter().fold(0.0f64, |m, u| m.max(u[2].abs())))
    };
    let e = 69.0e9;
    let (theta, y, tip) = gaps("linear", e);
    assert!(
        theta < 1e-10 && y < 1e-10 * tip.max(1.0),
        "linear: {theta:e} rad, {y:e} m"
    );
    let (theta1, y1, tip1) = gaps("nonlinear", e);
    assert!(tip1 > 0.03, "a deflection the third order shows in: {tip1} m");
    for (stiffer, (theta, y, tip)) in [
        (4.0, gaps("nonlinear", 4.0 * e)),
        (16.0, gaps("nonlinear", 16.0 * e)),
    ] {
        assert!(
            (tip * stiffer / tip1 - 1.0).abs() < 0.05,
            "deflection ∝ 1/E: {tip} m"
        );
        let cubed = stiffer * stiffer * stiffer;
        for (gap, base) in [(theta, theta1), (y, y1)] {
            let ratio = base / gap;
            assert!(
                ratio > 0.75 * cubed && ratio < 1.25 * cubed,
                "E × {stiffer}: gap {base:e} → {gap:e} ({ratio:.1}×)"
            );
        }
    }
}
