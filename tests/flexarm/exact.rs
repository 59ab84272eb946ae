//! Exact natural frequencies of a chain of uniform Euler–Bernoulli links,
//! from the characteristic determinant of the linearized PDEs (docs/model.md).
//!
//! On link k the absolute lateral displacement satisfies EI y'''' + m ÿ = 0,
//! so a mode Y_k(x) e^{iωt} has κ_k⁴ = m_k ω² / EI_k and
//!
//!     Y_k = a cos κx + b sin κx + c e^{−κx} + d e^{−κ(L−x)}
//!
//! (the decaying exponentials keep every entry bounded). Hamilton's
//! principle gives 4N conditions:
//! - hub: Y₁(0) = 0 and EI₁Y₁''(0) + ω²J_h Y₁'(0) = 0 (clamped: Y₁'(0) = 0);
//! - joint k: EI_k Y_k''(L_k) = 0, EI_{k+1}Y_{k+1}''(0) + ω²J_j Y_{k+1}'(0) = 0,
//!   EI_k Y_k'''(L_k) − EI_{k+1}Y_{k+1}'''(0) + ω² m_j Y_k(L_k) = 0,
//!   Y_{k+1}(0) = Y_k(L_k);
//! - tip: −EI Y''(L) + ω²J_p Y'(L) = 0 and EI Y'''(L) + ω² m_p Y(L) = 0.
//!
//! Drives: a servo is a torsional spring k_p on its actuator's angle, so
//! the hub condition becomes EI₁Y₁''(0) + (ω²J_h − k_p)Y₁'(0) = 0 and a
//! joint's spring moment k_p θ_rel, θ_rel = Y'_{k+1}(0) − Y'_k(L_k), enters
//! both sides' moment balances; a locked actuator makes its angle zero.
//!
//! The roots of det(ω) are bracketed on a fine grid and bisected.

use std::f64::consts::PI;

use flexarm::model::{Arm, Drive, Hub};
use nalgebra::DMatrix;

/// Y^(deriv)(x) coefficients of (a, b, c, d).
fn basis(kappa: f64, length: f64, x: f64, deriv: u32) -> [f64; 4] {
    let (c, s) = ((kappa * x).cos(), (kappa * x).sin());
    let (e0, e1) = ((-kappa * x).exp(), (-kappa * (length - x)).exp());
    let k = kappa.powi(deriv as i32);
    let v = match deriv {
        0 => [c, s, e0, e1],
        1 => [-s, c, -e0, e1],
        2 => [-c, -s, e0, e1],
        3 => [s, -c, -e0, e1],
        _ => unreachable!(),
    };
    v.map(|t| k * t)
}

struct Section {
    length: f64,
    ei: f64,
    kappa: f64,
}

/// The characteristic determinant, rows scaled to unit max norm (a positive
/// scaling: it moves no root and flips no sign).
pub fn determinant(arm: &Arm, omega: f64) -> f64 {
    let n = arm.links.len();
    let sec: Vec<Section> = arm
        .links
        .iter()
        .map(|l| {
            let d = l.diameters_m[0];
            let m = l.density_kg_m3 * PI * d * d / 4.0;
            let ei = l.youngs_modulus_pa * PI * d.powi(4) / 64.0;
            Section {
                length: l.length_m,
                ei,
                kappa: (m * omega * omega / ei).powf(0.25),
            }
        })
        .collect();
    let w2 = omega * omega;
    let mut a = DMatrix::<f64>::zeros(4 * n, 4 * n);
    let mut row = 0;
    // Adds Σ coef · Y_k^(deriv)(x) to the current row.
    let put = |a: &mut DMatrix<f64>, row: usize, k: usize, x: f64, deriv: u32, coef: f64| {
        let b = basis(sec[k].kappa, sec[k].length, x, deriv);
        for j in 0..4 {
            a[(row, 4 * k + j)] += coef * b[j];
        }
    };
    put(&mut a, row, 0, 0.0, 0, 1.0);
    row += 1;
    match (arm.hub, arm.drive(0)) {
        (Hub::Clamped, _) | (_, Drive::Locked) => put(&mut a, row, 0, 0.0, 1, 1.0),
        (Hub::Free { inertia_kg_m2 }, drive) => {
            // A servo is a torsional spring k_p on θ₁ = Y₁'(0).
            put(&mut a, row, 0, 0.0, 2, sec[0].ei);
            put(
                &mut a,
                row,
                0,
                0.0,
                1,
                w2 * inertia_kg_m2 - drive.stiffness_nm_rad(),
            );
        }
    }
    row += 1;
    for (k, joint) in arm.joints.iter().enumerate() {
        let l = sec[k].length;
        // The joint spring k on θ_rel = Y'_{k+1}(0) − Y'_k(L_k) carries the
        // moment k θ_rel to both sides; a locked joint makes θ_rel = 0 and
        // passes the moment on (the limit k → ∞).
        match arm.drive(k + 1) {
            Drive::Locked => {
                put(&mut a, row, k + 1, 0.0, 1, 1.0);
                put(&mut a, row, k, l, 1, -1.0);
                row += 1;
                put(&mut a, row, k, l, 2, sec[k].ei);
                put(&mut a, row, k + 1, 0.0, 2, -sec[k + 1].ei);
                put(&mut a, row, k + 1, 0.0, 1, -w2 * joint.inertia_kg_m2);
                row += 1;
            }
            drive => {
                let spring = drive.stiffness_nm_rad();
                put(&mut a, row, k, l, 2, sec[k].ei);
                put(&mut a, row, k + 1, 0.0, 1, -spring);
                put(&mut a, row, k, l, 1, spring);
                row += 1;
                put(&mut a, row, k + 1, 0.0, 2, sec[k + 1].ei);
                put(&mut a, row, k + 1, 0.0, 1, w2 * joint.inertia_kg_m2 - spring);
                put(&mut a, row, k, l, 1, spring);
                row += 1;
            }
        }
        put(&mut a, row, k, l, 3, sec[k].ei);
        put(&mut a, row, k + 1, 0.0, 3, -sec[k + 1].ei);
        put(&mut a, row, k, l, 0, w2 * joint.mass_kg);
        row += 1;
        put(&mut a, row, k + 1, 0.0, 0, 1.0);
        put(&mut a, row, k, l, 0, -1.0);
        row += 1;
    }
    let last = n - 1;
    let l = sec[last].length;
    put(&mut a, row, last, l, 2, -sec[last].ei);
    put(&mut a, row, last, l, 1, w2 * arm.payload.inertia_kg_m2);
    row += 1;
    put(&mut a, row, last, l, 3, sec[last].ei);
    put(&mut a, row, last, l, 0, w2 * arm.payload.mass_kg);
    for r in 0..4 * n {
        let scale = a.row(r).amax();
        a.row_mut(r).scale_mut(1.0 / scale);
    }
    a.determinant()
}

/// The lowest `count` positive roots ω (rad/s) of the determinant above
/// `omega_min`, scanning geometrically with `steps_per_decade` points.
pub fn natural_omegas(arm: &Arm, count: usize, omega_min: f64) -> Vec<f64> {
    let ratio = 10f64.powf(1.0 / 4000.0);
    let mut roots = Vec::new();
    let mut lo = omega_min;
    let mut f_lo = determinant(arm, lo);
    while roots.len() < count {
        let hi = lo * ratio;
        let f_hi = determinant(arm, hi);
        if f_lo.signum() != f_hi.signum() {
            roots.push(bisect(arm, lo, hi, f_lo));
        }
        lo = hi;
        f_lo = f_hi;
        assert!(lo < 1e9, "no {count} roots below 1e9 rad/s");
    }
    roots
}

fn bisect(arm: &Arm, mut lo: f64, mut hi: f64, f_lo: f64) -> f64 {
    let s_lo = f_lo.signum();
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if determinant(arm, mid).signum() == s_lo {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-15 * hi {
            break;
        }
    }
    0.5 * (lo + hi)
}
