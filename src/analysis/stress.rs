//! Each link's largest outer-fibre bending stress over a run, tracked step
//! by step at the points of [`crate::model::stress_rows`].
//!
//! In modal coordinates every stress is a dense row D_p over η: tens of
//! points times all the modes per step, as much work as the integration
//! itself, while only the largest |σ| per link is kept. So each link keeps
//! a snapshot: its stresses σ_p(η_s) at some earlier step. Since
//! |σ_p(η)| ≤ |σ_p(η_s)| + Σ_j b_j |η_j − η_s,j|, with b_j the link's largest
//! |D_pj|, only the points whose snapshot stress plus that drift could beat
//! the link's peak so far are evaluated, one row each (the snapshot keeps
//! its points by descending stress, so they are the first few, and the
//! rest are not looked at); when they are many,
//! the whole link is, and the snapshot moves to this step. The bound is
//! widened by the rounding error of every sum involved, so no point that
//! could be the peak is skipped: the peaks are those of evaluating every
//! point at every step (to the rounding of one row's sum, whose order
//! differs between a single row and the whole link).

use std::ops::Range;

use super::modal::ModalBasis;
use super::rows::Rows;
use crate::model::{Model, stress_rows};

/// The share of a link's points past which the whole link is evaluated
/// (and the snapshot renewed) rather than point by point; on `paper_sine`
/// (40 points per link) 5 % ran faster than 10 % or 25 %.
const REFRESH_SHARE: f64 = 0.05;

/// The largest |σ| of one link so far.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StressMax {
    /// The signed stress, Pa.
    pub stress_pa: f64,
    pub time_s: f64,
    /// Its point, an index into [`crate::model::stress_rows`].
    pub point: usize,
}

/// One link's stress rows and, for dense rows, what bounds them.
struct LinkStresses {
    /// By columns: the whole link in one vectorized product.
    rows: Rows,
    /// Its points among all the points.
    points: Range<usize>,
    /// Dense rows only.
    bounded: Option<Bounded>,
}

/// What lets a link with dense rows skip points.
struct Bounded {
    /// b_j = max_p |D_pj|.
    bound: Vec<f64>,
    /// The rows by rows, for single points.
    singles: Rows,
    /// The last whole-link evaluation (none before the first).
    snapshot: Option<Snapshot>,
}

/// The coordinates of a step and the link's stresses there.
struct Snapshot {
    x: Vec<f64>,
    /// Σ_j b_j |x_j|.
    size: f64,
    stress_pa: Vec<f64>,
    /// The points (indices into `stress_pa`) by descending |σ_p|.
    order: Vec<usize>,
}

/// The running per-link stress maxima of a run.
pub struct PeakStress {
    links: Vec<LinkStresses>,
    /// γ: the relative rounding error of a sum of products over the
    /// coordinates (and, with room to spare, of the bound's few operations).
    rounding: f64,
    values: Vec<f64>,
    peaks: Vec<Option<StressMax>>,
}

impl PeakStress {
    /// Rows over the coordinates of `basis` (modal), or over q when `None`
    /// (then every point is evaluated at every step: the rows are sparse).
    pub fn new(model: &Model, basis: Option<&ModalBasis>) -> Self {
        let (points, mut rows) = stress_rows(model);
        let mut links = Vec::new();
        let mut start = 0;
        for k in 0..model.arm.links.len() {
            let end = start + points[start..].iter().take_while(|p| p.link == k).count();
            let link_rows: Vec<_> = rows.drain(..end - start).collect();
            let whole = Rows::many(link_rows.clone(), basis);
            let bounded = whole.column_bound().map(|bound| Bounded {
                bound,
                singles: Rows::new(link_rows, basis),
                snapshot: None,
            });
            links.push(LinkStresses {
                rows: whole,
                points: start..end,
                bounded,
            });
            start = end;
        }
        let terms = basis.map_or(4, |b| b.eigenvalues.len()) as f64;
        Self {
            // γ_n = n ε / (1 − n ε) ≤ 2 n ε, doubled again for the bound's own sums.
            rounding: 4.0 * (terms + 1.0) * f64::EPSILON,
            values: vec![0.0; points.len()],
            peaks: vec![None; links.len()],
            links,
        }
    }

    /// Takes the stresses of coordinates `x` at `time_s` into the maxima.
    pub fn update(&mut self, x: &[f64], time_s: f64) {
        let g = self.rounding;
        for (link, peak) in self.links.iter_mut().zip(&mut self.peaks) {
            let bounded = (&link.bounded, *peak);
            let (
                Some(Bounded {
                    bound,
                    singles,
                    snapshot: Some(snap),
                }),
                Some(p),
            ) = bounded
            else {
                evaluate_all(link, x, time_s, peak, &mut self.values);
                continue;
            };
            let drift = drift(bound, x, &snap.x);
            // |fl σ_p(x)| ≤ |fl σ_p(x_s)| + margin, all roundings included;
            // the rounding of σ_p(x) scales with Σ_j b_j |x_j|, which is at
            // most the snapshot's size plus the drift.
            let margin = (1.0 + g) * (drift + g * (2.0 * snap.size + drift));
            let beats = |sigma_s: f64, peak: f64| (sigma_s.abs() + margin) * (1.0 + g) > peak;
            // The points by descending snapshot stress: those that could
            // beat the peak come first, and the first that cannot ends them.
            let could = |r: &&usize| beats(snap.stress_pa[**r], p.stress_pa.abs());
            let candidates = snap.order.iter().take_while(could).count();
            if candidates == 0 {
                continue;
            }
            if candidates as f64 > REFRESH_SHARE * link.points.len() as f64 {
                evaluate_all(link, x, time_s, peak, &mut self.values);
                continue;
            }
            for &r in &snap.order[..candidates] {
                let current = peak.map_or(0.0, |p| p.stress_pa.abs());
                // The peak only grows, so no later point beats it either.
                if !beats(snap.stress_pa[r], current) {
                    break;
                }
                raise(peak, singles.apply_one(r, x), time_s, link.points.start + r);
            }
        }
    }

    /// Per link, the largest |σ| so far (`None` before the first update).
    pub fn peaks(&self) -> &[Option<StressMax>] {
        &self.peaks
    }
}

/// Evaluates every point of `link` at `x` into `peak`, and for dense rows
/// makes `x` the link's snapshot.
fn evaluate_all(
    link: &mut LinkStresses,
    x: &[f64],
    time_s: f64,
    peak: &mut Option<StressMax>,
    values: &mut [f64],
) {
    let values = &mut values[..link.points.len()];
    link.rows.apply(x, values);
    for (point, &sigma) in link.points.clone().zip(values.iter()) {
        raise(peak, sigma, time_s, point);
    }
    if let Some(b) = &mut link.bounded {
        let snap = b.snapshot.get_or_insert_with(|| Snapshot {
            x: Vec::new(),
            size: 0.0,
            stress_pa: Vec::new(),
            order: Vec::new(),
        });
        snap.x.clear();
        snap.x.extend_from_slice(x);
        snap.size = b.bound.iter().zip(x).map(|(b, v)| b * v.abs()).sum();
        snap.stress_pa.clear();
        snap.stress_pa.extend_from_slice(values);
        snap.order.clear();
        snap.order.extend(0..values.len());
        snap.order
            .sort_by(|&a, &b| values[b].abs().total_cmp(&values[a].abs()));
    }
}

/// Σ_j b_j |x_j − s_j|, in four lanes so that the sum vectorizes (any
/// order of summation has the same error bound).
fn drift(b: &[f64], x: &[f64], s: &[f64]) -> f64 {
    const LANES: usize = 4;
    let mut drift = [0.0; LANES];
    let n = b.len();
    let ((b4, b_tail), (x4, x_tail), (s4, s_tail)) = (
        b.as_chunks::<LANES>(),
        x[..n].as_chunks::<LANES>(),
        s[..n].as_chunks::<LANES>(),
    );
    for ((b, x), s) in b4.iter().zip(x4).zip(s4) {
        for i in 0..LANES {
            drift[i] += b[i] * (x[i] - s[i]).abs();
        }
    }
    for ((b, x), s) in b_tail.iter().zip(x_tail).zip(s_tail) {
        drift[0] += b * (x - s).abs();
    }
    drift.iter().sum()
}

/// Makes σ at `point` the peak when it is larger in magnitude; of equal
/// ones the earliest is kept, and within a step the first point, whatever
/// the order the points are evaluated in.
fn raise(peak: &mut Option<StressMax>, sigma: f64, time_s: f64, point: usize) {
    let tie_before = |p: &StressMax| {
        sigma.abs().to_bits() == p.stress_pa.abs().to_bits()
            && time_s.to_bits() == p.time_s.to_bits()
            && point < p.point
    };
    if peak.is_none_or(|p| sigma.abs() > p.stress_pa.abs() || tie_before(&p)) {
        *peak = Some(StressMax {
            stress_pa: sigma,
            time_s,
            point,
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Of equal magnitudes the earliest step wins, and within one step the
    /// lowest point whatever order the points come in.
    #[test]
    fn ties_keep_the_earliest_step_and_the_first_point() {
        let mut peak = None;
        raise(&mut peak, 2.0, 0.1, 7);
        raise(&mut peak, -2.0, 0.1, 3);
        raise(&mut peak, 2.0, 0.1, 5);
        assert_eq!(peak.map(|p| (p.stress_pa, p.point)), Some((-2.0, 3)));
        raise(&mut peak, 2.0, 0.2, 1);
        assert_eq!(peak.map(|p| (p.time_s, p.point)), Some((0.1, 3)));
        raise(&mut peak, 2.5, 0.2, 9);
        assert_eq!(peak.map(|p| (p.stress_pa, p.point)), Some((2.5, 9)));
    }
}
