//! Invariants of the assembled model and its modes.

use std::f64::consts::PI;
use std::path::Path;

use flexarm::analysis::ModalBasis;
use flexarm::model::{Arm, Hub, Link, LumpedBody, Model};
use flexarm::problem::Problem;
use nalgebra::DVector;

/// A tapered two-link arm with every lumped body present.
fn arm(hub: Hub) -> Arm {
    let mut l1 = Link::uniform(0.9, 12, 69e9, 2766.7, 0.012);
    l1.diameters_m = (0..=12).map(|i| 0.014 - 0.006 * i as f64 / 12.0).collect();
    let l2 = Link::uniform(0.7, 10, 200e9, 7800.0, 0.008);
    Arm {
        links: vec![l1, l2],
        hub,
        joints: vec![LumpedBody {
            mass_kg: 0.2,
            inertia_kg_m2: 3e-4,
        }],
        payload: LumpedBody {
            mass_kg: 0.1,
            inertia_kg_m2: 2e-5,
        },
        drives: vec![],
        pose_rad: Vec::new(),
    }
}

/// The assembled matrices against the energies evaluated field by field
/// (two independent computations): qᵀMq = 2T(q) and qᵀKq = 2V(q) for
/// arbitrary q, to roundoff (1e-12 relative for these smooth-ish q); and
/// M is positive definite. (Symmetry is structural: one stored entry per
/// pair.)
#[test]
fn assembled_matrices_are_the_energies_and_mass_is_positive_definite() {
    for hub in [Hub::Free { inertia_kg_m2: 0.01 }, Hub::Clamped] {
        let m = Model::new(arm(hub));
        for seed in 0..5 {
            let q: Vec<f64> = (0..m.len())
                .map(|i| ((i * 7 + seed * 13) as f64 * 0.61).sin())
                .collect();
            let v = DVector::from_column_slice(&q);
            let qmq = v.dot(&DVector::from_vec(m.mass.mul(&q)));
            let qkq = v.dot(&DVector::from_vec(m.stiffness.mul(&q)));
            let (t, u) = (
                2.0 * flexarm::model::kinetic_energy(&m, &q),
                2.0 * flexarm::model::strain_energy(&m, &q),
            );
            assert!((qmq - t).abs() < 1e-12 * t, "{hub:?}: qMq {qmq} vs 2T {t}");
            assert!((qkq - u).abs() < 1e-12 * u, "{hub:?}: qKq {qkq} vs 2V {u}");
        }
        assert!(m.mass.to_dense().cholesky().is_some(), "M not positive definite");
        assert!(m.mass.cholesky().is_some(), "profile Cholesky of M");
    }
}

/// Eigenvalue counted as zero below this fraction of the largest: the
/// rigid eigenvalues come out at roundoff, eps · λ_max ≈ 1e-16 λ_max, while
/// the lowest elastic one is above 1e-10 λ_max at these meshes.
const ZERO_EIGENVALUE: f64 = 1e-12;

#[test]
fn stiffness_has_exactly_one_zero_eigenvalue_per_free_joint_angle() {
    for (hub, zeros) in [(Hub::Free { inertia_kg_m2: 0.01 }, 2), (Hub::Clamped, 1)] {
        let m = Model::new(arm(hub));
        let eig = m.stiffness.to_dense().symmetric_eigen();
        let max = eig.eigenvalues.amax();
        let count = eig
            .eigenvalues
            .iter()
            .filter(|l| l.abs() < ZERO_EIGENVALUE * max)
            .count();
        assert_eq!(count, zeros, "{hub:?}");
        // ... and the basis removes exactly that many.
        let b = ModalBasis::dense(&m).unwrap();
        assert_eq!(b.rigid, zeros);
        assert_eq!(b.omega_rad_s().len(), m.len() - zeros);
        assert!(b.omega_rad_s()[0] > 1.0);
    }
}

/// Orthonormality and residuals to roundoff of the dense solve, which
/// scales with the condition of M (≈1e6 here) times eps: 1e-9.
const ORTHONORMALITY_TOL: f64 = 1e-9;
/// ‖Kφ − λMφ‖ / (‖K‖ ‖φ‖): backward error of an eigenpair, roundoff-sized.
const RESIDUAL_TOL: f64 = 1e-10;

#[test]
fn modes_are_mass_orthonormal_and_satisfy_the_eigen_equation() {
    let m = Model::new(arm(Hub::Free { inertia_kg_m2: 0.01 }));
    let b = ModalBasis::dense(&m).unwrap();
    let (md, kd) = (m.mass.to_dense(), m.stiffness.to_dense());
    let gram = b.vectors.transpose() * &md * &b.vectors;
    let identity = nalgebra::DMatrix::<f64>::identity(m.len(), m.len());
    assert!((gram - identity).amax() < ORTHONORMALITY_TOL);
    let k_norm = kd.norm();
    for i in 0..m.len() {
        let phi: DVector<f64> = b.vectors.column(i).into();
        let r = &kd * &phi - b.eigenvalues[i] * (&md * &phi);
        assert!(
            r.norm() / (k_norm * phi.norm()) < RESIDUAL_TOL,
            "mode {i}: {}",
            r.norm()
        );
    }
}

/// Hand-computed rigid kinetic energy for θ̇₁ = a, θ̇₂ = b on uniform links:
/// link 1 ẏ = a x; link 2 ẏ = a L₁ + (a + b) x; hub J a²; joint mass at
/// ẏ = a L₁, joint rotor at a + b; payload at a L₁ + (a + b) L₂, its
/// inertia at a + b. Relative 1e-13: sums of a dozen rounded products.
#[test]
fn rigid_body_kinetic_energy_equals_hand_computed_value() {
    let (l1, l2, d1, d2, rho) = (0.9, 0.6, 0.012, 0.008, 2766.7);
    let arm = Arm {
        links: vec![
            Link::uniform(l1, 7, 69e9, rho, d1),
            Link::uniform(l2, 5, 69e9, rho, d2),
        ],
        hub: Hub::Free { inertia_kg_m2: 0.03 },
        joints: vec![LumpedBody {
            mass_kg: 0.2,
            inertia_kg_m2: 4e-4,
        }],
        payload: LumpedBody {
            mass_kg: 0.15,
            inertia_kg_m2: 5e-5,
        },
        drives: vec![],
        pose_rad: Vec::new(),
    };
    let model = Model::new(arm);
    let (a, b) = (0.7, -1.3);
    let mut qd = vec![0.0; model.len()];
    qd[model.dofs.theta[0].unwrap()] = a;
    qd[model.dofs.theta[1].unwrap()] = b;
    let (m1, m2) = (rho * PI * d1 * d1 / 4.0, rho * PI * d2 * d2 / 4.0);
    let c = a + b;
    let hand = 0.5 * m1 * a * a * l1.powi(3) / 3.0
        + 0.5 * m2 * (a * a * l1 * l1 * l2 + a * l1 * c * l2 * l2 + c * c * l2.powi(3) / 3.0)
        + 0.5 * 0.03 * a * a
        + 0.5 * 0.2 * (a * l1).powi(2)
        + 0.5 * 4e-4 * c * c
        + 0.5 * 0.15 * (a * l1 + c * l2).powi(2)
        + 0.5 * 5e-5 * c * c;
    let v = DVector::from_column_slice(&qd);
    let from_m = 0.5 * v.dot(&DVector::from_vec(model.mass.mul(&qd)));
    assert!((from_m - hand).abs() < 1e-13 * hand, "{from_m} vs {hand}");
    let from_field = flexarm::model::kinetic_energy(&model, &qd);
    assert!((from_field - hand).abs() < 1e-13 * hand, "{from_field} vs {hand}");
}

/// K ∝ E and M ∝ ρ (with lumped bodies scaled alike), so ω ∝ √(E/ρ)
/// exactly; roundoff of the dense solve leaves 1e-10.
#[test]
fn frequencies_scale_with_square_root_of_modulus_over_density() {
    let base = arm(Hub::Free { inertia_kg_m2: 0.01 });
    let w0 = ModalBasis::dense(&Model::new(base.clone()))
        .unwrap()
        .omega_rad_s();
    let mut stiff = base.clone();
    stiff.links.iter_mut().for_each(|l| l.youngs_modulus_pa *= 4.0);
    let mut heavy = base;
    heavy.links.iter_mut().for_each(|l| l.density_kg_m3 *= 9.0);
    heavy.hub = Hub::Free { inertia_kg_m2: 0.09 };
    for b in heavy.joints.iter_mut().chain(std::iter::once(&mut heavy.payload)) {
        b.mass_kg *= 9.0;
        b.inertia_kg_m2 *= 9.0;
    }
    let ws = ModalBasis::dense(&Model::new(stiff)).unwrap().omega_rad_s();
    let wh = ModalBasis::dense(&Model::new(heavy)).unwrap().omega_rad_s();
    for i in 0..8 {
        assert!((ws[i] / w0[i] - 2.0).abs() < 1e-10, "E: mode {i}");
        assert!((wh[i] / w0[i] - 1.0 / 3.0).abs() < 1e-10, "rho: mode {i}");
    }
}

fn link_file(section: &str) -> String {
    format!(
        "[[links]]\nlength_m = 0.8\nelements = 8\nyoungs_modulus_pa = 7.0e10\ndensity_kg_m3 = 2700.0\n{section}\n[hub]\ninertia_kg_m2 = 0.01\n[payload]\nmass_kg = 0.05\n"
    )
}

/// The three spellings of a uniform link (`diameter_m`, a zero taper,
/// equal nodal diameters) build the same arm.
#[test]
fn zero_taper_equals_uniform_link() {
    let uniform = Problem::parse(Path::new("u.toml"), &link_file("diameter_m = 0.01")).unwrap();
    let taper = Problem::parse(
        Path::new("t.toml"),
        &link_file("taper = { root_m = 0.01, tip_m = 0.01 }"),
    )
    .unwrap();
    let nodal = Problem::parse(
        Path::new("n.toml"),
        &link_file(&format!("diameters_m = [{}]", ["0.01"; 9].join(", "))),
    )
    .unwrap();
    assert_eq!(uniform.arm, taper.arm);
    assert_eq!(uniform.arm, nodal.arm);
}

/// A linear taper's mass is ρπ/4 · L (a² + ab + b²)/3 exactly, whatever the
/// mesh; and its frequencies still converge at fourth order (8, 16, 32
/// elements: past the pre-asymptotic range, where 4 elements give 3.7).
#[test]
fn tapered_link_mass_is_exact_and_frequencies_converge() {
    let (a, b) = (0.014, 0.006);
    let taper = format!("taper = {{ root_m = {a}, tip_m = {b} }}");
    let p = Problem::parse(Path::new("t.toml"), &link_file(&taper)).unwrap();
    let exact = 2700.0 * PI / 4.0 * 0.8 * (a * a + a * b + b * b) / 3.0;
    assert!((p.arm.links[0].mass_kg() - exact).abs() < 1e-14 * exact);
    let w: Vec<f64> = [8, 16, 32]
        .iter()
        .map(|&n| {
            let text = link_file(&taper).replace("elements = 8", &format!("elements = {n}"));
            let p = Problem::parse(Path::new("t.toml"), &text).unwrap();
            ModalBasis::dense(&Model::new(p.arm)).unwrap().omega_rad_s()[0]
        })
        .collect();
    let order = ((w[0] - w[1]) / (w[1] - w[2])).log2();
    assert!((order - 4.0).abs() < 0.15, "order {order}");
}
