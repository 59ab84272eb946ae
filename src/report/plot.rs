//! Line plots as self-contained SVG: panels in a grid, each with axes,
//! round ticks in scaled units (µm, not 4.00e-5 m), axis labels, one curve
//! per series and a legend beside the plot area, never over the data. No
//! fonts are loaded (text is left to the viewer), so the output is
//! byte-for-byte reproducible and needs no system library.
//!
//! A series is a polyline (a non-finite point breaks it, so curves of
//! separate links are not joined), optionally with point markers, or a
//! min/max band per time bucket drawn with transparency, so that a dense
//! oscillation stays a readable envelope and overlaid bands stay visible.
//! Any input is drawn: non-finite values are skipped, empty or constant
//! data get a unit range.

use std::fmt::Write;

use super::axis::{Scale, ticks};

/// How a series is drawn.
#[derive(Debug, Clone, PartialEq)]
pub enum Curve {
    /// Points joined in order; a non-finite point breaks the line.
    Line(Vec<(f64, f64)>),
    /// Points joined, each marked by a dot.
    Points(Vec<(f64, f64)>),
    /// (x, lower, upper) per bucket: the envelope of a dense signal.
    Band(Vec<(f64, f64, f64)>),
}

/// One labelled curve.
#[derive(Debug, Clone)]
pub struct Series {
    pub label: String,
    pub curve: Curve,
}

impl Series {
    pub fn line(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            curve: Curve::Line(points),
        }
    }
}

/// A reference line across the plot: a joint position, a bound.
#[derive(Debug, Clone)]
pub struct Guide {
    /// Vertical (at an x value) or horizontal (at a y value).
    pub vertical: bool,
    pub value: f64,
    pub label: String,
}

/// A quantity on an axis: its name and SI unit (`"m"`, `"rad"`, `"Hz"`,
/// `"-"` for none); ticks are scaled by an SI prefix chosen from the data.
#[derive(Debug, Clone)]
pub struct Axis {
    pub name: String,
    pub unit: String,
}

impl Axis {
    pub fn new(name: impl Into<String>, unit: impl Into<String>) -> Self {
        Self {
            name: name.into(),
            unit: unit.into(),
        }
    }
}

/// One set of axes.
#[derive(Debug, Clone)]
pub struct Panel {
    pub title: String,
    pub x: Axis,
    pub y: Axis,
    pub series: Vec<Series>,
    pub guides: Vec<Guide>,
}

/// Panels laid out in `columns` columns.
#[derive(Debug, Clone)]
pub struct Figure {
    pub title: String,
    pub columns: usize,
    pub panels: Vec<Panel>,
}

const PLOT_W: f64 = 424.0;
const PLOT_H: f64 = 254.0;
const MARGIN_L: f64 = 78.0;
const MARGIN_R: f64 = 18.0;
const MARGIN_T: f64 = 34.0;
const MARGIN_B: f64 = 52.0;
const TITLE_H: f64 = 36.0;
/// Width of one character of 11-pixel text, generously (sans-serif
/// averages ~0.55 em): used to size legends and check that text fits.
pub const CHAR_W_11PX: f64 = 6.6;
const COLORS: [&str; 8] = [
    "#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf",
];
/// Most vertices drawn per line; longer lines are decimated keeping each
/// bucket's extremes, so peaks survive.
const MAX_VERTICES: usize = 1500;

impl Figure {
    /// Width of the legend column: the longest label, or none.
    fn legend_w(&self) -> f64 {
        let longest = self
            .panels
            .iter()
            .filter(|p| p.has_legend())
            .flat_map(|p| p.series.iter().map(|s| s.label.chars().count()))
            .max();
        longest.map_or(0.0, |n| 44.0 + CHAR_W_11PX * n as f64)
    }

    pub fn to_svg(&self) -> String {
        let columns = self.columns.max(1);
        let rows = self.panels.len().div_ceil(columns).max(1);
        let legend_w = self.legend_w();
        let panel_w = MARGIN_L + PLOT_W + MARGIN_R + legend_w;
        let panel_h = MARGIN_T + PLOT_H + MARGIN_B;
        let title_w = 40.0 + 17.0 * 0.6 * self.title.chars().count() as f64;
        let width = (panel_w * columns as f64).max(title_w).ceil();
        let height = TITLE_H + panel_h * rows as f64;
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
            let x0 = panel_w * (i % columns) as f64;
            let y0 = TITLE_H + panel_h * (i / columns) as f64;
            panel.draw(&mut s, x0, y0);
        }
        s.push_str("</svg>\n");
        s
    }
}

/// The finite range of some values, or (∞, −∞) for none.
fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        })
}

impl Panel {
    fn has_legend(&self) -> bool {
        self.series.len() > 1 || self.series.iter().any(|c| !c.label.is_empty())
    }

    fn xs(&self) -> impl Iterator<Item = f64> + '_ {
        let curves = self
            .series
            .iter()
            .flat_map(|c| -> Box<dyn Iterator<Item = f64> + '_> {
                match &c.curve {
                    Curve::Line(p) | Curve::Points(p) => Box::new(p.iter().map(|q| q.0)),
                    Curve::Band(b) => Box::new(b.iter().map(|q| q.0)),
                }
            });
        let guides = self.guides.iter().filter(|g| g.vertical).map(|g| g.value);
        curves.chain(guides)
    }

    fn ys(&self) -> impl Iterator<Item = f64> + '_ {
        let curves = self
            .series
            .iter()
            .flat_map(|c| -> Box<dyn Iterator<Item = f64> + '_> {
                match &c.curve {
                    Curve::Line(p) | Curve::Points(p) => Box::new(p.iter().map(|q| q.1)),
                    Curve::Band(b) => Box::new(b.iter().flat_map(|q| [q.1, q.2])),
                }
            });
        let guides = self.guides.iter().filter(|g| !g.vertical).map(|g| g.value);
        curves.chain(guides)
    }

    fn draw(&self, s: &mut String, x0: f64, y0: f64) {
        let (left, top) = (x0 + MARGIN_L, y0 + MARGIN_T);
        let (w, h) = (PLOT_W, PLOT_H);
        let (xt, yt) = (ticks(range(self.xs())), ticks(range(self.ys())));
        let (xa, xb) = (xt[0], xt[xt.len() - 1]);
        let (ya, yb) = (yt[0], yt[yt.len() - 1]);
        // Halves first: spans near f64::MAX stay finite.
        let px = |x: f64| left + (0.5 * x - 0.5 * xa) / (0.5 * xb - 0.5 * xa) * w;
        let py = |y: f64| top + h - (0.5 * y - 0.5 * ya) / (0.5 * yb - 0.5 * ya) * h;
        let (xs, ys) = (Scale::of(&xt, &self.x.unit), Scale::of(&yt, &self.y.unit));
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
                xs.label(t)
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
                ys.label(t)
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
            escape(&xs.axis_label(&self.x))
        );
        let (lx, ly) = (x0 + 16.0, top + h / 2.0);
        let _ = writeln!(
            s,
            r#"<text x="{lx:.2}" y="{ly:.2}" font-size="12" text-anchor="middle" transform="rotate(-90 {lx:.2} {ly:.2})">{}</text>"#,
            escape(&ys.axis_label(&self.y))
        );
        for g in &self.guides {
            if !g.value.is_finite() {
                continue;
            }
            let (x1, y1, x2, y2, tx, ty, anchor) = if g.vertical {
                let x = px(g.value);
                (x, top, x, top + h, x + 3.0, top + 12.0, "start")
            } else {
                let y = py(g.value);
                (left, y, left + w, y, left + w - 4.0, y - 4.0, "end")
            };
            let _ = writeln!(
                s,
                r##"<line x1="{x1:.2}" y1="{y1:.2}" x2="{x2:.2}" y2="{y2:.2}" stroke="#777777" stroke-dasharray="5 4"/><text x="{tx:.2}" y="{ty:.2}" font-size="10" fill="#555555" text-anchor="{anchor}">{}</text>"##,
                escape(&g.label)
            );
        }
        for (i, c) in self.series.iter().enumerate() {
            let color = COLORS[i % COLORS.len()];
            match &c.curve {
                Curve::Line(points) | Curve::Points(points) => {
                    let d = path(&decimate(points), &px, &py);
                    if !d.is_empty() {
                        let _ = writeln!(
                            s,
                            r#"<path fill="none" stroke="{color}" stroke-width="1.5" d="{d}"/>"#
                        );
                    }
                    if matches!(c.curve, Curve::Points(_)) {
                        for &(x, y) in points.iter().filter(|p| p.0.is_finite() && p.1.is_finite()) {
                            let _ = writeln!(
                                s,
                                r#"<circle cx="{:.2}" cy="{:.2}" r="3" fill="{color}"/>"#,
                                px(x),
                                py(y)
                            );
                        }
                    }
                }
                Curve::Band(band) => {
                    let d = band_path(band, &px, &py);
                    if !d.is_empty() {
                        let _ = writeln!(
                            s,
                            r#"<path fill="{color}" fill-opacity="0.35" stroke="{color}" stroke-width="0.8" stroke-opacity="0.9" d="{d}"/>"#
                        );
                    }
                }
            }
        }
        if self.has_legend() {
            self.legend(s, left + w + 12.0, top);
        }
    }

    /// The legend in the column right of the plot area.
    fn legend(&self, s: &mut String, x: f64, y: f64) {
        for (i, c) in self.series.iter().enumerate() {
            let ly = y + 10.0 + 15.0 * i as f64;
            let _ = writeln!(
                s,
                r#"<line x1="{:.2}" y1="{ly:.2}" x2="{:.2}" y2="{ly:.2}" stroke="{}" stroke-width="3"/><text x="{:.2}" y="{:.2}" font-size="11">{}</text>"#,
                x,
                x + 22.0,
                COLORS[i % COLORS.len()],
                x + 28.0,
                ly + 4.0,
                escape(&c.label)
            );
        }
    }
}

/// Writes a pixel coordinate with two decimals, as `{:.2}` writes it, from
/// integer arithmetic (path data holds thousands of them), piece by piece:
/// into a `String` this skips the formatting machinery, which cost ~700
/// instructions per number.
fn write_px(w: &mut impl std::fmt::Write, v: f64) -> std::fmt::Result {
    /// Beyond this, hundredths no longer fit an i64 exactly.
    const EXACT: f64 = 1e15;
    let hundredths = (v * 100.0).round();
    if hundredths.is_nan() || hundredths.abs() >= EXACT {
        return write!(w, "{v:.2}");
    }
    let h = hundredths as i64;
    if h < 0 {
        w.write_char('-')?;
    }
    let h = h.unsigned_abs();
    w.write_str(itoa::Buffer::new().format(h / 100))?;
    let cents = (h % 100) as u8;
    w.write_char('.')?;
    w.write_char(char::from(b'0' + cents / 10))?;
    w.write_char(char::from(b'0' + cents % 10))
}

/// Appends the path command `command` to the point (x, y) and a space.
fn push_point(d: &mut String, command: &str, x: f64, y: f64) {
    d.push_str(command);
    let _ = write_px(d, x);
    d.push(',');
    let _ = write_px(d, y);
    d.push(' ');
}

/// SVG path data of a polyline; non-finite points start a new piece.
fn path(points: &[(f64, f64)], px: &dyn Fn(f64) -> f64, py: &dyn Fn(f64) -> f64) -> String {
    let mut d = String::new();
    let mut pen_down = false;
    for &(x, y) in points {
        if x.is_finite() && y.is_finite() {
            push_point(&mut d, if pen_down { "L" } else { "M" }, px(x), py(y));
            pen_down = true;
        } else {
            pen_down = false;
        }
    }
    d.trim_end().to_string()
}

/// A closed outline: the upper edge forward, the lower edge back; each run
/// of finite buckets is its own piece.
fn band_path(band: &[(f64, f64, f64)], px: &dyn Fn(f64) -> f64, py: &dyn Fn(f64) -> f64) -> String {
    let mut d = String::new();
    for piece in band
        .split(|b| !(b.0.is_finite() && b.1.is_finite() && b.2.is_finite()))
        .filter(|p| !p.is_empty())
    {
        for (i, &(x, _, hi)) in piece.iter().enumerate() {
            push_point(&mut d, if i == 0 { "M" } else { "L" }, px(x), py(hi));
        }
        for &(x, lo, _) in piece.iter().rev() {
            push_point(&mut d, "L", px(x), py(lo));
        }
        d.push_str("Z ");
    }
    d.trim_end().to_string()
}

/// At most [`MAX_VERTICES`] points: per bucket the first, min and max
/// (breaks, non-finite points, are kept as they are).
fn decimate(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    if points.len() <= MAX_VERTICES {
        return points.to_vec();
    }
    let per = points.len().div_ceil(MAX_VERTICES / 3);
    let mut out = Vec::with_capacity(MAX_VERTICES + 2);
    for chunk in points.chunks(per) {
        let finite: Vec<(f64, f64)> = chunk
            .iter()
            .copied()
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .collect();
        if finite.len() < chunk.len() || finite.is_empty() {
            out.extend_from_slice(chunk);
            continue;
        }
        let lo = finite
            .iter()
            .copied()
            .fold(finite[0], |a, b| if b.1 < a.1 { b } else { a });
        let hi = finite
            .iter()
            .copied()
            .fold(finite[0], |a, b| if b.1 > a.1 { b } else { a });
        let mut three = [finite[0], lo, hi];
        three.sort_by(|a, b| a.0.total_cmp(&b.0));
        out.extend(three);
    }
    out.extend(points.last().copied());
    out
}

fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn px(v: f64) -> String {
        let mut s = String::new();
        write_px(&mut s, v).unwrap();
        s
    }

    /// `write_px` writes what `{:.2}` writes, away from exact ties (where the
    /// two roundings may pick different neighbours, 0.01 px apart).
    #[test]
    fn pixel_coordinates_match_the_standard_formatting() {
        let mut x = 0.123_456_789_f64;
        for i in 0..20_000 {
            // A deterministic spread over magnitudes 1e-3 … 1e7, both signs.
            x = (x * 7919.0 + 0.618_033_988_7).fract();
            let v = (x - 0.5) * 10f64.powi(i % 11 - 3);
            let scaled = (v * 100.0).abs();
            if (scaled - scaled.floor() - 0.5).abs() < 1e-6 {
                continue;
            }
            let ours = px(v);
            let std = format!("{v:.2}");
            assert!(
                ours == std || std == "-0.00" && ours == "0.00",
                "{v}: {ours} vs {std}"
            );
        }
        assert_eq!(px(1e300), format!("{:.2}", 1e300));
        assert_eq!(px(f64::NAN), "NaN");
        assert_eq!(px(-12.345_6), "-12.35");
        assert_eq!(px(0.004), "0.00");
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

    /// A non-finite point breaks the line into two pieces.
    #[test]
    fn non_finite_points_break_lines() {
        let id = |v: f64| v;
        let d = path(
            &[
                (0.0, 0.0),
                (1.0, 1.0),
                (f64::NAN, f64::NAN),
                (2.0, 0.0),
                (3.0, 1.0),
            ],
            &id,
            &id,
        );
        assert_eq!(d.matches('M').count(), 2, "{d}");
    }
}
