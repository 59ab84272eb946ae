//! Accuracy and agreement at scale: the sparse path (profile Cholesky +
//! subspace iteration) on fine meshes, against the exact solution, the
//! dense path, and between the two Newmark integrators.

use flexarm::analysis::{ModalBasis, Simulation, TorqueProfile, simulate};
use flexarm::model::Model;
use flexarm::optimize::{Design, Parametrization};

use crate::exact;
use crate::modes::two_link_configurations;

/// 1000 elements per link (4002 DOFs for two links): the discretization
/// error of the sixth mode is ~1e-15, so what the comparison sees is the
/// solver's roundoff. Measured: ~1e-12, one configuration 1.2e-9 (the
/// heavy-payload arm); dense eigh loses 1e-6 here.
const FINE_MESH_TOL: f64 = 1e-8;

#[test]
fn lowest_six_frequencies_at_1000_elements_per_link_match_the_exact_solution() {
    for (c, arm) in two_link_configurations(1000).iter().enumerate() {
        let model = Model::new(arm.clone());
        assert!(
            model.len() > flexarm::analysis::DENSE_MAX_DOFS,
            "the sparse path is taken"
        );
        let fe = ModalBasis::solve(&model, 6).unwrap().omega_rad_s();
        let exact = exact::natural_omegas(arm, 6, 0.05 * fe[0]);
        for i in 0..6 {
            let rel = (fe[i] - exact[i]).abs() / exact[i];
            assert!(rel < FINE_MESH_TOL, "config {c} mode {}: {rel:e}", i + 1);
        }
    }
}

/// Where both are accurate (50 elements per link, ~200 DOFs) the dense
/// and the sparse path give the same frequencies (roundoff 1e-10) and the
/// same M-normalized shapes up to sign (1e-6 of the largest entry).
#[test]
fn dense_and_sparse_paths_agree() {
    for (c, arm) in two_link_configurations(50).iter().enumerate() {
        let model = Model::new(arm.clone());
        let dense = ModalBasis::dense(&model).unwrap();
        let sparse = ModalBasis::lowest(&model, 6).unwrap();
        assert_eq!(dense.rigid, sparse.rigid);
        let (wd, ws) = (dense.omega_rad_s(), sparse.omega_rad_s());
        for i in 0..6 {
            assert!(
                (wd[i] - ws[i]).abs() < 1e-10 * wd[i],
                "config {c} mode {}: {} vs {}",
                i + 1,
                wd[i],
                ws[i]
            );
            let (a, b) = (dense.elastic_shape(i), sparse.elastic_shape(i));
            let sign = a.dot(&b).signum();
            assert!(
                (a - b * sign).amax() < 1e-6 * a.amax(),
                "config {c} shape {}",
                i + 1
            );
        }
    }
}

/// The physical-coordinate Newmark (profile factor, taken when the basis
/// is partial) and the modal one give the same response to roundoff: the
/// dense eigenvectors behind the modal one carry ~eps·√cond(M⁻¹K) ≈ 1e-9
/// relative error here (20 elements per link), measured 1.1e-8 of the tip
/// amplitude after 3000 steps; 1e-7 bounds it.
#[test]
fn direct_and_modal_newmark_agree() {
    let arm = two_link_configurations(20)[1].clone();
    let model = Model::new(arm);
    let full = ModalBasis::dense(&model).unwrap();
    let partial = ModalBasis::lowest(&model, 6).unwrap();
    assert!(full.is_complete() && !partial.is_complete());
    let torques = vec![
        TorqueProfile::Sine {
            amplitude_nm: 0.3,
            duration_s: 1.0,
        },
        TorqueProfile::BangBang {
            amplitude_nm: 0.05,
            duration_s: 0.8,
        },
    ];
    let mut sim = Simulation {
        end_time_s: 1.5,
        time_step_s: 5e-4,
        ..Simulation::default()
    };
    sim.rayleigh.alpha = 0.3;
    sim.rayleigh.beta = 1e-5;
    let a = simulate(&model, &full, &torques, &sim).unwrap();
    let b = simulate(&model, &partial, &torques, &sim).unwrap();
    let peak = |x: &[f64]| x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for k in 0..2 {
        for (x, y) in [(&a.theta_rad[k], &b.theta_rad[k]), (&a.tip_m[k], &b.tip_m[k])] {
            let err = x
                .iter()
                .zip(y.iter())
                .fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
            assert!(
                err < 1e-7 * peak(x),
                "output of link {}: {err:e} of {:e}",
                k + 1,
                peak(x)
            );
        }
    }
}

/// Sensitivities from the sparse path's vectors (300 elements per link)
/// still match central differences to 1e-5 of the largest entry.
#[test]
fn sensitivities_on_a_fine_mesh_match_central_differences() {
    let arm = two_link_configurations(300)[0].clone();
    let settings = crate::optimize::settings(vec![0, 1], Parametrization::Bspline(5), 0.004, 0.02);
    let design = Design::new(arm, settings);
    let x = design.initial_variables();
    crate::optimize::assert_gradients_match(&design, &x, [0, 3, 7].into_iter(), "300 elements per link");
}

/// Regression: the physical-coordinate Newmark blew up on the paper arm at
/// 1000 elements per link and Δt = 1e-4 after about 2 s (tip 25 m at
/// 2.5 s): the plain solve's forward error pushed the nearly defective
/// high-mode amplification off the unit circle. With iterative refinement
/// the run stays bounded: its angles and its peak tip deflection (2 mm,
/// quasi-static during the window) match the modal run of a 40-element
/// model (discretization ~1e-7 in the rigid motion, ~1e-5 in the tips;
/// 1e-5 and 1e-3 allowed).
#[test]
fn issue_direct_newmark_stays_stable_on_a_1000_element_mesh() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/paper_sine.toml");
    let mut p = flexarm::problem::Problem::load(&path).unwrap();
    p.simulation.end_time_s = 2.5;
    let run = |elements: usize| {
        let mut arm = p.arm.clone();
        for l in &mut arm.links {
            *l = l.uniform_on(elements);
        }
        let model = Model::new(arm);
        let basis = ModalBasis::for_dynamics(&model, 6).unwrap();
        (
            basis.is_complete(),
            simulate(&model, &basis, &p.torques, &p.simulation).unwrap(),
        )
    };
    let (complete_fine, fine) = run(1000);
    let (complete_coarse, coarse) = run(40);
    assert!(
        !complete_fine && complete_coarse,
        "the fine run takes the direct path, the coarse one the modal"
    );
    let peak = |r: &flexarm::analysis::Response| r.tip_m.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    let (pf, pc) = (peak(&fine), peak(&coarse));
    assert!(
        (pf - pc).abs() < 1e-3 * pc,
        "peak tip deflection {pf:e} m vs {pc:e} m of the coarse model"
    );
    for k in 0..2 {
        let (a, b) = (
            fine.theta_rad[k].last().unwrap(),
            coarse.theta_rad[k].last().unwrap(),
        );
        assert!((a - b).abs() < 1e-5 * b.abs(), "θ{}: {a} vs {b}", k + 1);
    }
}

/// The fill-free ordering keeps the profile (and so the Cholesky factor,
/// which lives in it) at O(DOFs): band rows hold ≤ 4 entries, the four
/// border rows of a two-link arm (θ₁, θ₂, link-1 tip w and w') are full,
/// so at most 8 entries per DOF; the natural order would hold ~n²/2.
#[test]
fn profile_storage_grows_linearly_with_the_mesh() {
    for n in [100, 1000] {
        let model = Model::new(two_link_configurations(n)[0].clone());
        let dofs = model.len();
        assert!(
            model.mass.stored() <= 8 * dofs,
            "{n} elements per link: {} entries for {dofs} DOFs",
            model.mass.stored()
        );
    }
}

/// The finest mesh a problem file may ask for (`links[k].elements` ≤
/// MAX_ELEMENTS): the lowest six frequencies of five arms there against
/// the exact solution. Measured worst 1.3e-7 (the heavy-payload arm; the
/// seed arm 1.0e-8): the conditioning of K grows as h⁻⁴ and the error as
/// its square. 5e-7 allows for other machines' roundoff.
#[test]
fn finest_allowed_mesh_matches_the_exact_solution() {
    let n = flexarm::problem::MAX_ELEMENTS as usize;
    for (c, arm) in two_link_configurations(n).iter().enumerate() {
        let fe = ModalBasis::solve(&Model::new(arm.clone()), 6)
            .unwrap()
            .omega_rad_s();
        let exact = exact::natural_omegas(arm, 6, 0.05 * fe[0]);
        for i in 0..6 {
            let rel = (fe[i] - exact[i]).abs() / exact[i];
            assert!(rel < 5e-7, "config {c} mode {}: {rel:e}", i + 1);
        }
    }
}

/// Regression (adversarial run): at 4000 elements per link the seed arm's
/// frequencies came out 1.2e-4 off, at 10 000 15 % off, with exit 0.
/// Beyond what double precision resolves the solver now refuses, naming
/// the reason.
#[test]
fn issue_meshes_beyond_double_precision_are_refused_not_answered() {
    let model = Model::new(two_link_configurations(4000).remove(0));
    match ModalBasis::solve(&model, 6) {
        Err(flexarm::analysis::ModalError::TooFine { link, elements, .. }) => {
            assert_eq!((link, elements), (1, 4000))
        }
        other => panic!("expected a refusal, got {:?}", other.map(|b| b.frequencies_hz())),
    }
}

/// Many modes on the sparse path: the servo-held seed arm (no rigid mode;
/// its servo modes sit ~1e7 below the top of the first solve's spectrum,
/// which made the iteration's columns dependent before they were
/// M-orthonormalized) and the free arm with the wanted modes close to the
/// model's size, against the dense path on the same model: the same
/// pencil, so the two agree to roundoff (measured: below 1e-13 for every
/// mode; before the Ritz values were replaced by Rayleigh quotients the
/// servo modes were off by up to 2e-8, the p × p eigensolve's eps·λ_p).
#[test]
fn many_modes_of_servo_held_and_free_arms_agree_with_the_dense_path() {
    const MANY_MODES_TOL: f64 = 1e-12;
    let servo =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/problems/servo_hold.toml")).unwrap();
    let free = servo
        .replace("kind = \"servo\"", "kind = \"free\"")
        .replace("stiffness_nm_rad", "# ")
        .replace("damping_nms_rad", "# ");
    for (label, text, elements, counts) in [
        ("servo", &servo, 40, &[12, 20, 40, 80][..]),
        ("free", &free, 30, &[40, 100][..]),
    ] {
        let text = text.replace("elements = 10", &format!("elements = {elements}"));
        let problem = flexarm::problem::Problem::parse_str(&text).unwrap();
        let model = Model::new(problem.arm.clone());
        assert!(model.len() > flexarm::analysis::DENSE_MAX_DOFS);
        let dense = ModalBasis::dense(&model).unwrap().omega_rad_s();
        for &count in counts {
            let sparse = ModalBasis::lowest(&model, count)
                .unwrap_or_else(|e| panic!("{label}, {count} modes: {e}"))
                .omega_rad_s();
            assert_eq!(sparse.len(), count);
            for i in 0..count {
                let rel = (sparse[i] - dense[i]).abs() / dense[i];
                assert!(
                    rel < MANY_MODES_TOL,
                    "{label}, {count} modes, mode {}: {rel:e}",
                    i + 1
                );
            }
        }
    }
}
