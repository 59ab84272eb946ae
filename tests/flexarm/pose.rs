//! The linear model about a bent pose (docs/model.md, "Pose"), against an
//! independent linearization: the kinetic energy of the exact planar
//! kinematics (each link's frame turned by its absolute angle, deflections
//! along the link's normal), differentiated by central differences at the
//! pose, integrated by 5-point Gauss–Legendre per element (exact for the
//! degree-8 integrand). And two symmetries of the bent arm.

use flexarm::analysis::ModalBasis;
use flexarm::model::{Arm, Drive, Hub, Link, LumpedBody, Model};

/// Gauss–Legendre on [0, 1], 5 points (exact to degree 9).
const GAUSS5: [(f64, f64); 5] = [
    (0.046_910_077_030_668, 0.118_463_442_528_095),
    (0.230_765_344_947_158, 0.239_314_335_249_683),
    (0.5, 0.284_444_444_444_444),
    (0.769_234_655_052_842, 0.239_314_335_249_683),
    (0.953_089_922_969_332, 0.118_463_442_528_095),
];

/// Central-difference step in the velocities (positions are O(1) m):
/// truncation ε² ~ 1e-10, roundoff eps/ε ~ 1e-11.
const STEP: f64 = 1e-5;

/// The independent linearization agrees to what the differences resolve.
const POSE_ENERGY_TOL: f64 = 1e-8;

fn body(mass_kg: f64, inertia_kg_m2: f64) -> LumpedBody {
    LumpedBody {
        mass_kg,
        inertia_kg_m2,
    }
}

fn bent_arm(pose_rad: Vec<f64>) -> Arm {
    let mut taper = Link::uniform(0.8, 5, 69e9, 2766.7, 0.012);
    taper.diameters_m = (0..=5).map(|i| 0.012 - 0.0008 * i as f64).collect();
    Arm {
        links: vec![
            Link::uniform(1.0, 4, 69e9, 2766.7, 0.01),
            taper,
            Link::uniform(0.6, 3, 200e9, 7800.0, 0.006),
        ],
        hub: Hub::Free { inertia_kg_m2: 0.05 },
        joints: vec![body(0.3, 2e-3), body(0.1, 5e-4)],
        payload: body(0.2, 1e-4),
        drives: vec![Drive::Free; 3],
        pose_rad,
    }
}

/// Hermite cubic values on an element of length h at s ∈ [0, 1]: w and w'.
fn hermite(s: f64, h: f64, w: [f64; 4]) -> (f64, f64) {
    let n = [
        1.0 - 3.0 * s * s + 2.0 * s * s * s,
        h * (s - 2.0 * s * s + s * s * s),
        3.0 * s * s - 2.0 * s * s * s,
        h * (-s * s + s * s * s),
    ];
    let dn = [
        (-6.0 * s + 6.0 * s * s) / h,
        1.0 - 4.0 * s + 3.0 * s * s,
        (6.0 * s - 6.0 * s * s) / h,
        -2.0 * s + 3.0 * s * s,
    ];
    (
        (0..4).map(|i| n[i] * w[i]).sum(),
        (0..4).map(|i| dn[i] * w[i]).sum(),
    )
}

/// One body of the exact kinematics: a point (mass) or a frame (rotor).
enum Point {
    Mass { m: f64, r: [f64; 2] },
    Rotor { j: f64, angle: f64 },
}

/// Every mass point and rotor of the arm at coordinates q, in the
/// documented order θ_1, link-1 nodal (w, w')…, θ_2, …: exact planar
/// rotations, deflection w along the link's normal, axially rigid links.
fn bodies(arm: &Arm, q: &[f64]) -> Vec<Point> {
    let mut out = vec![];
    let (mut base, mut angle, mut i) = ([0.0, 0.0], 0.0, 0);
    if let Hub::Free { inertia_kg_m2 } = arm.hub {
        out.push(Point::Rotor {
            j: inertia_kg_m2,
            angle: q[0],
        });
    }
    for (k, link) in arm.links.iter().enumerate() {
        angle += arm.pose_rad[k] + q[i];
        i += 1;
        if k > 0 {
            out.push(Point::Rotor {
                j: arm.joints[k - 1].inertia_kg_m2,
                angle,
            });
        }
        let (e, n) = ([angle.cos(), angle.sin()], [-angle.sin(), angle.cos()]);
        let ne = link.diameters_m.len() - 1;
        let h = link.length_m / ne as f64;
        let nodal = |node: usize| {
            if node == 0 {
                [0.0, 0.0]
            } else {
                [q[i + 2 * (node - 1)], q[i + 2 * (node - 1) + 1]]
            }
        };
        let at = |x: f64, w: f64| [base[0] + x * e[0] + w * n[0], base[1] + x * e[1] + w * n[1]];
        for el in 0..ne {
            let (a, b) = (nodal(el), nodal(el + 1));
            for &(s, wq) in &GAUSS5 {
                let d = link.diameters_m[el] + (link.diameters_m[el + 1] - link.diameters_m[el]) * s;
                let m = link.density_kg_m3 * std::f64::consts::PI * d * d / 4.0 * h * wq;
                let (w, _) = hermite(s, h, [a[0], a[1], b[0], b[1]]);
                out.push(Point::Mass {
                    m,
                    r: at((el as f64 + s) * h, w),
                });
            }
        }
        let tip = nodal(ne);
        base = at(link.length_m, tip[0]);
        angle += tip[1];
        i += 2 * ne;
        let lumped = if k + 1 < arm.links.len() {
            &arm.joints[k]
        } else {
            &arm.payload
        };
        out.push(Point::Mass {
            m: lumped.mass_kg,
            r: base,
        });
    }
    out.push(Point::Rotor {
        j: arm.payload.inertia_kg_m2,
        angle,
    });
    out
}

/// ½ Σ m |ṙ|² + ½ Σ J ψ̇² at q = 0 for velocities v, by central differences.
fn kinetic_energy(arm: &Arm, v: &[f64]) -> f64 {
    let shifted = |sign: f64| bodies(arm, &v.iter().map(|x| sign * STEP * x).collect::<Vec<_>>());
    let (plus, minus) = (shifted(1.0), shifted(-1.0));
    plus.iter()
        .zip(&minus)
        .map(|(p, m)| match (p, m) {
            (Point::Mass { m, r: a }, Point::Mass { r: b, .. }) => {
                let (vx, vy) = ((a[0] - b[0]) / (2.0 * STEP), (a[1] - b[1]) / (2.0 * STEP));
                0.5 * m * (vx * vx + vy * vy)
            }
            (Point::Rotor { j, angle: a }, Point::Rotor { angle: b, .. }) => {
                let w = (a - b) / (2.0 * STEP);
                0.5 * j * w * w
            }
            _ => unreachable!("the same bodies in the same order"),
        })
        .sum()
}

/// ½ vᵀ M v of the model at the pose equals the kinetic energy of the
/// exact kinematics linearized there, for velocities that move every
/// coordinate, at a straight, a bent and a folded pose.
#[test]
fn mass_matrix_at_a_pose_is_the_linearized_kinetic_energy() {
    for pose in [vec![0.0, 0.0, 0.0], vec![0.4, 1.1, -0.7], vec![0.0, 3.0, 1.6]] {
        let arm = bent_arm(pose.clone());
        let model = Model::new(arm.clone());
        let mut state: u64 = 7;
        for _ in 0..4 {
            let v: Vec<f64> = (0..model.len())
                .map(|_| {
                    state = state.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
                    (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
                })
                .collect();
            let ours: f64 = 0.5 * model.mass.mul(&v).iter().zip(&v).map(|(a, b)| a * b).sum::<f64>();
            let theirs = kinetic_energy(&arm, &v);
            let rel = (ours - theirs).abs() / theirs;
            assert!(
                rel < POSE_ENERGY_TOL,
                "pose {pose:?}: {ours} vs {theirs} ({rel:e})"
            );
        }
    }
}

/// A mirrored arm has the same frequencies (θ_k → −θ_k), and the hub
/// angle turns the whole arm rigidly: neither changes the spectrum.
#[test]
fn mirrored_and_turned_poses_have_the_same_frequencies() {
    let f = |pose: Vec<f64>| {
        ModalBasis::solve(&Model::new(bent_arm(pose)), 8)
            .unwrap()
            .frequencies_hz()
    };
    let base = f(vec![0.0, 0.9, -0.4]);
    let straight = f(vec![0.0, 0.0, 0.0]);
    for other in [f(vec![0.0, -0.9, 0.4]), f(vec![1.3, 0.9, -0.4])] {
        for i in 0..8 {
            assert!((other[i] - base[i]).abs() < 1e-10 * base[i], "mode {}", i + 1);
        }
    }
    // The bend matters: the straight arm's spectrum differs.
    assert!((straight[0] - base[0]).abs() > 1e-3 * base[0]);
}

/// At a bent pose the square-root-form Ritz matrices of the sparse path
/// (which carry the axial translation separately) and the dense solve of
/// the assembled M agree; and dλ/dd_j matches central differences of the
/// eigenvalue in each nodal diameter (the axial kinetic energy depends on
/// the diameters too).
#[test]
fn sparse_path_and_sensitivities_at_a_bent_pose() {
    let mut arm = bent_arm(vec![0.0, 1.2, -0.8]);
    for link in &mut arm.links {
        *link = link.uniform_on(14);
    }
    let model = Model::new(arm.clone());
    assert!(model.len() > flexarm::analysis::DENSE_MAX_DOFS);
    let dense = ModalBasis::dense(&model).unwrap();
    let sparse = ModalBasis::lowest(&model, 6).unwrap();
    let (wd, ws) = (dense.omega_rad_s(), sparse.omega_rad_s());
    for i in 0..6 {
        assert!(
            (wd[i] - ws[i]).abs() < 1e-10 * wd[i],
            "mode {}: {} vs {}",
            i + 1,
            wd[i],
            ws[i]
        );
    }
    // dλ₁/dd at a few nodes against central differences (relative step 1e-5).
    let lambda = |arm: &Arm| {
        ModalBasis::solve(&Model::new(arm.clone()), 1)
            .unwrap()
            .omega_rad_s()[0]
            .powi(2)
    };
    let phi: Vec<f64> = dense.elastic_shape(0).iter().copied().collect();
    let l1 = dense.eigenvalues[dense.rigid];
    let grad = flexarm::model::eigenvalue_gradient(&model, &phi, l1);
    for (k, j) in [(0, 3), (1, 0), (1, 7), (2, 12)] {
        let h = 1e-5 * arm.links[k].diameters_m[j];
        let mut plus = arm.clone();
        plus.links[k].diameters_m[j] += h;
        let mut minus = arm.clone();
        minus.links[k].diameters_m[j] -= h;
        let fd = (lambda(&plus) - lambda(&minus)) / (2.0 * h);
        let scale = grad[k].iter().fold(0.0f64, |m, g| m.max(g.abs()));
        assert!(
            (grad[k][j] - fd).abs() < 1e-6 * scale,
            "link {} node {}: {} vs {fd}",
            k + 1,
            j + 1,
            grad[k][j]
        );
    }
}
