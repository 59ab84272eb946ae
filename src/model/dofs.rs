//! Generalized coordinates and the linearized kinematics of the chain.
//!
//! Order (docs/model.md): θ₁, link-1 nodal (w, w') for nodes 1..n₁, θ₂, link-2
//! nodal values, … The root node of each link is clamped in its moving frame
//! and carries no coordinate; a clamped hub removes θ₁, a locked drive θ_k.
//!
//! Every kinematic quantity below is linear in q and stored as a sparse row
//! (coefficients over q):
//!
//! ```text
//! P_1 = 0,               A_1 = θ₁
//! Y_k = P_k + L_k A_k + w_k(L_k)      (tip lateral position)
//! S_k = A_k + w_k'(L_k)               (tip absolute slope)
//! P_{k+1} = Y_k,         A_{k+1} = S_k + θ_{k+1}
//! ```
//!
//! so that y_k(x) = P_k + x A_k + w_k(x).

use super::arm::Arm;

/// A linear form over the generalized coordinates: Σ c_i q_i.
pub type SparseRow = Vec<(usize, f64)>;

/// Where each coordinate lives in q.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DofMap {
    /// Index of θ_k, or `None` for θ₁ of a clamped hub.
    pub theta: Vec<Option<usize>>,
    /// Index of w at node 1 of link k; w' follows it, then node 2, …
    pub first_nodal: Vec<usize>,
    /// Elements per link.
    pub elements: Vec<usize>,
    pub len: usize,
}

impl DofMap {
    pub fn new(arm: &Arm) -> Self {
        let mut next = 0;
        let mut theta = Vec::with_capacity(arm.links.len());
        let mut first_nodal = Vec::with_capacity(arm.links.len());
        for (k, link) in arm.links.iter().enumerate() {
            if !arm.moves(k) {
                theta.push(None);
            } else {
                theta.push(Some(next));
                next += 1;
            }
            first_nodal.push(next);
            next += 2 * link.elements();
        }
        Self {
            theta,
            first_nodal,
            elements: arm.links.iter().map(|l| l.elements()).collect(),
            len: next,
        }
    }

    /// Global indices of the element's four Hermite DOFs (w_a, w'_a, w_b,
    /// w'_b); `None` for the clamped root node of the link.
    pub fn element_dofs(&self, link: usize, element: usize) -> [Option<usize>; 4] {
        let node = |j: usize| (j > 0).then(|| self.first_nodal[link] + 2 * (j - 1));
        let a = node(element);
        let b = node(element + 1);
        [a, a.map(|i| i + 1), b, b.map(|i| i + 1)]
    }

    /// Index of w at the tip node of a link.
    pub fn tip_deflection(&self, link: usize) -> usize {
        self.first_nodal[link] + 2 * (self.elements[link] - 1)
    }

    /// Index of w' at the tip node of a link.
    pub fn tip_slope(&self, link: usize) -> usize {
        self.tip_deflection(link) + 1
    }
}

/// The linear kinematic forms of every link (see the module docs), about
/// the arm's pose: link k's frame turns by ψ_k = Σ_{j≤k} pose_j, and the
/// displacement of its base is Σ_{j<k} n_j U_j, U_j = L_j A_j + w_j(L_j)
/// the lateral displacement of link j's tip relative to its base (links
/// axially rigid), n_j link j's lateral direction. In link k's frame that
/// is a lateral part Σ cos(ψ_k − ψ_j) U_j and an axial part
/// Σ sin(ψ_k − ψ_j) U_j; at the straight pose the axial parts vanish.
#[derive(Debug, Clone)]
pub struct Kinematics {
    /// Lateral displacement of link k's base, in link k's frame.
    pub base_position: Vec<SparseRow>,
    /// Axial displacement of link k's base (and of all of link k), in its frame.
    pub base_axial: Vec<SparseRow>,
    /// Rotation of link k's frame: Σ_{j≤k} θ_j + Σ_{j<k} w_j'(L_j).
    pub base_angle: Vec<SparseRow>,
    /// Lateral displacement of link k's tip, in link k's frame.
    pub tip_position: Vec<SparseRow>,
    /// Rotation of the tangent at link k's tip.
    pub tip_slope: Vec<SparseRow>,
    /// Displacement of link k's base along the base frame's Y axis.
    pub base_y: Vec<SparseRow>,
    /// cos ψ_k: a lateral displacement in link k's frame moves Y by this much.
    pub cos_psi: Vec<f64>,
    /// Displacement of the last tip along the base frame's Y axis.
    pub tip_y: SparseRow,
}

impl Kinematics {
    pub fn new(arm: &Arm, dofs: &DofMap) -> Self {
        let n = arm.links.len();
        let mut kin = Self {
            base_position: Vec::with_capacity(n),
            base_axial: Vec::with_capacity(n),
            base_angle: Vec::with_capacity(n),
            tip_position: Vec::with_capacity(n),
            tip_slope: Vec::with_capacity(n),
            base_y: Vec::with_capacity(n),
            cos_psi: Vec::with_capacity(n),
            tip_y: Vec::new(),
        };
        let psi: Vec<f64> = (0..n)
            .scan(0.0, |acc, k| {
                *acc += arm.pose(k);
                Some(*acc)
            })
            .collect();
        let scaled = |row: &SparseRow, c: f64| row.iter().map(|&(i, v)| (i, c * v)).collect::<SparseRow>();
        // U_j, the tip of link j relative to its base, laterally.
        let mut relative_tips: Vec<SparseRow> = Vec::with_capacity(n);
        let mut angle: SparseRow = Vec::new();
        for (k, link) in arm.links.iter().enumerate() {
            angle.extend(dofs.theta[k].map(|i| (i, 1.0)));
            let (mut lateral, mut axial) = (SparseRow::new(), SparseRow::new());
            for (j, u) in relative_tips.iter().enumerate() {
                let turn = psi[k] - psi[j];
                lateral.extend(scaled(u, turn.cos()));
                axial.extend(scaled(u, turn.sin()));
            }
            let mut u = scaled(&angle, link.length_m);
            u.push((dofs.tip_deflection(k), 1.0));
            let mut tip_position = lateral.clone();
            tip_position.extend(u.iter().copied());
            let mut tip_slope = angle.clone();
            tip_slope.push((dofs.tip_slope(k), 1.0));
            kin.base_position.push(lateral);
            kin.base_axial.push(axial);
            kin.base_angle.push(angle);
            kin.tip_position.push(tip_position);
            angle = tip_slope.clone();
            kin.tip_slope.push(tip_slope);
            kin.base_y.push(kin.tip_y.clone());
            kin.cos_psi.push(psi[k].cos());
            kin.tip_y.extend(scaled(&u, psi[k].cos()));
            relative_tips.push(u);
        }
        kin
    }
}

/// Evaluates a sparse row on a coordinate vector.
pub fn evaluate(row: &SparseRow, q: &[f64]) -> f64 {
    row.iter().map(|&(i, c)| c * q[i]).sum()
}
