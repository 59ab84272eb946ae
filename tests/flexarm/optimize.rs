//! Shape optimization: sensitivities, the optimal cantilever, optimality.

use flexarm::model::{Arm, Hub, Link, LumpedBody};
use flexarm::optimize::{
    Design, MassTarget, Objective, OptimizationSettings, Parametrization, optimize, solve_subproblem,
};

pub fn settings(links: Vec<usize>, p: Parametrization, lo: f64, hi: f64) -> OptimizationSettings {
    OptimizationSettings {
        objective: Objective::MaxFundamental,
        static_limit: None,
        links,
        parametrization: p,
        diameter_min_m: lo,
        diameter_max_m: hi,
        mass: MassTarget::Initial,
        modes_in_bound: 3,
        max_iterations: 300,
        move_limit: 0.1,
        tolerance: 1e-6,
        poses_rad: Vec::new(),
    }
}

fn cantilever(elements: usize) -> Arm {
    Arm {
        links: vec![Link::uniform(1.0, elements, 69e9, 2766.7, 0.01)],
        hub: Hub::Clamped,
        joints: vec![],
        payload: LumpedBody::default(),
        drives: vec![],
        pose_rad: Vec::new(),
    }
}

/// A two-link arm with every lumped body; link 1 tapered when `tapered`.
fn two_link(tapered: bool) -> Arm {
    let mut l1 = Link::uniform(0.9, 8, 69e9, 2766.7, 0.011);
    if tapered {
        l1.diameters_m = (0..=8)
            .map(|j| 0.013 - 0.005 * j as f64 / 8.0 + 0.0004 * ((j * 7) % 3) as f64)
            .collect();
    }
    Arm {
        links: vec![l1, Link::uniform(0.7, 6, 69e9, 2766.7, 0.009)],
        hub: Hub::Free { inertia_kg_m2: 0.01 },
        joints: vec![LumpedBody {
            mass_kg: 0.05,
            inertia_kg_m2: 1e-5,
        }],
        payload: LumpedBody {
            mass_kg: 0.03,
            inertia_kg_m2: 2e-6,
        },
        drives: vec![],
        pose_rad: Vec::new(),
    }
}

/// Analytic ∇λ_i (i = 1..3) and ∇m_k against central differences with
/// step 1e-6 x_j, for the variables `vars`: truncation O(h²) ≈ 1e-12,
/// roundoff of λ (≈1e-13 relative) over h gives ≈1e-7; 1e-5 of the
/// gradient's largest entry is the bound.
pub fn assert_gradients_match(design: &Design, x: &[f64], vars: impl Iterator<Item = usize>, what: &str) {
    let e = design.evaluate(x).unwrap();
    let check = |fd: f64, g: &[f64], j: usize, name: String| {
        let scale = g.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(
            (fd - g[j]).abs() < 1e-5 * scale,
            "{what} {name} x{j}: {fd} vs {}",
            g[j]
        );
    };
    for j in vars {
        let h = 1e-6 * x[j];
        let (mut up, mut down) = (x.to_vec(), x.to_vec());
        up[j] += h;
        down[j] -= h;
        let (eu, ed) = (design.evaluate(&up).unwrap(), design.evaluate(&down).unwrap());
        for i in 0..3 {
            let fd = (eu.eigenvalues[i] - ed.eigenvalues[i]) / (2.0 * h);
            check(fd, &e.eigenvalue_gradients[i], j, format!("λ{}", i + 1));
        }
        for k in 0..e.masses.len() {
            let fd = (eu.masses[k] - ed.masses[k]) / (2.0 * h);
            check(fd, &e.mass_gradients[k], j, format!("mass {}", k + 1));
        }
    }
}

#[test]
fn sensitivities_match_central_differences() {
    for tapered in [false, true] {
        for p in [
            Parametrization::Nodal,
            Parametrization::Linear,
            Parametrization::Bspline(4),
        ] {
            let design = Design::new(two_link(tapered), settings(vec![0, 1], p, 0.004, 0.02));
            let x = design.initial_variables();
            assert_gradients_match(&design, &x, 0..design.len, &format!("{p:?} tapered={tapered}"));
        }
    }
}

/// The optimal vibrating cantilever of circular section with a minimum
/// diameter of a quarter of the uniform one: literature gives a gain of
/// about 3.6 (Karihaloo & Niordson 1973 treat the unbounded case; the
/// minimum-diameter bound caps the gain). Assert ≥ 3.5, the mass kept to 1e-9, the bounds kept,
/// and a shape decreasing from root to tip down to the bound.
#[test]
fn optimal_cantilever_raises_the_fundamental_by_about_3_6() {
    let arm = cantilever(40);
    let s = settings(vec![0], Parametrization::Nodal, 0.0025, 0.03);
    let out = optimize(&arm, &s, None).unwrap();
    assert!(out.gain() >= 3.5, "gain {}", out.gain());
    assert!((out.optimized_mass_kg[0] - out.initial_mass_kg[0]).abs() < 1e-9 * out.initial_mass_kg[0]);
    let d = &out.optimized_arm.links[0].diameters_m;
    assert!(d.iter().all(|&v| (0.0025..=0.03).contains(&v)));
    assert!(d.windows(2).all(|w| w[1] <= w[0] + 1e-12), "monotone: {d:?}");
    assert!((d[40] - 0.0025).abs() < 1e-12, "the tip reaches the bound");
    assert!(d[0] > 0.015);
}

/// KKT-type check: at the returned design, the subproblem with a small
/// move limit finds (almost) no improving step. The predicted relative
/// gain per unit move limit must be below 1 % of what it is at the start.
#[test]
fn returned_design_admits_no_improving_step() {
    let arm = cantilever(40);
    let s = settings(vec![0], Parametrization::Nodal, 0.0025, 0.03);
    let out = optimize(&arm, &s, None).unwrap();
    let design = Design::new(arm, s);
    let rate = |x: &[f64]| {
        let e = design.evaluate(x).unwrap();
        let mu = 1e-3;
        let step = solve_subproblem(&design, x, &e, mu, flexarm::optimize::PENALTY).unwrap();
        (step.bound - 1.0) / mu
    };
    let start = rate(&design.initial_variables());
    // Nodal parametrization: the variables are the optimized diameters.
    let mut x_end = vec![0.0; design.len];
    for b in &design.blocks {
        let d = &out.optimized_arm.links[b.link].diameters_m;
        x_end[b.offset..b.offset + d.len()].copy_from_slice(d);
    }
    let end = rate(&x_end);
    eprintln!("gain rate: start {start:e}, end {end:e}");
    assert!(start > 0.1, "the uniform start can improve: {start}");
    assert!(
        end < 1e-2 * start,
        "first-order gain rate at the optimum {end:e} vs start {start:e}"
    );
}

/// The coarser parametrizations also raise f₁ at fixed mass, keep every
/// node in the bounds, and gain less than (or as much as) the nodal one,
/// whose design space contains theirs.
#[test]
fn linear_and_bspline_parametrizations_optimize_within_the_bounds() {
    let arm = two_link(false);
    let run = |p| optimize(&arm, &settings(vec![0, 1], p, 0.005, 0.02), None).unwrap();
    let nodal = run(Parametrization::Nodal);
    for p in [Parametrization::Linear, Parametrization::Bspline(4)] {
        let out = run(p);
        assert!(out.gain() > 1.01, "{p:?}: gain {}", out.gain());
        assert!(
            out.gain() <= nodal.gain() * (1.0 + 1e-6),
            "{p:?}: {} > nodal {}",
            out.gain(),
            nodal.gain()
        );
        for (k, (a, b)) in out.initial_mass_kg.iter().zip(&out.optimized_mass_kg).enumerate() {
            assert!((a - b).abs() < 1e-9 * a, "{p:?}: mass of link {k}");
        }
        for l in &out.optimized_arm.links {
            assert!(
                l.diameters_m
                    .iter()
                    .all(|&d| (0.005 - 1e-15..=0.02 + 1e-15).contains(&d)),
                "{p:?}"
            );
        }
    }
}

/// Pose-robust design (`poses_rad`): the bound formulation over the lowest
/// modes of every pose maximizes the worst fundamental frequency. On the
/// two-link arm straight and with the joint at π/2: the worst case rises,
/// and it ends above the worst case of the design optimized for the
/// straight arm alone (the property the formulation exists for); listing
/// only the arm's own pose is the plain optimization, to the last bit.
#[test]
fn pose_robust_design_raises_the_worst_fundamental_over_the_poses() {
    let arm = two_link(false);
    let plain = settings(vec![0, 1], Parametrization::Nodal, 0.005, 0.02);
    let own = OptimizationSettings {
        poses_rad: vec![vec![0.0, 0.0]],
        ..plain.clone()
    };
    let robust = OptimizationSettings {
        poses_rad: vec![vec![0.0, 0.0], vec![0.0, std::f64::consts::FRAC_PI_2]],
        ..plain.clone()
    };
    let straight = optimize(&arm, &plain, None).unwrap();
    let same = optimize(&arm, &own, None).unwrap();
    assert_eq!(straight.optimized_arm.links, same.optimized_arm.links);
    let out = optimize(&arm, &robust, None).unwrap();
    let worst = |a: &Arm| flexarm::optimize::worst_fundamental_hz(a, &robust).unwrap();
    assert_eq!(out.initial_fundamental_hz, worst(&arm));
    assert_eq!(out.optimized_fundamental_hz, worst(&out.optimized_arm));
    assert!(out.optimized_fundamental_hz > out.initial_fundamental_hz);
    assert!(
        worst(&out.optimized_arm) > worst(&straight.optimized_arm),
        "robust {} vs straight-only {}",
        worst(&out.optimized_arm),
        worst(&straight.optimized_arm)
    );
    for (m0, m1) in out.initial_mass_kg.iter().zip(&out.optimized_mass_kg) {
        assert!((m0 - m1).abs() < 1e-9 * m0);
    }
}

/// The Pareto front of the paper study (docs/model.md, "Pareto front"):
/// its point at r = 1 is the plain max-fundamental optimization (the same
/// run: equal to 1e-12); the best fundamental frequency rises with the
/// mass the links may carry (each level at least its lighter neighbour's,
/// the front's continuation makes each level start from it); and the warm
/// starts pay: fewer iterations than the same levels started cold.
#[test]
fn pareto_front_continues_the_max_fundamental_optimum() {
    let p = flexarm::problem::Problem::load(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/problems/paper_optimize.toml"
    )))
    .unwrap();
    let settings = p.optimization.clone().unwrap();
    let ratios = [0.8, 0.9, 1.0, 1.1, 1.2];
    let front = flexarm::optimize::pareto(&p.arm, &settings, &ratios).unwrap();
    assert_eq!(front.len(), ratios.len());
    let plain = optimize(&p.arm, &settings, None).unwrap();
    let at_one = &front[2];
    assert!(
        (at_one.fundamental_hz - plain.optimized_fundamental_hz).abs()
            < 1e-12 * plain.optimized_fundamental_hz
    );
    let initial_mass: f64 = settings.links.iter().map(|&k| p.arm.links[k].mass_kg()).sum();
    for (pt, r) in front.iter().zip(ratios) {
        assert!(
            (pt.mass_kg - r * initial_mass).abs() < 1e-9 * initial_mass,
            "mass at r = {r}: {}",
            pt.mass_kg
        );
    }
    for w in front.windows(2) {
        assert!(
            w[1].fundamental_hz > w[0].fundamental_hz,
            "not monotone: {} then {} Hz",
            w[0].fundamental_hz,
            w[1].fundamental_hz
        );
    }
    let warm: u64 = front.iter().map(|p| p.iterations).sum();
    let cold: u64 = ratios
        .iter()
        .map(|&r| {
            optimize(&p.arm, &settings.at_mass_ratio(&p.arm, r), None)
                .unwrap()
                .iterations
        })
        .sum();
    assert!(warm < cold, "warm starts took {warm} iterations, cold {cold}");
}

/// The two-link arm held by servos in a vertical plane (its static
/// equilibrium exists), for the deflection constraint.
fn held_vertical(tapered: bool) -> Arm {
    use flexarm::model::Drive;
    let servo = |k_p: f64| Drive::Servo {
        stiffness_nm_rad: k_p,
        damping_nms_rad: 1.0,
    };
    Arm {
        drives: vec![servo(400.0), servo(60.0)],
        ..two_link(tapered)
    }
}

/// |w| of link 2's tip under gravity (9.81 m/s²), in its own frame.
fn tip_sag_m(arm: &Arm) -> f64 {
    let model = flexarm::model::Model::new(arm.clone());
    flexarm::analysis::solve_statics(&model, 9.81)
        .unwrap()
        .tip_deflection_m[1]
        .abs()
}

fn with_static_limit(mut s: OptimizationSettings, max_m: f64) -> OptimizationSettings {
    s.static_limit = Some(flexarm::optimize::StaticLimit {
        tip_deflection_max_m: max_m,
        gravity_m_s2: 9.81,
    });
    s
}

/// The adjoint gradient of the last tip's static deflection under gravity
/// against central differences (step 1e-6 x_j: truncation ~1e-12, roundoff
/// of w ~1e-15 relative over h ~1e-9; 1e-6 of the largest entry), for every
/// parametrization, uniform and tapered links; and the deflection itself
/// equals `flexarm static`'s solution of the same arm.
#[test]
fn static_deflection_sensitivities_match_central_differences() {
    for tapered in [false, true] {
        for p in [
            Parametrization::Nodal,
            Parametrization::Linear,
            Parametrization::Bspline(4),
        ] {
            let s = with_static_limit(settings(vec![0, 1], p, 0.004, 0.02), 1e-3);
            let design = Design::new(held_vertical(tapered), s);
            let x = design.initial_variables();
            let (w, g) = design.evaluate(&x).unwrap().static_deflection.unwrap();
            let scale = g.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            assert!(scale > 0.0);
            for j in 0..design.len {
                let h = 1e-6 * x[j];
                let (mut up, mut down) = (x.clone(), x.clone());
                up[j] += h;
                down[j] -= h;
                let at = |v: &[f64]| design.evaluate(v).unwrap().static_deflection.unwrap().0;
                let fd = (at(&up) - at(&down)) / (2.0 * h);
                assert!(
                    (fd - g[j]).abs() < 1e-6 * scale,
                    "{p:?} tapered={tapered} x{j}: {fd} vs {}",
                    g[j]
                );
            }
            if p == Parametrization::Nodal {
                let model = flexarm::model::Model::new(design.arm(&x));
                let statics = flexarm::analysis::solve_statics(&model, 9.81).unwrap();
                assert!((statics.tip_deflection_m[1] - w).abs() <= 1e-14 * w.abs(), "{w}");
            }
        }
    }
}

fn min_mass(mut s: OptimizationSettings, hz: f64) -> OptimizationSettings {
    s.objective = Objective::MinMass {
        fundamental_min_hz: hz,
    };
    s
}

/// Duality on one designed link: the max-fundamental cantilever at mass m
/// reaches f*; the min-mass cantilever for f* weighs m again. Both stop
/// when neither the achieved nor the predicted relative change reaches
/// τ = 1e-6, so the masses agree to 10 τ (measured 2.2e-7; a
/// max-fundamental design short of its optimum by ε in f needs ~2ε less
/// mass at that f, and the stop on the achieved change alone left 7.9e-5).
#[test]
fn min_mass_at_the_max_fundamental_frequency_returns_the_mass() {
    let arm = cantilever(20);
    let s = settings(vec![0], Parametrization::Nodal, 0.0025, 0.03);
    let best = optimize(&arm, &s, None).unwrap();
    let f_star = best.optimized_fundamental_hz;
    let light = optimize(&arm, &min_mass(s, f_star), None).unwrap();
    assert!(light.unmet.is_none(), "{:?}", light.unmet);
    assert!(light.optimized_fundamental_hz >= f_star * (1.0 - 1e-6));
    let (m, m_star) = (light.optimized_mass_kg[0], best.optimized_mass_kg[0]);
    assert!((m / m_star - 1.0).abs() < 1e-5, "min-mass {m} kg vs {m_star} kg");
}

/// The scaling law of the solid circular cantilever (EI ∝ d⁴, m ∝ d²,
/// so scaling every diameter and both bounds by c scales λ by c² and the
/// mass by c²): the min-mass cantilever for c·f* with bounds c·[lo, hi] is
/// the max-fundamental optimum at mass m scaled by c, weighing c²·m. With
/// c = 1.3 from the 3.6×-gain cantilever above: the mass to 10 τ as in the
/// duality test (measured 2.3e-7) and the shape to 1e-3 of the root
/// diameter (measured 3.8e-4: the optimum is flat, so the shape converges
/// only as the square root of the objective).
#[test]
fn min_mass_cantilever_is_the_max_frequency_cantilever_scaled() {
    let arm = cantilever(20);
    let (lo, hi, c) = (0.0025, 0.03, 1.3);
    let best = optimize(&arm, &settings(vec![0], Parametrization::Nodal, lo, hi), None).unwrap();
    let s = min_mass(
        settings(vec![0], Parametrization::Nodal, c * lo, c * hi),
        c * best.optimized_fundamental_hz,
    );
    let light = optimize(&arm, &s, None).unwrap();
    assert!(light.unmet.is_none(), "{:?}", light.unmet);
    let ratio = light.optimized_mass_kg[0] / (c * c * best.optimized_mass_kg[0]);
    assert!((ratio - 1.0).abs() < 1e-5, "mass ratio {ratio}");
    let (d, d_star) = (
        &light.optimized_arm.links[0].diameters_m,
        &best.optimized_arm.links[0].diameters_m,
    );
    let root = c * d_star[0];
    for (a, b) in d.iter().zip(d_star) {
        assert!((a - c * b).abs() < 1e-3 * root, "{a} vs {}", c * b);
    }
}

/// min-mass on the seed's two links, split free: the lightest arm that
/// reaches 25 Hz, and a target beyond the bounds' reach reported as unmet
/// (the closest design returned, exit 1 in the command).
#[test]
fn min_mass_reaches_the_target_or_says_it_cannot() {
    let arm = two_link(false);
    let s = settings(vec![0, 1], Parametrization::Nodal, 0.004, 0.02);
    let f0 = flexarm::optimize::fundamental_hz(&arm).unwrap();
    let light = optimize(&arm, &min_mass(s.clone(), 1.2 * f0), None).unwrap();

    assert!(light.unmet.is_none(), "{:?}", light.unmet);
    assert!(light.optimized_fundamental_hz >= 1.2 * f0 * (1.0 - 1e-6));
    // Its mass is the least: max-fundamental at that mass cannot beat the
    // target by more than the solver's tolerance.
    let mut at_mass = s.clone();
    at_mass.mass = MassTarget::Equal(light.optimized_mass_kg.clone());
    let best = optimize(&arm, &at_mass, None).unwrap();
    assert!(
        best.optimized_fundamental_hz <= 1.2 * f0 * (1.0 + 1e-3),
        "{}",
        best.optimized_fundamental_hz
    );
    let impossible = optimize(&arm, &min_mass(s, 100.0 * f0), None).unwrap();
    let why = impossible.unmet.expect("a target out of reach is unmet");
    assert!(why.contains("is not reached"), "{why}");
}

/// A max-fundamental design under a static deflection limit: the limit
/// holds at the optimum (1e-6), binds (the unconstrained optimum sags
/// more), and costs frequency.
#[test]
fn deflection_limit_binds_and_holds() {
    let arm = held_vertical(false);
    let s = settings(vec![0, 1], Parametrization::Nodal, 0.004, 0.02);
    let free = optimize(&arm, &s, None).unwrap();
    let sag = tip_sag_m(&free.optimized_arm);
    let limit = 0.7 * sag;
    let held = optimize(&arm, &with_static_limit(s, limit), None).unwrap();
    assert!(held.unmet.is_none(), "{:?}", held.unmet);
    let (_, w) = held.static_tip_deflection_m.unwrap();
    assert!(w.abs() <= limit * (1.0 + 1e-6), "{w} vs {limit}");
    assert!(w.abs() >= limit * (1.0 - 1e-3), "the limit binds: {w} vs {limit}");
    assert!(held.optimized_fundamental_hz < free.optimized_fundamental_hz);
    assert!(held.optimized_fundamental_hz > held.initial_fundamental_hz);
}

/// min-mass at several poses: the target holds at every pose, each pose's
/// fundamental computed afresh from the optimized arm.
#[test]
fn min_mass_holds_its_target_at_every_pose() {
    let arm = two_link(false);
    let mut s = settings(vec![0, 1], Parametrization::Nodal, 0.004, 0.02);
    s.poses_rad = vec![vec![0.0, 0.0], vec![0.0, std::f64::consts::FRAC_PI_2]];
    let worst = flexarm::optimize::worst_fundamental_hz(&arm, &s).unwrap();
    let target = 1.1 * worst;
    let out = optimize(&arm, &min_mass(s.clone(), target), None).unwrap();
    assert!(out.unmet.is_none(), "{:?}", out.unmet);
    for posed in s.posed(&out.optimized_arm) {
        let f = flexarm::optimize::fundamental_hz(&posed).unwrap();
        assert!(
            f >= target * (1.0 - 1e-6),
            "pose {:?}: {f} < {target}",
            posed.pose_rad
        );
    }
}

/// Regression, found by probing generated optima: the stop on a small
/// relative objective change fired on one step that gained 5e-7 while the
/// step sat at the move limit and the subproblem expected far more (a
/// step cut short by the linearization, not an optimum). On this short,
/// stubby link with a heavy payload (nodal, 4 elements) the design
/// returned at τ = 1e-6 was 2.2e-4 below the optimum. The test now also
/// asks the subproblem's predicted gain to be below τ. Two oracles:
/// - the same design solved at τ = 1e-12 (the optimum to roundoff): the
///   default stop must lie within 10 τ of it (measured 1.5e-7);
/// - random feasible designs near the returned one, independent of the
///   optimizer (nodal diameters perturbed by up to 0.1–3 %, scaled back
///   to the link's mass, m ∝ d² for a solid link, inside the bounds): none
///   raises f₁ by more than 10 τ.
#[test]
fn a_small_step_the_subproblem_did_not_expect_is_not_convergence() {
    let link = Link::uniform(
        0.7131958670608056,
        4,
        101759234371.31816,
        5103.309481019923,
        0.02538576866084468,
    );
    let link_mass = link.mass_kg();
    let arm = Arm {
        links: vec![link],
        hub: Hub::Free {
            inertia_kg_m2: 0.015519539796088751,
        },
        joints: vec![],
        payload: LumpedBody {
            mass_kg: 0.3668724449179925 * link_mass,
            inertia_kg_m2: 0.0006308132749092006,
        },
        drives: vec![],
        pose_rad: Vec::new(),
    };
    let (lo, hi) = (0.008002439194570133, 0.0643528992234117);
    let s = settings(vec![0], Parametrization::Nodal, lo, hi);
    let tolerance = s.tolerance;
    let out = optimize(&arm, &s, None).unwrap();
    let tight = optimize(
        &arm,
        &OptimizationSettings {
            tolerance: 1e-12,
            max_iterations: 2000,
            ..s
        },
        None,
    )
    .unwrap();
    let f = out.optimized_fundamental_hz;
    let gap = tight.optimized_fundamental_hz / f - 1.0;
    assert!(
        gap < 10.0 * tolerance,
        "{gap:e} below the optimum: {}",
        out.termination
    );
    let d = out.optimized_arm.links[0].diameters_m.clone();
    // A 64-bit LCG's high bits: uniform in (−1, 1), reproducible.
    let mut seed = 12345u64;
    let mut symmetric = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        2.0 * ((seed >> 11) as f64 + 0.5) / (1u64 << 53) as f64 - 1.0
    };
    let mut probed = 0;
    for (i, delta) in [1e-3, 3e-3, 1e-2, 3e-2].iter().cycle().take(40).enumerate() {
        let mut probe = out.optimized_arm.clone();
        let trial: Vec<f64> = d.iter().map(|v| v * (1.0 + delta * symmetric())).collect();
        probe.links[0].diameters_m = trial;
        let c = (out.optimized_mass_kg[0] / probe.links[0].mass_kg()).sqrt();
        probe.links[0].diameters_m.iter_mut().for_each(|v| *v *= c);
        if probe.links[0].diameters_m.iter().any(|&v| v < lo || v > hi) {
            continue;
        }
        probed += 1;
        let mass_error = probe.links[0].mass_kg() / out.optimized_mass_kg[0] - 1.0;
        assert!(mass_error.abs() < 1e-12, "probe {i}: mass off by {mass_error:e}");
        let g = flexarm::optimize::fundamental_hz(&probe).unwrap();
        assert!(
            g < f * (1.0 + 10.0 * tolerance),
            "probe {i} (δ = {delta}): {g} Hz beats {f} Hz"
        );
    }
    assert!(probed >= 20, "only {probed} probes inside the bounds");
}

/// Regression, found by probing generated designs: the soft requirements
/// shared one slack and their merit took the larger violation (ℓ∞), so a
/// requirement out of reach let the other be missed for free. Here link 1
/// alone is designed while the limit is on link 2's sag in its own frame,
/// which link 1 does not carry: the limit cannot be met, and the old
/// min-mass run slimmed link 1 until f₁ fell to 0.40 Hz, a fifth of a
/// target (2.13 Hz) that the start met, reporting both as missed. Now each requirement counts (ℓ1):
/// the target holds, only the sag is reported, and the mass is that of
/// the same run without the limit (1e-5: both stop at τ = 1e-6, see the
/// duality test).
#[test]
fn a_requirement_out_of_reach_leaves_the_other_in_force() {
    let arm = held_vertical(false);
    let s = settings(vec![0], Parametrization::Nodal, 0.004, 0.02);
    let sag = tip_sag_m(&arm);
    let f0 = flexarm::optimize::fundamental_hz(&arm).unwrap();
    let target = 0.9 * f0;
    let free = optimize(&arm, &min_mass(s.clone(), target), None).unwrap();
    assert!(free.unmet.is_none(), "{:?}", free.unmet);
    let limited = optimize(&arm, &with_static_limit(min_mass(s, target), 0.5 * sag), None).unwrap();
    let why = limited.unmet.expect("link 2's sag is out of link 1's reach");
    assert!(why.starts_with("static_tip_deflection_max_m"), "{why}");
    assert!(!why.contains("fundamental_min_hz"), "{why}");
    assert!(
        limited.optimized_fundamental_hz >= target * (1.0 - 1e-6),
        "{} Hz below the target {target} Hz",
        limited.optimized_fundamental_hz
    );
    let (m, m_free) = (limited.optimized_mass_kg[0], free.optimized_mass_kg[0]);
    assert!(
        (m / m_free - 1.0).abs() < 1e-5,
        "{m} kg vs {m_free} kg without the limit"
    );
}

/// Regression, found by probing generated designs: a frequency target out
/// of reach was reported with the frequency of the penalized merit's
/// minimum, which still trades frequency for mass at P = 10 ("best 3.431
/// Hz" where the bounds allow 3.436 Hz). Once no step helps, the run goes
/// on with a far larger penalty, so the design returned misses the target
/// by as little as the bounds allow: the frequency of the max-fundamental
/// optimum with the mass left free (each link under its mass at d_max),
/// to 1e-6 (the penalty 1e4 leaves ~1e-4 in the diameters, ~1e-8 in f at
/// an optimum; measured 8.5e-8). On this arm two more faults showed: the
/// corrections towards a requirement dragged every trial to the bounds
/// (49.54 Hz), and steps that overshot a bound by ~1e-12 m (the LP's
/// tolerance) were rejected, so both runs stalled (46.69 and 52.13 Hz
/// where 53.17 Hz is reached).
#[test]
fn a_target_out_of_reach_returns_the_highest_frequency_the_bounds_allow() {
    let arm = two_link(false);
    let (lo, hi) = (0.004, 0.02);
    let s = settings(vec![0, 1], Parametrization::Nodal, lo, hi);
    let f0 = flexarm::optimize::fundamental_hz(&arm).unwrap();
    let out = optimize(&arm, &min_mass(s.clone(), 3.0 * f0), None).unwrap();
    assert!(out.unmet.is_some(), "3 f0 is out of reach");
    let heaviest: Vec<f64> = arm
        .links
        .iter()
        .map(|l| l.clone().with_diameters(vec![hi; l.diameters_m.len()]).mass_kg() * 1.01)
        .collect();
    let mut any_mass = s;
    any_mass.mass = MassTarget::Max(heaviest);
    any_mass.max_iterations = 1000;
    let best = optimize(&arm, &any_mass, None).unwrap();
    let gap = out.optimized_fundamental_hz / best.optimized_fundamental_hz - 1.0;
    assert!(
        gap.abs() < 1e-6,
        "returned {} Hz where the bounds allow {} Hz",
        out.optimized_fundamental_hz,
        best.optimized_fundamental_hz
    );
}
