//! Results of a modal analysis: `modes.csv`, `mode_shapes.csv`, `modes.svg`.

use crate::analysis::ModalBasis;
use crate::model::{Model, deflection};

use super::plot::{Axis, Figure, Guide, Panel, Series};
use super::table::Table;

/// Points per element at which shapes are sampled (Hermite interpolation).
const SAMPLES_PER_ELEMENT: usize = 4;
/// Modes drawn in `modes.svg`.
const PLOTTED_MODES: usize = 4;

/// `mode, freq_hz, omega_rad_s`.
pub fn modes_table(modes: &ModalBasis, count: usize) -> String {
    let mut t = Table::new(&["mode", "freq_hz", "omega_rad_s"]);
    let omega = modes.omega_rad_s();
    for (i, w) in omega.iter().take(count).enumerate() {
        t.row(&[
            (i + 1).to_string(),
            (w / std::f64::consts::TAU).to_string(),
            w.to_string(),
        ]);
    }
    t.into_string()
}

/// One sample of a mode shape along the arm.
struct Sample {
    link: usize,
    x_m: f64,
    /// Arc length from the hub along the undeformed arm.
    s_m: f64,
    w_m: f64,
    y_m: f64,
}

fn samples(model: &Model, phi: &[f64]) -> Vec<Sample> {
    let mut out = Vec::new();
    let mut base = 0.0;
    for (k, link) in model.arm.links.iter().enumerate() {
        let n = SAMPLES_PER_ELEMENT * link.elements();
        for i in 0..=n {
            let x_m = link.length_m * i as f64 / n as f64;
            let d = deflection(model, phi, k, x_m);
            out.push(Sample {
                link: k + 1,
                x_m,
                s_m: base + x_m,
                w_m: d.w_m,
                y_m: d.y_m,
            });
        }
        base += link.length_m;
    }
    out
}

/// `mode, link, x_m, s_m, w_m, y_m`: M-normalized shapes of the `count`
/// lowest elastic modes, sampled along each link.
pub fn mode_shape_table(model: &Model, modes: &ModalBasis, count: usize) -> String {
    let mut t = Table::new(&["mode", "link", "x_m", "s_m", "w_m", "y_m"]);
    for i in 0..count.min(modes.omega_rad_s().len()) {
        let phi: Vec<f64> = modes.elastic_shape(i).iter().copied().collect();
        for p in samples(model, &phi) {
            t.row(&[
                (i + 1).to_string(),
                p.link.to_string(),
                p.x_m.to_string(),
                p.s_m.to_string(),
                p.w_m.to_string(),
                p.y_m.to_string(),
            ]);
        }
    }
    t.into_string()
}

/// The lowest mode shapes along the arm, each scaled to unit peak |y|;
/// the joints are marked, and the flexural deflection, which restarts at
/// zero in each link's frame, is drawn link by link.
pub fn modes_figure(title: &str, model: &Model, modes: &ModalBasis) -> Figure {
    let freqs = modes.frequencies_hz();
    let mut lateral = Vec::new();
    let mut flexural = Vec::new();
    for (i, f) in freqs.iter().take(PLOTTED_MODES).enumerate() {
        let phi: Vec<f64> = modes.elastic_shape(i).iter().copied().collect();
        let pts = samples(model, &phi);
        let peak = pts.iter().fold(0.0f64, |m, p| m.max(p.y_m.abs())).max(1e-300);
        let sign = if pts.last().map_or(1.0, |p| p.y_m) < 0.0 {
            -1.0
        } else {
            1.0
        };
        let label = format!("mode {} ({f:.3} Hz)", i + 1);
        lateral.push(Series::line(
            label.clone(),
            pts.iter().map(|p| (p.s_m, sign * p.y_m / peak)).collect(),
        ));
        let mut w = Vec::with_capacity(pts.len() + model.arm.links.len());
        for (j, p) in pts.iter().enumerate() {
            if j > 0 && pts[j - 1].link != p.link {
                w.push((f64::NAN, f64::NAN));
            }
            w.push((p.s_m, sign * p.w_m / peak));
        }
        flexural.push(Series::line(label, w));
    }
    let joints: Vec<Guide> = model
        .arm
        .links
        .iter()
        .scan(0.0, |s, l| {
            *s += l.length_m;
            Some(*s)
        })
        .enumerate()
        .take(model.arm.links.len().saturating_sub(1))
        .map(|(k, s)| Guide {
            vertical: true,
            value: s,
            label: format!("joint {}", k + 1),
        })
        .collect();
    let s = || Axis::new("arc length from hub s", "m");
    Figure {
        title: format!("{title}: lowest mode shapes"),
        columns: 2,
        panels: vec![
            Panel {
                title: "absolute lateral displacement y".into(),
                x: s(),
                y: Axis::new("y / max|y|", "-"),
                series: lateral,
                guides: joints.clone(),
            },
            Panel {
                title: "flexural deflection w (moving frames)".into(),
                x: s(),
                y: Axis::new("w / max|y|", "-"),
                series: flexural,
                guides: joints,
            },
        ],
    }
}
