//! The tangent mass of the nonlinear model at a state: the chord matrix of
//! Newton's iterations.

use super::{Motion, MotionState, Vec2, perp, rotate};
use crate::model::dofs::{Kinematics, SparseRow};
use crate::model::profile::ProfileMatrix;

impl Motion<'_> {
    /// The tangent mass at `state`: see [`Motion::tangent_kinematics`].
    pub fn tangent_mass(&self, state: &MotionState) -> ProfileMatrix {
        self.model
            .mass_with(&self.tangent_kinematics(state), &self.elements)
    }

    /// The kinematic rows of the linear model at the state's frames (its
    /// joint angles and tip positions, deflection rates left out): M of
    /// [`crate::model::Model::mass_with`] with them is the mass matrix of the nonlinear
    /// model to first order in the deflections, the tangent of Newton's
    /// iterations.
    pub fn tangent_kinematics(&self, state: &MotionState) -> Kinematics {
        let dofs = self.dofs();
        let n = self.links.len();
        let mut kin = Kinematics {
            base_position: Vec::with_capacity(n),
            base_axial: Vec::with_capacity(n),
            base_angle: Vec::with_capacity(n),
            tip_position: Vec::with_capacity(n),
            tip_slope: Vec::with_capacity(n),
            base_y: Vec::new(),
            cos_psi: Vec::new(),
            tip_y: Vec::new(),
        };
        // Ṙ_k = Σ_i B_i q̇_i (base frame), φ̇_k = Σ_i a_i q̇_i.
        let mut velocity: Vec<(usize, Vec2)> = Vec::new();
        let mut angle: SparseRow = Vec::new();
        let project = |rows: &[(usize, Vec2)], d: Vec2| -> SparseRow {
            rows.iter()
                .map(|&(i, b)| (i, b[0] * d[0] + b[1] * d[1]))
                .collect()
        };
        for k in 0..n {
            let frame = &state.frames[k];
            let (c, s) = (frame.angle_rad.cos(), frame.angle_rad.sin());
            angle.extend(dofs.theta[k].map(|i| (i, 1.0)));
            let (axis, lateral) = ([c, s], [-s, c]);
            let base_position = project(&velocity, lateral);
            let mut tip_position = base_position.clone();
            tip_position.extend(angle.iter().map(|&(i, a)| (i, self.links[k].length_m * a)));
            tip_position.push((dofs.tip_deflection(k), 1.0));
            let mut tip_slope = angle.clone();
            tip_slope.push((dofs.tip_slope(k), 1.0));
            kin.base_axial.push(project(&velocity, axis));
            kin.base_position.push(base_position);
            kin.base_angle.push(angle.clone());
            kin.tip_position.push(tip_position);
            kin.tip_slope.push(tip_slope.clone());
            let arm_to_tip = perp(rotate(c, s, frame.tip));
            velocity.extend(angle.iter().map(|&(i, a)| (i, arm_to_tip.map(|x| a * x))));
            velocity.push((dofs.tip_deflection(k), lateral));
            angle = tip_slope;
        }
        kin
    }
}
