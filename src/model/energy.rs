//! Energies of a configuration q evaluated field by field, in square-root
//! form: V = ½ Σ_e Σ_g w_g h EI(x_g) w''(x_g)² and T = ½ Σ_e Σ_g w_g h m(x_g)
//! y(x_g)² + lumped terms (with q̇ in place of q for the kinetic energy).
//!
//! The quadratic forms qᵀKq and qᵀMq give the same numbers in exact
//! arithmetic, but qᵀKq of a smooth q cancels terms of size EI/h³ down to a
//! result of size κ⁴ EI: a relative loss of 1/(κh)⁴. Squaring the curvature
//! after forming it loses only 1/(κh)², which is what makes the Rayleigh
//! quotient λ = V/T accurate on fine meshes (Parlett, *The Symmetric
//! Eigenvalue Problem*, §4.6 on the accuracy of Rayleigh quotients).

use super::arm::Hub;
use super::assembly::Model;
use super::dofs::evaluate;
use super::hermite;
use super::quadrature::GAUSS6;

/// (index of θ_k, k_p) of every servo.
fn servo_springs(model: &Model) -> impl Iterator<Item = (usize, f64)> + '_ {
    model.dofs.theta.iter().enumerate().filter_map(|(k, t)| {
        let kp = model.arm.drive(k).stiffness_nm_rad();
        t.filter(|_| kp > 0.0).map(|i| (i, kp))
    })
}

/// The nodal Hermite values of element `e` of link `k` in `q` (root node 0).
fn element_values(model: &Model, k: usize, e: usize, q: &[f64]) -> [f64; 4] {
    model.dofs.element_dofs(k, e).map(|i| i.map_or(0.0, |i| q[i]))
}

/// ½ ∫ EI w''² dx over every link, plus ½ k_p θ_k² of every servo: the
/// strain energy of q.
pub fn strain_energy(model: &Model, q: &[f64]) -> f64 {
    let mut v: f64 = servo_springs(model).map(|(i, kp)| kp * q[i] * q[i]).sum();
    for (k, link) in model.arm.links.iter().enumerate() {
        let h = link.element_length_m();
        let (e_mod, section) = (link.youngs_modulus_pa, link.section);
        for e in 0..link.elements() {
            let we = element_values(model, k, e, q);
            let (da, db) = (link.diameters_m[e], link.diameters_m[e + 1]);
            for &(s, w) in &GAUSS6 {
                let d = da + (db - da) * s;
                let c = hermite::curvatures(s, h);
                let curv: f64 = (0..4).map(|j| c[j] * we[j]).sum();
                v += w * h * section.bending_stiffness(e_mod, d) * curv * curv;
            }
        }
    }
    0.5 * v
}

/// ½ q̇ᵀ M q̇ for velocities `qd`, field by field plus lumped bodies.
pub fn kinetic_energy(model: &Model, qd: &[f64]) -> f64 {
    let kin = &model.kinematics;
    let mut t = 0.0;
    for (k, link) in model.arm.links.iter().enumerate() {
        let h = link.element_length_m();
        let (rho, section) = (link.density_kg_m3, link.section);
        let p = evaluate(&kin.base_position[k], qd);
        let a = evaluate(&kin.base_angle[k], qd);
        let axial = evaluate(&kin.base_axial[k], qd);
        for e in 0..link.elements() {
            let we = element_values(model, k, e, qd);
            let (da, db) = (link.diameters_m[e], link.diameters_m[e + 1]);
            for &(s, w) in &GAUSS6 {
                let d = da + (db - da) * s;
                let n = hermite::values(s, h);
                let x = (e as f64 + s) * h;
                let y = p + x * a + (0..4).map(|j| n[j] * we[j]).sum::<f64>();
                t += w * h * section.mass_per_length(rho, d) * (y * y + axial * axial);
            }
        }
    }
    let arm = &model.arm;
    if let (Hub::Free { inertia_kg_m2 }, Some(t1)) = (arm.hub, model.dofs.theta[0]) {
        t += inertia_kg_m2 * qd[t1] * qd[t1];
    }
    for (k, joint) in arm.joints.iter().enumerate() {
        t += joint.mass_kg
            * (evaluate(&kin.tip_position[k], qd).powi(2) + evaluate(&kin.base_axial[k], qd).powi(2));
        t += joint.inertia_kg_m2 * evaluate(&kin.base_angle[k + 1], qd).powi(2);
    }
    let last = arm.links.len() - 1;
    t += arm.payload.mass_kg
        * (evaluate(&kin.tip_position[last], qd).powi(2) + evaluate(&kin.base_axial[last], qd).powi(2));
    t += arm.payload.inertia_kg_m2 * evaluate(&kin.tip_slope[last], qd).powi(2);
    0.5 * t
}

/// The Rayleigh quotient λ = V(φ) / T(φ) in square-root form.
pub fn rayleigh_quotient(model: &Model, phi: &[f64]) -> f64 {
    strain_energy(model, phi) / kinetic_energy(model, phi)
}

/// The Rayleigh–Ritz matrices Vᵀ K V and Vᵀ M V of the columns of `v`, in
/// square-root form: Σ w h EI c_a c_b and Σ w h m y_a y_b over Gauss points
/// (plus lumped bodies), with c and y the curvature and lateral position
/// fields of each column. Same numbers as the quadratic forms in exact
/// arithmetic, without their cancellation on fine meshes.
pub fn energy_matrices(
    model: &Model,
    v: &nalgebra::DMatrix<f64>,
) -> (nalgebra::DMatrix<f64>, nalgebra::DMatrix<f64>) {
    let p = v.ncols();
    let kin = &model.kinematics;
    let (mut kr, mut mr) = (nalgebra::DMatrix::zeros(p, p), nalgebra::DMatrix::zeros(p, p));
    let col = |j: usize| v.column(j);
    let mut curv = vec![0.0; p];
    let mut y = vec![0.0; p];
    let outer = |m: &mut nalgebra::DMatrix<f64>, w: f64, x: &[f64]| {
        for a in 0..p {
            let wa = w * x[a];
            for b in a..p {
                m[(a, b)] += wa * x[b];
            }
        }
    };
    for (k, link) in model.arm.links.iter().enumerate() {
        let h = link.element_length_m();
        let (rho, e_mod, section) = (link.density_kg_m3, link.youngs_modulus_pa, link.section);
        let base_p: Vec<f64> = (0..p)
            .map(|j| kin.base_position[k].iter().map(|&(i, c)| c * col(j)[i]).sum())
            .collect();
        let base_a: Vec<f64> = (0..p)
            .map(|j| kin.base_angle[k].iter().map(|&(i, c)| c * col(j)[i]).sum())
            .collect();
        let axial: Vec<f64> = (0..p)
            .map(|j| kin.base_axial[k].iter().map(|&(i, c)| c * col(j)[i]).sum())
            .collect();
        let bent = axial.iter().any(|&v| v != 0.0);
        for e in 0..link.elements() {
            let dofs = model.dofs.element_dofs(k, e);
            let (da, db) = (link.diameters_m[e], link.diameters_m[e + 1]);
            for &(s, w) in &GAUSS6 {
                let d = da + (db - da) * s;
                let c = hermite::curvatures(s, h);
                let n = hermite::values(s, h);
                let x = (e as f64 + s) * h;
                for j in 0..p {
                    let we = dofs.map(|i| i.map_or(0.0, |i| col(j)[i]));
                    curv[j] = (0..4).map(|t| c[t] * we[t]).sum();
                    y[j] = base_p[j] + x * base_a[j] + (0..4).map(|t| n[t] * we[t]).sum::<f64>();
                }
                let (stiffness, mass) = (
                    section.bending_stiffness(e_mod, d),
                    section.mass_per_length(rho, d),
                );
                outer(&mut kr, w * h * stiffness, &curv);
                outer(&mut mr, w * h * mass, &y);
                if bent {
                    outer(&mut mr, w * h * mass, &axial);
                }
            }
        }
    }
    for (i, kp) in servo_springs(model) {
        let theta: Vec<f64> = (0..p).map(|j| col(j)[i]).collect();
        outer(&mut kr, kp, &theta);
    }
    let mut lumped = |row: &super::dofs::SparseRow, m: f64| {
        if m > 0.0 && !row.is_empty() {
            let vals: Vec<f64> = (0..p)
                .map(|j| row.iter().map(|&(i, c)| c * col(j)[i]).sum())
                .collect();
            outer(&mut mr, m, &vals);
        }
    };
    let arm = &model.arm;
    if let (Hub::Free { inertia_kg_m2 }, Some(t1)) = (arm.hub, model.dofs.theta[0]) {
        lumped(&vec![(t1, 1.0)], inertia_kg_m2);
    }
    for (k, joint) in arm.joints.iter().enumerate() {
        lumped(&kin.tip_position[k], joint.mass_kg);
        lumped(&kin.base_axial[k], joint.mass_kg);
        lumped(&kin.base_angle[k + 1], joint.inertia_kg_m2);
    }
    let last = arm.links.len() - 1;
    lumped(&kin.tip_position[last], arm.payload.mass_kg);
    lumped(&kin.base_axial[last], arm.payload.mass_kg);
    lumped(&kin.tip_slope[last], arm.payload.inertia_kg_m2);
    for a in 0..p {
        for b in 0..a {
            kr[(a, b)] = kr[(b, a)];
            mr[(a, b)] = mr[(b, a)];
        }
    }
    (kr, mr)
}
