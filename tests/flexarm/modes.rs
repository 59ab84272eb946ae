//! Modal analysis against exact continuous solutions and invariants.

use std::f64::consts::PI;

use flexarm::analysis::ModalBasis;
use flexarm::model::{Arm, Hub, Link, LumpedBody, Model};

use crate::exact;

const E: f64 = 69.0e9;
const RHO: f64 = 2766.7;

fn single(elements: usize, hub: Hub) -> Arm {
    Arm {
        links: vec![Link::uniform(1.0, elements, E, RHO, 0.01)],
        hub,
        joints: vec![],
        payload: LumpedBody::default(),
        drives: vec![],
        pose_rad: Vec::new(),
    }
}

/// ω = (βL)² / L² · √(EI / m) for a uniform beam.
fn beam_omega(beta_l: f64, link: &Link) -> f64 {
    let d = link.diameters_m[0];
    let ei = link.youngs_modulus_pa * PI * d.powi(4) / 64.0;
    let m = link.density_kg_m3 * PI * d * d / 4.0;
    beta_l * beta_l / link.length_m.powi(2) * (ei / m).sqrt()
}

pub fn omegas(arm: &Arm) -> Vec<f64> {
    ModalBasis::dense(&Model::new(arm.clone())).unwrap().omega_rad_s()
}

/// βL recovered from an FE frequency: βL = L (ω² m / EI)^{1/4}.
fn beta_l(omega: f64, link: &Link) -> f64 {
    omega.sqrt() * (beam_omega(1.0, link)).powf(-0.5)
}

/// Relative agreement of βL from 40 Hermite elements with the exact roots.
/// The consistent-mass Hermite error in λ is (κh)⁴/720 (Strang & Fix), so
/// at mode 3 the error in βL is 5.2e-7: 1e-6 admits that and nothing else
/// (in ω the same error reads 1.03e-6, which is why βL is compared).
const BETA_L_TOL: f64 = 1e-6;

fn assert_beta_l(arm: &Arm, roots: &[f64]) {
    let w = omegas(arm);
    for (i, exact) in roots.iter().enumerate() {
        let fe = beta_l(w[i], &arm.links[0]);
        let rel = (fe - exact).abs() / exact;
        assert!(rel < BETA_L_TOL, "mode {}: βL {fe} vs {exact} ({rel:e})", i + 1);
    }
}

#[test]
fn clamped_cantilever_matches_beta_l_roots() {
    assert_beta_l(
        &single(40, Hub::Clamped),
        &[1.875_104_07, 4.694_091_13, 7.854_757_44],
    );
}

#[test]
fn pinned_free_link_matches_tan_equals_tanh_roots() {
    assert_beta_l(
        &single(40, Hub::Free { inertia_kg_m2: 0.0 }),
        &[3.926_602_31, 7.068_582_75],
    );
}

/// Two-link arms different in every respect the model has: hub inertia,
/// joint mass and rotor, payload mass and inertia, lengths, diameters.
pub fn two_link_configurations(elements: usize) -> Vec<Arm> {
    let link = |l: f64, d: f64| Link::uniform(l, elements, E, RHO, d);
    let body = |m: f64, j: f64| LumpedBody {
        mass_kg: m,
        inertia_kg_m2: j,
    };
    vec![
        // The paper arm: β = 5 (hub disc r = 0.05 m), μ1 = 0.01, μ2 = 0.02.
        Arm {
            links: vec![link(1.0, 0.01), link(1.0, 0.01)],
            hub: Hub::Free {
                inertia_kg_m2: 0.5 * 5.0 * 0.43460 * 0.05f64.powi(2),
            },
            joints: vec![body(0.01 * 0.43460, 0.0)],
            payload: body(0.02 * 0.43460, 0.0),
            drives: vec![],
            pose_rad: Vec::new(),
        },
        Arm {
            links: vec![link(0.8, 0.012), link(0.5, 0.008)],
            hub: Hub::Free { inertia_kg_m2: 0.02 },
            joints: vec![body(0.3, 2.0e-4)],
            payload: body(0.1, 1.0e-4),
            drives: vec![],
            pose_rad: Vec::new(),
        },
        Arm {
            links: vec![link(1.0, 0.009), link(0.7, 0.011)],
            hub: Hub::Free { inertia_kg_m2: 0.0 },
            joints: vec![body(0.0, 0.0)],
            payload: body(0.5, 0.0),
            drives: vec![],
            pose_rad: Vec::new(),
        },
        Arm {
            links: vec![link(0.6, 0.015), link(1.1, 0.007)],
            hub: Hub::Clamped,
            joints: vec![body(0.2, 5.0e-4)],
            payload: body(0.05, 3.0e-5),
            drives: vec![],
            pose_rad: Vec::new(),
        },
        Arm {
            links: vec![link(0.5, 0.01), link(0.4, 0.009), link(0.3, 0.008)],
            hub: Hub::Free { inertia_kg_m2: 0.01 },
            joints: vec![body(0.1, 1.0e-5), body(0.05, 2.0e-5)],
            payload: body(0.02, 1.0e-6),
            drives: vec![],
            pose_rad: Vec::new(),
        },
    ]
}

/// FE with 40 elements per link vs the exact determinant roots: the
/// discretization error of the fourth mode is ~1e-8 there; 2e-6 (the
/// issue's bound) leaves the rest to roundoff of the dense solve.
const TWO_LINK_TOL: f64 = 2e-6;

#[test]
fn multi_link_arms_match_exact_characteristic_determinant() {
    for (c, arm) in two_link_configurations(40).iter().enumerate() {
        let fe = omegas(arm);
        let exact = exact::natural_omegas(arm, 4, 0.05 * fe[0]);
        for i in 0..4 {
            let rel = (fe[i] - exact[i]).abs() / exact[i];
            assert!(
                rel < TWO_LINK_TOL,
                "config {c} mode {}: FE {} exact {} ({rel:e})",
                i + 1,
                fe[i],
                exact[i]
            );
        }
    }
}

/// Richardson extrapolation of the fourth-order FE error from 40 and 80
/// elements per link removes the discretization error to O(h⁶): what is
/// left must be roundoff (1e-9 relative), so the model equals the PDE.
const EXTRAPOLATED_TOL: f64 = 1e-9;

#[test]
fn extrapolated_fe_frequencies_equal_exact_solution() {
    let coarse = two_link_configurations(40);
    let fine = two_link_configurations(80);
    for (c, (a, b)) in coarse.iter().zip(&fine).enumerate() {
        let (wa, wb) = (omegas(a), omegas(b));
        let exact = exact::natural_omegas(a, 4, 0.05 * wa[0]);
        for i in 0..4 {
            let extrapolated = (16.0 * wb[i] - wa[i]) / 15.0;
            let rel = (extrapolated - exact[i]).abs() / exact[i];
            assert!(rel < EXTRAPOLATED_TOL, "config {c} mode {}: {rel:e}", i + 1);
        }
    }
}

/// Observed order of the fundamental frequency from h, h/2, h/4 (no exact
/// value needed): p = log₂((ω_h − ω_{h/2}) / (ω_{h/2} − ω_{h/4})). Hermite
/// cubics converge as h⁴ in λ; 0.1 covers the pre-asymptotic drift at these
/// coarse meshes (4, 8, 16 elements per link).
const ORDER_TOL: f64 = 0.1;

#[test]
fn fundamental_frequency_converges_at_fourth_order() {
    for c in 0..5 {
        let w: Vec<f64> = [4, 8, 16]
            .iter()
            .map(|&n| omegas(&two_link_configurations(n)[c])[0])
            .collect();
        let p = ((w[0] - w[1]) / (w[1] - w[2])).log2();
        assert!((p - 4.0).abs() < ORDER_TOL, "config {c}: observed order {p}");
    }
}

/// Shift-invert Lanczos (the path of `modes` up to 80 DOFs) against the
/// dense solve of the whole pencil, on every two-link configuration and on
/// the servo-held and locked arms of the problem files (no rigid mode, one
/// coordinate removed), at 10 and 40 elements per link: the fundamental
/// alone, six modes, and at 10 every elastic mode (the Krylov space
/// exhausted).
/// Frequencies agree to 1e-10 relative (both are Rayleigh quotients of
/// vectors accurate to ~1e-10); the lowest six M-normalized shapes up to
/// sign to 1e-7 of their largest entry (Lanczos accepts a Ritz pair at
/// relative residual 1e-10, and the shapes' error is that over the relative
/// gap to the next mode, ≥ 1e-3 there; the dense path's high shapes carry
/// eps·λ_max/gap themselves).
#[test]
fn lanczos_and_dense_paths_agree() {
    let servo = flexarm::problem::Problem::load("problems/servo_hold.toml".as_ref()).unwrap();
    let mut locked = servo.arm.clone();
    locked.drives = vec![flexarm::model::Drive::Locked; locked.links.len()];
    for elements in [10, 40] {
        let mut arms = two_link_configurations(elements);
        for base in [&servo.arm, &locked] {
            let mut arm = base.clone();
            for link in &mut arm.links {
                *link = Link::uniform(
                    link.length_m,
                    elements,
                    link.youngs_modulus_pa,
                    link.density_kg_m3,
                    link.diameters_m[0],
                );
            }
            arms.push(arm);
        }
        for (c, arm) in arms.into_iter().enumerate() {
            let model = Model::new(arm);
            let dense = ModalBasis::dense(&model).unwrap();
            let elastic = model.len() - dense.rigid;
            // Every mode only on the coarse mesh: at 40 elements the dense
            // path's highest eigenvalues carry eps·λ_max²/λ_1-sized errors.
            let all = if elements == 10 { elastic } else { 6 };
            for count in [1, 6, all] {
                let lanczos = ModalBasis::lanczos(&model, count)
                    .unwrap_or_else(|e| panic!("{elements} el., arm {c}, {count} modes: {e}"));
                assert_eq!(lanczos.rigid, dense.rigid);
                let (wd, wl) = (dense.omega_rad_s(), lanczos.omega_rad_s());
                assert_eq!(wl.len(), count);
                for i in 0..count {
                    let at = format!("{elements} el., arm {c}, {count} modes, mode {}", i + 1);
                    assert!(
                        (wd[i] - wl[i]).abs() < 1e-10 * wd[i],
                        "{at}: {} vs {}",
                        wd[i],
                        wl[i]
                    );
                    if i < 6 {
                        let (a, b) = (dense.elastic_shape(i), lanczos.elastic_shape(i));
                        let sign = a.dot(&b).signum();
                        assert!((a - b * sign).amax() < 1e-7 * a.amax(), "{at}: shape");
                    }
                }
            }
        }
    }
}
