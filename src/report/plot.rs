//! Line plots as self-contained SVG: panels in a grid, each with axes,
//! "nice" ticks, axis labels with units, one polyline per series and a
//! legend. No fonts are loaded (text is left to the viewer), so the output
//! is byte-for-byte reproducible and needs no system library.

use std::fmt::Write;

/// One curve.
#[derive(Debug, Clone)]
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
}

/// One set of axes.
#[derive(Debug, Clone)]
pub struct Panel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
}

/// Panels laid out in `columns` columns.
#[derive(Debug, Clone)]
pub struct Figure {
    pub title: String,
    pub columns: usize,
    pub panels: Vec<Panel>,
}

const PANEL_W: f64 = 520.0;
const PANEL_H: f64 = 340.0;
const MARGIN_L: f64 = 78.0;
const MARGIN_R: f64 = 18.0;
const MARGIN_T: f64 = 34.0;
const MARGIN_B: f64 = 52.0;
const TITLE_H: f64 = 36.0;
const COLORS: [&str; 8] = [
    "#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf",
];
/// Most vertices drawn per series; longer series are decimated keeping
/// each bucket's extremes, so peaks survive.
const MAX_VERTICES: usize = 1500;

impl Figure {
    pub fn to_svg(&self) -> String {
        let columns = self.columns.max(1);
        let rows = self.panels.len().div_ceil(columns);
        let width = PANEL_W * columns as f64;
        let height = TITLE_H + PANEL_H * rows as f64;
        let mut s = String::new();
        let _ = writeln!(
            s,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" viewBox="0 0 {width} {height}" font-family="sans-serif">"#
        );
        let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
        let _ = writeln!(
            s,
            r#"<text x="{}" y="24" font-size="17" text-anchor="middle">{}</text>"#,
            width / 2.0,
            escape(&self.title)
        );
        for (i, panel) in self.panels.iter().enumerate() {
            let x0 = PANEL_W * (i % columns) as f64;
            let y0 = TITLE_H + PANEL_H * (i / columns) as f64;
            panel.draw(&mut s, x0, y0);
        }
        s.push_str("</svg>\n");
        s
    }
}

impl Panel {
    fn draw(&self, s: &mut String, x0: f64, y0: f64) {
        let (left, top) = (x0 + MARGIN_L, y0 + MARGIN_T);
        let (w, h) = (PANEL_W - MARGIN_L - MARGIN_R, PANEL_H - MARGIN_T - MARGIN_B);
        let finite = self
            .series
            .iter()
            .flat_map(|c| &c.points)
            .filter(|p| p.0.is_finite() && p.1.is_finite());
        let (mut xr, mut yr) = (
            (f64::INFINITY, f64::NEG_INFINITY),
            (f64::INFINITY, f64::NEG_INFINITY),
        );
        for &(x, y) in finite {
            xr = (xr.0.min(x), xr.1.max(x));
            yr = (yr.0.min(y), yr.1.max(y));
        }
        let (xt, yt) = (ticks(xr), ticks(yr));
        let (xa, xb) = (xt[0], *xt.last().unwrap());
        let (ya, yb) = (yt[0], *yt.last().unwrap());
        let px = |x: f64| left + (x - xa) / (xb - xa) * w;
        let py = |y: f64| top + h - (y - ya) / (yb - ya) * h;
        let _ = writeln!(
            s,
            r#"<text x="{}" y="{}" font-size="14" text-anchor="middle">{}</text>"#,
            left + w / 2.0,
            y0 + 22.0,
            escape(&self.title)
        );
        for &t in &xt {
            let _ = writeln!(
                s,
                r##"<line x1="{0:.2}" y1="{1:.2}" x2="{0:.2}" y2="{2:.2}" stroke="#e0e0e0"/><text x="{0:.2}" y="{3:.2}" font-size="11" text-anchor="middle">{4}</text>"##,
                px(t),
                top,
                top + h,
                top + h + 15.0,
                label(t, &xt)
            );
        }
        for &t in &yt {
            let _ = writeln!(
                s,
                r##"<line x1="{0:.2}" y1="{1:.2}" x2="{2:.2}" y2="{1:.2}" stroke="#e0e0e0"/><text x="{3:.2}" y="{4:.2}" font-size="11" text-anchor="end">{5}</text>"##,
                left,
                py(t),
                left + w,
                left - 5.0,
                py(t) + 4.0,
                label(t, &yt)
            );
        }
        let _ = writeln!(
            s,
            r#"<rect x="{left:.2}" y="{top:.2}" width="{w:.2}" height="{h:.2}" fill="none" stroke="black"/>"#
        );
        let _ = writeln!(
            s,
            r#"<text x="{:.2}" y="{:.2}" font-size="12" text-anchor="middle">{}</text>"#,
            left + w / 2.0,
            top + h + 36.0,
            escape(&self.x_label)
        );
        let (lx, ly) = (x0 + 16.0, top + h / 2.0);
        let _ = writeln!(
            s,
            r#"<text x="{lx:.2}" y="{ly:.2}" font-size="12" text-anchor="middle" transform="rotate(-90 {lx:.2} {ly:.2})">{}</text>"#,
            escape(&self.y_label)
        );
        for (i, c) in self.series.iter().enumerate() {
            let mut path = String::new();
            for &(x, y) in &decimate(&c.points) {
                if x.is_finite() && y.is_finite() {
                    let _ = write!(path, "{:.2},{:.2} ", px(x), py(y));
                }
            }
            let _ = writeln!(
                s,
                r#"<polyline fill="none" stroke="{}" stroke-width="1.5" points="{}"/>"#,
                COLORS[i % COLORS.len()],
                path.trim_end()
            );
        }
        self.legend(s, left + w - 154.0, top + 4.0);
    }

    /// A boxed legend over the curves, top right; none for one unlabelled curve.
    fn legend(&self, s: &mut String, x: f64, y: f64) {
        if self.series.len() < 2 && self.series.iter().all(|c| c.label.is_empty()) {
            return;
        }
        let _ = writeln!(
            s,
            r##"<rect x="{x:.2}" y="{y:.2}" width="146" height="{:.2}" fill="white" fill-opacity="0.85" stroke="#bbbbbb"/>"##,
            15.0 * self.series.len() as f64 + 6.0
        );
        for (i, c) in self.series.iter().enumerate() {
            let ly = y + 10.0 + 15.0 * i as f64;
            let _ = writeln!(
                s,
                r#"<line x1="{:.2}" y1="{ly:.2}" x2="{:.2}" y2="{ly:.2}" stroke="{}" stroke-width="2"/><text x="{:.2}" y="{:.2}" font-size="11">{}</text>"#,
                x + 4.0,
                x + 26.0,
                COLORS[i % COLORS.len()],
                x + 32.0,
                ly + 4.0,
                escape(&c.label)
            );
        }
    }
}

/// Round tick positions covering `range` (at least two).
fn ticks((lo, hi): (f64, f64)) -> Vec<f64> {
    let (lo, hi) = if !lo.is_finite() || !hi.is_finite() {
        (0.0, 1.0)
    } else if hi - lo <= 1e-12 * lo.abs().max(hi.abs()).max(1e-300) {
        let pad = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        (lo - pad, hi + pad)
    } else {
        (lo, hi)
    };
    let raw = (hi - lo) / 5.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|&st| st >= raw)
        .unwrap_or(10.0 * mag);
    let first = (lo / step).floor();
    let last = (hi / step).ceil();
    (0..=((last - first) as usize))
        .map(|i| (first + i as f64) * step)
        .collect()
}

fn label(t: f64, all: &[f64]) -> String {
    let step = (all[1] - all[0]).abs();
    let big = all.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if t.abs() < step * 1e-9 {
        "0".to_string()
    } else if big >= 1e4 || step < 1e-3 {
        format!("{t:.2e}")
    } else {
        let decimals = (-step.log10().floor()).max(0.0) as usize + 1;
        format!("{:.*}", decimals.min(6), t)
    }
}

/// At most [`MAX_VERTICES`] points: per bucket the first, min and max.
fn decimate(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    if points.len() <= MAX_VERTICES {
        return points.to_vec();
    }
    let per = points.len().div_ceil(MAX_VERTICES / 3);
    let mut out = Vec::with_capacity(MAX_VERTICES + 2);
    for chunk in points.chunks(per) {
        let lo = chunk
            .iter()
            .copied()
            .fold(chunk[0], |a, b| if b.1 < a.1 { b } else { a });
        let hi = chunk
            .iter()
            .copied()
            .fold(chunk[0], |a, b| if b.1 > a.1 { b } else { a });
        let mut three = [chunk[0], lo, hi];
        three.sort_by(|a, b| a.0.total_cmp(&b.0));
        out.extend(three);
    }
    out.push(*points.last().unwrap());
    out
}

fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_cover_the_range() {
        let t = ticks((-0.013, 0.047));
        assert!(t[0] <= -0.013 && *t.last().unwrap() >= 0.047);
        assert!(t.len() >= 3 && t.len() <= 12);
        let step = t[1] - t[0];
        // A span of 0.06 in about five steps: 0.012 rounds up to 0.02.
        assert!((step - 0.02).abs() < 1e-15, "step {step}");
    }

    #[test]
    fn constant_and_empty_series_still_get_a_range() {
        assert!(ticks((2.0, 2.0)).len() >= 2);
        assert!(ticks((f64::INFINITY, f64::NEG_INFINITY)).len() >= 2);
    }

    #[test]
    fn decimation_keeps_the_extremes() {
        let pts: Vec<(f64, f64)> = (0..100_000)
            .map(|i| (i as f64, ((i * 7919) % 1000) as f64))
            .collect();
        let d = decimate(&pts);
        assert!(d.len() <= MAX_VERTICES + 2);
        let max = d.iter().fold(f64::MIN, |m, p| m.max(p.1));
        assert!((max - 999.0).abs() < 1e-12);
    }
}
