//! Assembly of the global mass and stiffness matrices of an [`Arm`]
//! (docs/model.md): T = ½ q̇ᵀ M q̇, V = ½ qᵀ K q.
//!
//! Each element's 6 × 6 mass integral over [P, A, w_e] is scattered through
//! the sparse kinematic rows of [`Kinematics`]: M += Σ_ab m_ab r_a r_bᵀ,
//! where r_0 = P_k, r_1 = A_k and r_{2..} are unit rows of the element DOFs.
//! Lumped bodies add J θ̇₁² (hub), m Ẏ_k² and J Ȧ_{k+1}² (joint k),
//! m Ẏ_N² and J Ṡ_N² (payload). At a bent pose each link and the point
//! masses at its tip also translate axially with the link's base (the
//! axial row X_k of [`Kinematics`]): M += m X_k X_kᵀ.

use super::arm::{Arm, ArmError, Hub};
use super::dofs::{DofMap, Kinematics};
use super::element::{ElementMatrices, element_matrices};
use super::profile::ProfileMatrix;

/// An assembled arm: its description, coordinates and matrices.
#[derive(Debug, Clone)]
pub struct Model {
    pub arm: Arm,
    pub dofs: DofMap,
    pub kinematics: Kinematics,
    /// Symmetric positive definite, in fill-free profile storage.
    pub mass: ProfileMatrix,
    /// Symmetric positive semidefinite, `arm.rigid_modes()` zero
    /// eigenvalues (servo stiffness included); the same profile as `mass`.
    pub stiffness: ProfileMatrix,
}

impl Model {
    /// The model of an arm built in code: checked first, so that no input
    /// can make assembly panic.
    pub fn try_new(arm: Arm) -> Result<Self, ArmError> {
        arm.validate()?;
        Ok(Self::new(arm))
    }

    /// The model of a valid arm (from a problem file, or checked by
    /// [`Arm::validate`]); use [`Model::try_new`] for any other.
    ///
    /// # Panics
    /// On an arm that [`Arm::validate`] rejects (e.g. with no links).
    pub fn new(arm: Arm) -> Self {
        debug_assert_eq!(arm.validate(), Ok(()));
        let dofs = DofMap::new(&arm);
        let kinematics = Kinematics::new(&arm, &dofs);
        let groups = CoupledGroups::new(&arm, &dofs, &kinematics);
        let pattern = ProfileMatrix::new(fill_free_order(&arm, &dofs), groups.iter());
        let mut mass = pattern.zeros_like();
        let mut stiffness = pattern;
        for (k, link) in arm.links.iter().enumerate() {
            for e in 0..link.elements() {
                let el = element_matrices(link, e);
                scatter_mass(&dofs, &kinematics, k, e, &el, &mut mass);
                scatter_stiffness(&dofs, k, e, &el, &mut stiffness);
            }
        }
        add_lumped(&arm, &dofs, &kinematics, &mut mass);
        for (k, theta) in dofs.theta.iter().enumerate() {
            if let Some(i) = *theta {
                let kp = arm.drive(k).stiffness_nm_rad();
                if kp > 0.0 {
                    stiffness.add(i, i, kp);
                }
            }
        }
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

    /// The mass matrix through other kinematic rows of the same coordinates
    /// (the nonlinear model's tangent at a state), with the element
    /// integrals `elements[k][e]` of [`element_matrices`].
    pub fn mass_with(&self, kinematics: &Kinematics, elements: &[Vec<ElementMatrices>]) -> ProfileMatrix {
        let mut mass = self.mass.zeros_like();
        for (k, link) in elements.iter().enumerate() {
            for (e, el) in link.iter().enumerate() {
                scatter_mass(&self.dofs, kinematics, k, e, el, &mut mass);
            }
        }
        add_lumped(&self.arm, &self.dofs, kinematics, &mut mass);
        mass
    }

    /// The servo dampers: (index of θ_k, k_d) for every servo with k_d > 0.
    /// They make C non-proportional: C = αM + βK + Σ k_d e_k e_kᵀ.
    pub fn servo_damping(&self) -> Vec<(usize, f64)> {
        self.dofs
            .theta
            .iter()
            .enumerate()
            .filter_map(|(k, t)| {
                let kd = self.arm.drive(k).damping_nms_rad();
                t.filter(|_| kd > 0.0).map(|i| (i, kd))
            })
            .collect()
    }

    /// Indices of the θ_k of free actuators: the rigid modes are their
    /// unit vectors (w is measured in moving frames).
    pub fn rigid_coordinates(&self) -> Vec<usize> {
        self.dofs
            .theta
            .iter()
            .enumerate()
            .filter(|(k, _)| self.arm.drive(*k) == super::drives::Drive::Free)
            .filter_map(|(_, t)| *t)
            .collect()
    }

    pub fn is_empty(&self) -> bool {
        self.dofs.len == 0
    }
}

/// Nodal coordinates link by link, then the border: every joint angle and
/// the tip coordinates of every link but the last (they enter the
/// kinematics of all later links).
fn fill_free_order(arm: &Arm, dofs: &DofMap) -> Vec<usize> {
    let last = arm.links.len() - 1;
    let mut border: Vec<usize> = dofs.theta.iter().flatten().copied().collect();
    for k in 0..last {
        border.extend([dofs.tip_deflection(k), dofs.tip_slope(k)]);
    }
    let mut order: Vec<usize> = (0..dofs.len).filter(|i| !border.contains(i)).collect();
    border.sort_unstable();
    order.extend(border);
    order
}

/// Sets of coordinates coupled by one element or one lumped body, all in
/// one list (two allocations for the whole arm, not one per element).
struct CoupledGroups {
    ids: Vec<usize>,
    /// End of each group in `ids`.
    ends: Vec<usize>,
}

impl CoupledGroups {
    fn new(arm: &Arm, dofs: &DofMap, kin: &Kinematics) -> Self {
        let mut groups = Self {
            ids: Vec::new(),
            ends: Vec::new(),
        };
        let mut push = |rows: &[&[(usize, f64)]]| {
            groups
                .ids
                .extend(rows.iter().flat_map(|r| r.iter().map(|&(i, _)| i)));
            groups.ends.push(groups.ids.len());
        };
        let mut units = Units::default();
        for (k, link) in arm.links.iter().enumerate() {
            for e in 0..link.elements() {
                push(&element_rows(dofs, kin, k, e, &mut units));
            }
        }
        for k in 0..arm.joints.len() {
            push(&[&kin.tip_position[k]]);
            push(&[&kin.base_angle[k + 1]]);
        }
        let last = arm.links.len() - 1;
        push(&[&kin.tip_position[last], &kin.tip_slope[last]]);
        groups
    }

    fn iter(&self) -> impl Iterator<Item = &[usize]> {
        let starts = std::iter::once(0).chain(self.ends.iter().copied());
        starts.zip(&self.ends).map(|(a, &b)| &self.ids[a..b])
    }
}

/// The unit rows of an element's four nodal coordinates (empty where the
/// coordinate is clamped), held by the caller of [`element_rows`].
type Units = [[(usize, f64); 1]; 4];

/// The six rows r_a through which element `e` of link `k` enters q: the
/// base's position and angle, then the four nodal unit rows (in `units`).
fn element_rows<'a>(
    dofs: &DofMap,
    kin: &'a Kinematics,
    k: usize,
    e: usize,
    units: &'a mut Units,
) -> [&'a [(usize, f64)]; 6] {
    let unit = |u: &'a mut [(usize, f64); 1], i: Option<usize>| -> &'a [(usize, f64)] {
        match i {
            Some(i) => {
                u[0] = (i, 1.0);
                u
            }
            None => &[],
        }
    };
    let [a, b, c, d] = units;
    let [da, db, dc, dd] = dofs.element_dofs(k, e);
    [
        &kin.base_position[k],
        &kin.base_angle[k],
        unit(a, da),
        unit(b, db),
        unit(c, dc),
        unit(d, dd),
    ]
}

fn scatter_mass(
    dofs: &DofMap,
    kin: &Kinematics,
    k: usize,
    e: usize,
    el: &ElementMatrices,
    mass: &mut ProfileMatrix,
) {
    let mut units = Units::default();
    let rows = element_rows(dofs, kin, k, e, &mut units);
    for a in 0..6 {
        for b in 0..6 {
            add_outer(mass, el.mass[a][b], rows[a], rows[b]);
        }
    }
    // The whole element translates axially with its base: ∫ m dx X Xᵀ.
    add_outer(mass, el.mass[0][0], &kin.base_axial[k], &kin.base_axial[k]);
}

fn scatter_stiffness(dofs: &DofMap, k: usize, e: usize, el: &ElementMatrices, stiffness: &mut ProfileMatrix) {
    let dof = dofs.element_dofs(k, e);
    for a in 0..4 {
        for b in 0..4 {
            if let (Some(i), Some(j)) = (dof[a], dof[b]) {
                let v = el.stiffness[a][b];
                stiffness.add(i, j, if i == j { v } else { 0.5 * v });
            }
        }
    }
}

fn add_lumped(arm: &Arm, dofs: &DofMap, kin: &Kinematics, mass: &mut ProfileMatrix) {
    if let (Hub::Free { inertia_kg_m2 }, Some(t1)) = (arm.hub, dofs.theta[0]) {
        mass.add(t1, t1, inertia_kg_m2);
    }
    for (k, joint) in arm.joints.iter().enumerate() {
        add_outer(mass, joint.mass_kg, &kin.tip_position[k], &kin.tip_position[k]);
        add_outer(mass, joint.mass_kg, &kin.base_axial[k], &kin.base_axial[k]);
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
    let axial = &kin.base_axial[last];
    add_outer(mass, arm.payload.mass_kg, axial, axial);
    let slope = &kin.tip_slope[last];
    add_outer(mass, arm.payload.inertia_kg_m2, slope, slope);
}

/// matrix += c · a bᵀ for sparse rows a, b. Every caller also adds the
/// transposed term (the element loops run over all (a, b) pairs, the
/// lumped bodies have a = b), and a symmetric entry is stored once, so an
/// off-diagonal product adds half of itself from each order.
fn add_outer(matrix: &mut ProfileMatrix, c: f64, a: &[(usize, f64)], b: &[(usize, f64)]) {
    if c == 0.0 {
        return;
    }
    for &(i, ci) in a {
        for &(j, cj) in b {
            let v = c * ci * cj;
            matrix.add(i, j, if i == j { v } else { 0.5 * v });
        }
    }
}
