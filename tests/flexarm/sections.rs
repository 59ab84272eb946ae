//! Tube sections (docs/model.md, "Sections"): frequencies against the
//! Euler–Bernoulli roots with the tube's EI and ρA, sensitivities against
//! central differences, and located errors for impossible walls.

use std::f64::consts::PI;

use flexarm::analysis::ModalBasis;
use flexarm::model::{Arm, Hub, Link, LumpedBody, Model, Section, eigenvalue_gradient};
use flexarm::problem::Problem;

/// The clamped cantilever's βL roots (cos βL cosh βL = −1).
const CANTILEVER_ROOTS: [f64; 3] = [
    1.875_104_068_711_961,
    4.694_091_132_974_175,
    7.854_757_438_237_613,
];

/// As for the solid rod in `modes.rs`: 40 Hermite elements put the third
/// mode's βL within (κh)⁴/2880 ≈ 5.2e-7 of the root.
const TUBE_BETA_L_TOL: f64 = 1e-6;

fn tube_cantilever(elements: usize, d: f64, wall: f64) -> Arm {
    Arm {
        links: vec![Link::uniform(1.2, elements, 69e9, 2700.0, d).tube(wall)],
        hub: Hub::Clamped,
        joints: vec![],
        payload: LumpedBody::default(),
        drives: vec![],
        pose_rad: Vec::new(),
    }
}

/// A 40 mm tube with a 2 mm wall: βL from the FE frequencies with
/// EI = Eπ(d⁴ − (d−2t)⁴)/64 and ρA = ρπ(d² − (d−2t)²)/4 written out here,
/// not taken from the library.
#[test]
fn tube_cantilever_matches_the_beta_l_roots() {
    let (d, t) = (0.04, 0.002);
    let arm = tube_cantilever(40, d, t);
    let inner = d - 2.0 * t;
    let ei = 69e9 * PI * (d.powi(4) - inner.powi(4)) / 64.0;
    let rho_a = 2700.0 * PI * (d * d - inner * inner) / 4.0;
    let omega = ModalBasis::dense(&Model::new(arm)).unwrap().omega_rad_s();
    for (i, root) in CANTILEVER_ROOTS.iter().enumerate() {
        let beta_l = 1.2 * (omega[i] * omega[i] * rho_a / ei).powf(0.25);
        let rel = (beta_l - root).abs() / root;
        assert!(
            rel < TUBE_BETA_L_TOL,
            "mode {}: βL {beta_l} vs {root} ({rel:e})",
            i + 1
        );
    }
    // A tube is stiffer per kilogram than the rod of the same outer
    // diameter: √(I/A) grows when the core is removed.
    let mut solid = tube_cantilever(40, d, t);
    solid.links[0].section = Section::Solid;
    assert!(omega[0] > ModalBasis::dense(&Model::new(solid)).unwrap().omega_rad_s()[0]);
}

/// dλ/dd and dm/dd of a tapered tube against central differences (step
/// 1e-6 of the diameter: truncation ~1e-12, roundoff ~1e-9 relative).
#[test]
fn tube_sensitivities_match_central_differences() {
    let mut arm = tube_cantilever(12, 0.03, 0.0015);
    arm.links[0].diameters_m = (0..=12).map(|j| 0.03 - 0.001 * j as f64).collect();
    let model = Model::new(arm.clone());
    let basis = ModalBasis::dense(&model).unwrap();
    let phi: Vec<f64> = basis.elastic_shape(0).iter().copied().collect();
    let grad = eigenvalue_gradient(&model, &phi, basis.eigenvalues[0]);
    let mass_grad = arm.links[0].mass_gradient_kg_per_m();
    let lambda = |a: &Arm| ModalBasis::dense(&Model::new(a.clone())).unwrap().eigenvalues[0];
    let scale = grad[0].iter().fold(0.0f64, |m, g| m.max(g.abs()));
    for j in [0, 5, 12] {
        let h = 1e-6 * arm.links[0].diameters_m[j];
        let (mut plus, mut minus) = (arm.clone(), arm.clone());
        plus.links[0].diameters_m[j] += h;
        minus.links[0].diameters_m[j] -= h;
        let fd = (lambda(&plus) - lambda(&minus)) / (2.0 * h);
        assert!(
            (grad[0][j] - fd).abs() < 1e-6 * scale,
            "node {}: {} vs {fd}",
            j + 1,
            grad[0][j]
        );
        let fd_mass = (plus.links[0].mass_kg() - minus.links[0].mass_kg()) / (2.0 * h);
        assert!(
            (mass_grad[j] - fd_mass).abs() < 1e-8 * mass_grad[j].abs(),
            "node {}",
            j + 1
        );
    }
}

const TUBE_LINK: &str = r#"
[[links]]
length_m = 1.0
elements = 4
youngs_modulus_pa = 69e9
density_kg_m3 = 2700.0
taper = { root_m = 0.03, tip_m = 0.01 }
section = { tube_wall_m = 0.004 }
"#;

/// A wall that is not thinner than half the thinnest diameter, and an
/// optimization that would let the diameter reach twice the wall, are
/// located input errors that name the limit.
#[test]
fn impossible_walls_are_located_errors() {
    assert!(Problem::parse_str(TUBE_LINK).is_ok());
    let thick = Problem::parse_str(&TUBE_LINK.replace("0.004", "0.006")).unwrap_err();
    assert_eq!(
        (thick.line, thick.key.as_str()),
        (8, "links[1].section.tube_wall_m")
    );
    assert!(
        thick.message.contains("the thinnest nodal diameter, got 0.006"),
        "{}",
        thick.message
    );
    let optimizing = format!("{TUBE_LINK}\n[optimization]\ndiameter_min_m = 0.008\ndiameter_max_m = 0.04\n");
    let e = Problem::parse_str(&optimizing).unwrap_err();
    assert_eq!(e.key, "optimization.diameter_min_m");
    assert!(
        e.message
            .contains("must exceed twice link 1's tube wall (0.008 m)"),
        "{}",
        e.message
    );
    let solid =
        Problem::parse_str(&TUBE_LINK.replace("section = { tube_wall_m = 0.004 }", "section = \"solid\""))
            .unwrap();
    assert_eq!(solid.arm.links[0].section, Section::Solid);
}
