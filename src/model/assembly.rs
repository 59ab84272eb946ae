//! Assembly of the global mass and stiffness matrices of an [`Arm`]
//! (SPEC §1): T = ½ q̇ᵀ M q̇, V = ½ qᵀ K q.
//!
//! Each element's 6 × 6 mass integral over [P, A, w_e] is scattered through
//! the sparse kinematic rows of [`Kinematics`]: M += Σ_ab m_ab r_a r_bᵀ,
//! where r_0 = P_k, r_1 = A_k and r_{2..} are unit rows of the element DOFs.
//! Lumped bodies add J θ̇₁² (hub), m Ẏ_k² and J Ȧ_{k+1}² (joint k),
//! m Ẏ_N² and J Ṡ_N² (payload).

use nalgebra::DMatrix;

use super::arm::{Arm, Hub};
use super::dofs::{DofMap, Kinematics, SparseRow};
use super::element::{ElementMatrices, Weight, element_matrices};

/// An assembled arm: its description, coordinates and matrices.
#[derive(Debug, Clone)]
pub struct Model {
    pub arm: Arm,
    pub dofs: DofMap,
    pub kinematics: Kinematics,
    /// Symmetric positive definite.
    pub mass: DMatrix<f64>,
    /// Symmetric positive semidefinite, `arm.rigid_modes()` zero eigenvalues.
    pub stiffness: DMatrix<f64>,
}

impl Model {
    pub fn new(arm: Arm) -> Self {
        let dofs = DofMap::new(&arm);
        let kinematics = Kinematics::new(&arm, &dofs);
        let n = dofs.len;
        let mut mass = DMatrix::zeros(n, n);
        let mut stiffness = DMatrix::zeros(n, n);
        for (k, link) in arm.links.iter().enumerate() {
            for e in 0..link.elements() {
                let el = element_matrices(link, e, Weight::Value);
                scatter_element(&dofs, &kinematics, k, e, &el, &mut mass, &mut stiffness);
            }
        }
        add_lumped(&arm, &dofs, &kinematics, &mut mass);
        Self {
            arm,
            dofs,
            kinematics,
            mass,
            stiffness,
        }
    }

    pub fn len(&self) -> usize {
        self.dofs.len
    }

    pub fn is_empty(&self) -> bool {
        self.dofs.len == 0
    }
}

/// The six rows r_a through which element `e` of link `k` enters q.
pub fn element_rows(dofs: &DofMap, kin: &Kinematics, k: usize, e: usize) -> [SparseRow; 6] {
    let unit = |i: Option<usize>| i.map(|i| vec![(i, 1.0)]).unwrap_or_default();
    let [a, b, c, d] = dofs.element_dofs(k, e);
    [
        kin.base_position[k].clone(),
        kin.base_angle[k].clone(),
        unit(a),
        unit(b),
        unit(c),
        unit(d),
    ]
}

fn scatter_element(
    dofs: &DofMap,
    kin: &Kinematics,
    k: usize,
    e: usize,
    el: &ElementMatrices,
    mass: &mut DMatrix<f64>,
    stiffness: &mut DMatrix<f64>,
) {
    let rows = element_rows(dofs, kin, k, e);
    for a in 0..6 {
        for b in 0..6 {
            add_outer(mass, el.mass[a][b], &rows[a], &rows[b]);
        }
    }
    for a in 0..4 {
        for b in 0..4 {
            add_outer(stiffness, el.stiffness[a][b], &rows[a + 2], &rows[b + 2]);
        }
    }
}

fn add_lumped(arm: &Arm, dofs: &DofMap, kin: &Kinematics, mass: &mut DMatrix<f64>) {
    if let (Hub::Free { inertia_kg_m2 }, Some(t1)) = (arm.hub, dofs.theta[0]) {
        mass[(t1, t1)] += inertia_kg_m2;
    }
    for (k, joint) in arm.joints.iter().enumerate() {
        add_outer(mass, joint.mass_kg, &kin.tip_position[k], &kin.tip_position[k]);
        add_outer(
            mass,
            joint.inertia_kg_m2,
            &kin.base_angle[k + 1],
            &kin.base_angle[k + 1],
        );
    }
    let last = arm.links.len() - 1;
    let tip = &kin.tip_position[last];
    add_outer(mass, arm.payload.mass_kg, tip, tip);
    let slope = &kin.tip_slope[last];
    add_outer(mass, arm.payload.inertia_kg_m2, slope, slope);
}

/// matrix += c · a bᵀ for sparse rows a, b.
fn add_outer(matrix: &mut DMatrix<f64>, c: f64, a: &SparseRow, b: &SparseRow) {
    if c == 0.0 {
        return;
    }
    for &(i, ci) in a {
        for &(j, cj) in b {
            matrix[(i, j)] += c * ci * cj;
        }
    }
}
