//! The kinetic energy, gravity's potential and the angular momentum of a
//! nonlinear state: what the conservation tests and diagnostics measure.

use super::{Motion, MotionState, Vec2, cross, perp, rotate};
use crate::model::arm::Hub;

impl Motion<'_> {
    /// Kinetic energy T, gravity's potential and the angular momentum
    /// about the hub of `state` (from [`Motion::evaluate`]).
    pub fn energy_and_momentum(&self, state: &MotionState) -> (f64, f64, f64) {
        let arm = self.arm();
        let n = self.links.len();
        let (mut t, mut vg, mut h) = (0.0, 0.0, 0.0);
        let g = state.g_m_s2;
        let mut body = |m: f64, r: Vec2, v: Vec2| {
            t += 0.5 * m * (v[0] * v[0] + v[1] * v[1]);
            vg += m * g * r[1];
            h += m * cross(r, v);
        };
        for k in 0..n {
            let frame = &state.frames[k];
            let (c, s) = (frame.angle_rad.cos(), frame.angle_rad.sin());
            for (pts, weights) in state.points[k].iter().zip(&self.links[k].weights) {
                for (p, &w) in pts.iter().zip(weights) {
                    let pr = perp(p.rho);
                    let local = [
                        frame.rate_rad_s * pr[0] + p.rho_rate[0],
                        frame.rate_rad_s * pr[1] + p.rho_rate[1],
                    ];
                    let (r, v) = (rotate(c, s, p.rho), rotate(c, s, local));
                    body(
                        w,
                        [frame.origin_m[0] + r[0], frame.origin_m[1] + r[1]],
                        [frame.velocity_m_s[0] + v[0], frame.velocity_m_s[1] + v[1]],
                    );
                }
            }
            let next = &state.frames[k + 1];
            let m = if k + 1 < n {
                arm.joints[k].mass_kg
            } else {
                arm.payload.mass_kg
            };
            body(m, next.origin_m, next.velocity_m_s);
        }
        let mut spin = |j: f64, rate: f64| {
            t += 0.5 * j * rate * rate;
            h += j * rate;
        };
        if let Hub::Free { inertia_kg_m2 } = arm.hub {
            spin(inertia_kg_m2, state.frames[0].rate_rad_s);
        }
        for k in 1..n {
            spin(arm.joints[k - 1].inertia_kg_m2, state.frames[k].rate_rad_s);
        }
        spin(arm.payload.inertia_kg_m2, state.frames[n].rate_rad_s);
        (t, vg, h)
    }
}
