//! The nonlinear model of the arm (docs/model.md, "The nonlinear model"):
//! exact planar rotations of floating link frames, small elastic
//! deflections in each frame with the same Hermite elements, links axially
//! rigid with their foreshortening.
//!
//! Link k's frame sits at its base R_k and turns by its absolute angle
//! φ_k = Σ_{j≤k} (pose_j + θ_j) + Σ_{j<k} w_j'(L_j). A point at x is at
//!
//! ```text
//! r = R_k + A(φ_k) ρ,   ρ = (x − s_k(x), w_k(x)),   s_k(x) = ½ ∫₀ˣ w_k'² dξ
//! R_{k+1} = R_k + A(φ_k) ρ(L_k)
//! ```
//!
//! T = ½ Σ ∫ m |ṙ|² dx + lumped bodies, V = ½ qᵀ K q (+ gravity); the
//! equations of motion are those of this Lagrangian, evaluated as virtual
//! work, Q_i = Σ ∫ m ∂r/∂q_i · r̈ dx + …, by one forward pass (frames and
//! accelerations, link by link) and one backward pass (each joint carries
//! the force and moment of everything beyond it). The foreshortening s
//! turns the axial inertia of everything beyond a section into a tension
//! N(ξ) there, whose work ∫ N w' δw' dξ is the centrifugal stiffening.
//! Gravity g along −Y is a base accelerating upward at g (d'Alembert).
//! Every integral is the same 6-point Gauss rule as the linear model's;
//! s at a Gauss point is the exact integral of the element's w'².
//!
//! Everything is O(DOFs) per evaluation. Linearized about a pose at rest,
//! these equations are the linear model's M q̈ + K q = F.

mod energy;
mod tangent;

use super::arm::{Arm, Hub};
use super::assembly::Model;
use super::dofs::DofMap;
use super::element::{ElementMatrices, element_matrices};
use super::hermite;
use super::quadrature::GAUSS6;

type Vec2 = [f64; 2];

fn cross(a: Vec2, b: Vec2) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

/// A(φ) v.
fn rotate(c: f64, s: f64, v: Vec2) -> Vec2 {
    [c * v[0] - s * v[1], s * v[0] + c * v[1]]
}

/// A(φ)ᵀ v.
fn unrotate(c: f64, s: f64, v: Vec2) -> Vec2 {
    [c * v[0] + s * v[1], -s * v[0] + c * v[1]]
}

/// ẑ × v.
fn perp(v: Vec2) -> Vec2 {
    [-v[1], v[0]]
}

fn dot4(a: &[f64; 4], b: &[f64; 4]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]
}

/// What does not change during a run, per link.
#[derive(Debug, Clone)]
struct LinkData {
    length_m: f64,
    element_m: f64,
    /// Per element and Gauss point: the mass weight w h m(x), and that
    /// weight times each Hermite value N_i there.
    weights: Vec<[f64; 6]>,
    weighted_shapes: Vec<[[f64; 4]; 6]>,
    /// Hermite values N and slopes N' at the six Gauss points.
    shapes: [[f64; 4]; 6],
    slopes: [[f64; 4]; 6],
    /// s from the element's start to Gauss point g is ½ Σ_j I[g][j] w'(t_j)²:
    /// I[g][j] = h ∫₀^{t_g} ℓ_j dt with ℓ_j the Lagrange polynomials on the
    /// Gauss points (exact: w'² has degree 4).
    partial: [[f64; 6]; 6],
    /// … and over the whole element with the Gauss weights h w_j.
    whole: [f64; 6],
}

impl LinkData {
    fn new(link: &super::arm::Link) -> Self {
        let h = link.element_length_m();
        let weights: Vec<[f64; 6]> = (0..link.elements())
            .map(|e| {
                let (da, db) = (link.diameters_m[e], link.diameters_m[e + 1]);
                let mut w = [0.0; 6];
                for (g, &(s, wg)) in GAUSS6.iter().enumerate() {
                    let d = da + (db - da) * s;
                    w[g] = wg * h * link.section.mass_per_length(link.density_kg_m3, d);
                }
                w
            })
            .collect();
        let nodes = GAUSS6.map(|g| g.0);
        let lagrange = |j: usize, t: f64| {
            (0..6)
                .filter(|&m| m != j)
                .map(|m| (t - nodes[m]) / (nodes[j] - nodes[m]))
                .product::<f64>()
        };
        let mut partial = [[0.0; 6]; 6];
        for (g, row) in partial.iter_mut().enumerate() {
            for (j, x) in row.iter_mut().enumerate() {
                // ℓ_j has degree 5: the 6-point rule on [0, t_g] is exact.
                *x = GAUSS6
                    .iter()
                    .map(|&(u, wu)| wu * nodes[g] * h * lagrange(j, u * nodes[g]))
                    .sum();
            }
        }
        let shapes = GAUSS6.map(|(s, _)| hermite::values(s, h));
        let weighted_shapes = weights
            .iter()
            .map(|w| std::array::from_fn(|g| shapes[g].map(|n| w[g] * n)))
            .collect();
        Self {
            length_m: link.length_m,
            element_m: h,
            weights,
            weighted_shapes,
            shapes,
            slopes: GAUSS6.map(|(s, _)| hermite::slopes(s, h)),
            partial,
            whole: GAUSS6.map(|(_, w)| w * h),
        }
    }
}

/// The frame of one link and its rates, in the base frame.
#[derive(Debug, Clone, Copy, Default)]
pub struct Frame {
    pub angle_rad: f64,
    pub rate_rad_s: f64,
    pub acceleration_rad_s2: f64,
    /// R_k, Ṙ_k, R̈_k (R̈ includes the upward g of gravity).
    pub origin_m: Vec2,
    pub velocity_m_s: Vec2,
    pub acceleration_m_s2: Vec2,
    /// ρ(L) of the link's tip in its frame, and its rates.
    tip: Vec2,
    tip_rate: Vec2,
}

/// A Gauss point: where it is in its frame and its acceleration there.
#[derive(Debug, Clone, Copy, Default)]
struct Point {
    rho: Vec2,
    rho_rate: Vec2,
    acceleration: Vec2,
    /// w' there.
    slope: f64,
}

/// The kinematics of every link at one state (q, q̇, q̈), reused between
/// evaluations.
#[derive(Debug, Clone, Default)]
pub struct MotionState {
    /// One per link, then the tip of the last link as a frame.
    pub frames: Vec<Frame>,
    /// Per link, per element, per Gauss point.
    points: Vec<Vec<[Point; 6]>>,
    /// Per link, per element: its four DOF values.
    deflections: Vec<Vec<[f64; 4]>>,
    g_m_s2: f64,
}

impl MotionState {
    /// Absolute position of the last tip in the base frame (m).
    pub fn tip_m(&self) -> Vec2 {
        self.frames.last().map_or([0.0; 2], |f| f.origin_m)
    }
}

/// The nonlinear model of an assembled arm.
#[derive(Debug, Clone)]
pub struct Motion<'a> {
    pub model: &'a Model,
    links: Vec<LinkData>,
    /// The linear model's element integrals, for the tangent mass.
    elements: Vec<Vec<ElementMatrices>>,
    /// The foreshortening terms (centrifugal stiffening). Off gives the
    /// classic floating-frame model whose spin-up diverges (Kane, Ryan &
    /// Banerjee 1987); only for that comparison.
    pub foreshortening: bool,
}

/// The inertial generalized forces of one state.
#[derive(Debug, Clone, Default)]
pub struct Inertia {
    /// Σ ∫ m ∂r/∂q · r̈ (with gravity and the foreshortening tension), over q.
    pub forces: Vec<f64>,
    /// Per actuator: the moment about joint k of the inertia of link k and
    /// everything beyond it: the torque actuator k applies in that state.
    pub joint_torque_nm: Vec<f64>,
}

impl<'a> Motion<'a> {
    pub fn new(model: &'a Model) -> Self {
        Self {
            model,
            links: model.arm.links.iter().map(LinkData::new).collect(),
            elements: model
                .arm
                .links
                .iter()
                .map(|l| (0..l.elements()).map(|e| element_matrices(l, e)).collect())
                .collect(),
            foreshortening: true,
        }
    }

    fn arm(&self) -> &Arm {
        &self.model.arm
    }

    fn dofs(&self) -> &DofMap {
        &self.model.dofs
    }

    /// θ_k's value in x (0 when θ_k is no coordinate).
    fn theta(&self, x: &[f64], k: usize) -> f64 {
        self.dofs().theta[k].map_or(0.0, |i| x[i])
    }

    /// Fills `state` with the kinematics at (q, v, a), gravity g along −Y.
    pub fn evaluate(&self, q: &[f64], v: &[f64], a: &[f64], g_m_s2: f64, state: &mut MotionState) {
        let n = self.links.len();
        state.g_m_s2 = g_m_s2;
        state.frames.resize(n + 1, Frame::default());
        state.points.resize_with(n, Vec::new);
        state.deflections.resize_with(n, Vec::new);
        let mut frame = Frame {
            acceleration_m_s2: [0.0, g_m_s2],
            ..Frame::default()
        };
        let mut previous_slope = [0.0; 3];
        for (k, link) in self.links.iter().enumerate() {
            frame.angle_rad += self.arm().pose(k) + self.theta(q, k) + previous_slope[0];
            frame.rate_rad_s += self.theta(v, k) + previous_slope[1];
            frame.acceleration_rad_s2 += self.theta(a, k) + previous_slope[2];
            state.frames[k] = frame;
            let (phi, dphi, ddphi) = (frame.angle_rad, frame.rate_rad_s, frame.acceleration_rad_s2);
            let (c, s) = (phi.cos(), phi.sin());
            let base = unrotate(c, s, frame.acceleration_m_s2);
            // ā = Aᵀ R̈ + φ̈ ẑ×ρ − φ̇² ρ + 2 φ̇ ẑ×ρ̇ + ρ̈ at a point (ρ, ρ̇, ρ̈).
            let accel = |rho: Vec2, rate: Vec2, acc: Vec2| {
                let (p, pr) = (perp(rho), perp(rate));
                [
                    base[0] + ddphi * p[0] - dphi * dphi * rho[0] + 2.0 * dphi * pr[0] + acc[0],
                    base[1] + ddphi * p[1] - dphi * dphi * rho[1] + 2.0 * dphi * pr[1] + acc[1],
                ]
            };
            let points = &mut state.points[k];
            points.resize(link.weights.len(), [Point::default(); 6]);
            state.deflections[k].resize(link.weights.len(), [0.0; 4]);
            let (mut s0, mut s1, mut s2) = (0.0, 0.0, 0.0);
            let fs = if self.foreshortening { 1.0 } else { 0.0 };
            let mut last = ([0.0; 4], [0.0; 4], [0.0; 4]);
            for (e, pts) in points.iter_mut().enumerate() {
                let ids = self.dofs().element_dofs(k, e);
                let at = |x: &[f64]| ids.map(|i| i.map_or(0.0, |i| x[i]));
                let (we, dwe, ddwe) = (at(q), at(v), at(a));
                state.deflections[k][e] = we;
                // w'², (w'²)˙/2 and (w'²)¨/2 at the Gauss points.
                let (mut p0, mut p1, mut p2, mut slope) = ([0.0; 6], [0.0; 6], [0.0; 6], [0.0; 6]);
                for j in 0..6 {
                    let n = &link.slopes[j];
                    let (w1, dw1, ddw1) = (dot4(n, &we), dot4(n, &dwe), dot4(n, &ddwe));
                    slope[j] = w1;
                    p0[j] = fs * w1 * w1;
                    p1[j] = fs * w1 * dw1;
                    p2[j] = fs * (dw1 * dw1 + w1 * ddw1);
                }
                let x0 = e as f64 * link.element_m;
                for (g, p) in pts.iter_mut().enumerate() {
                    let row = &link.partial[g];
                    let (mut a0, mut a1, mut a2) = (0.0, 0.0, 0.0);
                    for j in 0..6 {
                        a0 += row[j] * p0[j];
                        a1 += row[j] * p1[j];
                        a2 += row[j] * p2[j];
                    }
                    let (s, ds, dds) = (s0 + 0.5 * a0, s1 + a1, s2 + a2);
                    let n = &link.shapes[g];
                    let x = x0 + GAUSS6[g].0 * link.element_m;
                    p.rho = [x - s, dot4(n, &we)];
                    p.rho_rate = [-ds, dot4(n, &dwe)];
                    p.acceleration = accel(p.rho, p.rho_rate, [-dds, dot4(n, &ddwe)]);
                    p.slope = slope[g];
                }
                for j in 0..6 {
                    s0 += 0.5 * link.whole[j] * p0[j];
                    s1 += link.whole[j] * p1[j];
                    s2 += link.whole[j] * p2[j];
                }
                last = (we, dwe, ddwe);
            }
            let (we, dwe, ddwe) = last;
            let tip = [link.length_m - s0, we[2]];
            let tip_rate = [-s1, dwe[2]];
            let tip_acc = accel(tip, tip_rate, [-s2, ddwe[2]]);
            state.frames[k].tip = tip;
            state.frames[k].tip_rate = tip_rate;
            previous_slope = [we[3], dwe[3], ddwe[3]];
            let r = rotate(c, s, tip);
            let dr = rotate(
                c,
                s,
                [
                    dphi * perp(tip)[0] + tip_rate[0],
                    dphi * perp(tip)[1] + tip_rate[1],
                ],
            );
            frame.origin_m = [frame.origin_m[0] + r[0], frame.origin_m[1] + r[1]];
            frame.velocity_m_s = [frame.velocity_m_s[0] + dr[0], frame.velocity_m_s[1] + dr[1]];
            frame.acceleration_m_s2 = rotate(c, s, tip_acc);
        }
        // The last tip as a frame: its tangent turns with φ_N + w_N'(L).
        frame.angle_rad += previous_slope[0];
        frame.rate_rad_s += previous_slope[1];
        frame.acceleration_rad_s2 += previous_slope[2];
        state.frames[n] = frame;
    }

    /// The inertial forces of `state` (from [`Motion::evaluate`]) into `out`.
    pub fn inertia(&self, state: &MotionState, out: &mut Inertia) {
        let (arm, dofs) = (self.arm(), self.dofs());
        let n = self.links.len();
        out.forces.clear();
        out.forces.resize(dofs.len, 0.0);
        out.joint_torque_nm.resize(n, 0.0);
        let f = &mut out.forces;
        // Force (base frame) and moment about R_{k+1} that everything
        // beyond link k puts on its tip.
        let tip = &state.frames[n];
        let mut force = tip.acceleration_m_s2.map(|x| arm.payload.mass_kg * x);
        let mut moment = arm.payload.inertia_kg_m2 * tip.acceleration_rad_s2;
        for k in (0..n).rev() {
            let link = &self.links[k];
            let frame = &state.frames[k];
            let (c, s) = (frame.angle_rad.cos(), frame.angle_rad.sin());
            if k + 1 < n {
                let m = arm.joints[k].mass_kg;
                let acc = state.frames[k + 1].acceleration_m_s2;
                force = [force[0] + m * acc[0], force[1] + m * acc[1]];
            }
            let local = unrotate(c, s, force);
            f[dofs.tip_deflection(k)] += local[1];
            f[dofs.tip_slope(k)] += moment;
            // The link's own inertia, and the foreshortening's work: with
            // T_g = −W_g ā_x the axial inertia at Gauss point g and N the
            // tension beyond the element, δw'_j carries c_j = Σ_g I[g][j] T_g
            // + h w_j N (see `LinkData::partial`).
            let (mut resultant, mut own_moment) = ([0.0; 2], 0.0);
            let mut tension = -local[0];
            for e in (0..link.weights.len()).rev() {
                let pts = &state.points[k][e];
                let weights = &link.weights[e];
                let ids = dofs.element_dofs(k, e);
                let mut c = link.whole.map(|w| w * tension);
                for (g, (p, &w)) in pts.iter().zip(weights).enumerate() {
                    let axial = -w * p.acceleration[0];
                    for (cj, i) in c.iter_mut().zip(&link.partial[g]) {
                        *cj += i * axial;
                    }
                    tension += axial;
                    resultant[0] += w * p.acceleration[0];
                    resultant[1] += w * p.acceleration[1];
                    own_moment += w * cross(p.rho, p.acceleration);
                }
                // Per DOF i: Σ_g (w N_i)_g ā_y,g (+ c_g w'_g N'_i,g), summed over g in order.
                let mut element_force = [0.0; 4];
                for (g, p) in pts.iter().enumerate() {
                    let (wn, cs) = (&link.weighted_shapes[e][g], c[g] * p.slope);
                    for i in 0..4 {
                        element_force[i] += wn[i] * p.acceleration[1];
                        if self.foreshortening {
                            element_force[i] += cs * link.slopes[g][i];
                        }
                    }
                }
                for (id, force) in ids.iter().zip(element_force) {
                    if let Some(id) = id {
                        f[*id] += force;
                    }
                }
            }
            // Everything from link k outward, about R_k; the rotor of the
            // joint at link k's base (or the hub) turns with φ_k.
            let rotor = match k {
                0 => match arm.hub {
                    Hub::Free { inertia_kg_m2 } => inertia_kg_m2,
                    Hub::Clamped => 0.0,
                },
                _ => arm.joints[k - 1].inertia_kg_m2,
            };
            let arm_to_tip = rotate(c, s, frame.tip);
            moment += own_moment + cross(arm_to_tip, force) + rotor * frame.acceleration_rad_s2;
            let r = rotate(c, s, resultant);
            force = [force[0] + r[0], force[1] + r[1]];
            out.joint_torque_nm[k] = moment;
            if let Some(i) = dofs.theta[k] {
                f[i] += moment;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Drive, Link, LumpedBody};

    /// Two unequal tapered links with every lumped body, bent at the joint.
    fn arm(pose: [f64; 2]) -> Model {
        let mut l1 = Link::uniform(0.8, 3, 7.0e10, 2700.0, 0.012);
        l1.diameters_m = vec![0.014, 0.012, 0.011, 0.009];
        let l2 = Link::uniform(0.6, 2, 7.0e10, 2700.0, 0.008);
        Model::new(Arm {
            links: vec![l1, l2],
            hub: Hub::Free { inertia_kg_m2: 0.02 },
            joints: vec![LumpedBody {
                mass_kg: 0.3,
                inertia_kg_m2: 0.004,
            }],
            payload: LumpedBody {
                mass_kg: 0.2,
                inertia_kg_m2: 0.001,
            },
            drives: vec![Drive::Free, Drive::Free],
            pose_rad: pose.to_vec(),
        })
    }

    fn state_vectors(n: usize, scale: f64, seed: u64) -> Vec<f64> {
        // A fixed pseudo-random vector (xorshift), entries in ±scale.
        let mut x = seed;
        (0..n)
            .map(|_| {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                scale * ((x % 20001) as f64 / 10000.0 - 1.0)
            })
            .collect()
    }

    /// At rest with no deflection the nonlinear inertia is linear in q̈ with
    /// the linear model's M at that pose (column by column), and so is the
    /// tangent: the two models agree where they must (1e-12 of the largest
    /// entry: sums of a few hundred products).
    #[test]
    fn at_rest_inertia_is_the_linear_mass_matrix() {
        let model = arm([0.3, 1.1]);
        let motion = Motion::new(&model);
        let n = model.len();
        let zero = vec![0.0; n];
        let (mut state, mut out) = (MotionState::default(), Inertia::default());
        let scale = model.mass.norm_inf();
        motion.evaluate(&zero, &zero, &zero, 0.0, &mut state);
        let tangent = motion.tangent_mass(&state);
        for j in 0..n {
            let mut a = zero.clone();
            a[j] = 1.0;
            motion.evaluate(&zero, &zero, &a, 0.0, &mut state);
            motion.inertia(&state, &mut out);
            for i in 0..n {
                let m = model.mass.get(i, j);
                assert!(
                    (out.forces[i] - m).abs() < 1e-12 * scale,
                    "M[{i},{j}]: {} vs {m}",
                    out.forces[i]
                );
                assert!((tangent.get(i, j) - m).abs() < 1e-12 * scale);
            }
        }
    }

    /// The virtual-work forces are Lagrange's equations of the model's
    /// own T and V_g: Q = d/dt ∂T/∂q̇ − ∂T/∂q + ∂V_g/∂q, the right side by
    /// nested central differences of `energy_and_momentum` (step 1e-4:
    /// truncation 1e-8, roundoff 1e-16/1e-8 = 1e-8 relative), at a state
    /// with large rotations, rates and deflections, gravity on.
    #[test]
    fn virtual_work_is_lagrange_of_the_energies() {
        let model = arm([0.4, -0.9]);
        let motion = Motion::new(&model);
        let n = model.len();
        let mut q = state_vectors(n, 0.02, 7);
        q[0] = 0.7;
        q[model.dofs.theta[1].unwrap()] = 0.5;
        let v = state_vectors(n, 1.5, 11);
        let a = state_vectors(n, 20.0, 13);
        let g = 9.81;
        let (mut st, mut out) = (MotionState::default(), Inertia::default());
        motion.evaluate(&q, &v, &a, g, &mut st);
        motion.inertia(&st, &mut out);
        let energies = |q: &[f64], v: &[f64]| {
            let mut st = MotionState::default();
            motion.evaluate(q, v, &vec![0.0; n], g, &mut st);
            let (t, vg, _) = motion.energy_and_momentum(&st);
            (t, vg)
        };
        let h = 1e-4;
        let shifted = |x: &[f64], i: usize, d: f64| {
            let mut y = x.to_vec();
            y[i] += d;
            y
        };
        // p_i(q, v) = ∂T/∂q̇_i.
        let momentum = |q: &[f64], v: &[f64], i: usize| {
            (energies(q, &shifted(v, i, h)).0 - energies(q, &shifted(v, i, -h)).0) / (2.0 * h)
        };
        let step = |x: &[f64], d: &[f64], c: f64| x.iter().zip(d).map(|(x, d)| x + c * d).collect::<Vec<_>>();
        let scale = out.forces.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        for i in 0..n {
            let dp = (momentum(&step(&q, &v, h), &step(&v, &a, h), i)
                - momentum(&step(&q, &v, -h), &step(&v, &a, -h), i))
                / (2.0 * h);
            let (tp, vp) = energies(&shifted(&q, i, h), &v);
            let (tm, vm) = energies(&shifted(&q, i, -h), &v);
            let lagrange = dp - (tp - tm) / (2.0 * h) + (vp - vm) / (2.0 * h);
            assert!(
                (out.forces[i] - lagrange).abs() < 1e-6 * scale,
                "coordinate {i}: virtual work {} vs Lagrange {lagrange}",
                out.forces[i]
            );
        }
    }
}
