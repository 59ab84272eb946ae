//! Every figure kind rendered from real results, and from hostile series:
//! well-formed SVG whose text fits in the canvas, whose legends and tick
//! labels stay off the plot areas, and that never prints a non-number.

use std::path::Path;

use flexarm::analysis::{ModalBasis, ResponseMetrics, simulate};
use flexarm::model::Model;
use flexarm::problem::Problem;
use flexarm::report::{
    Axis, CHAR_W_11PX, Curve, Figure, Panel, ResponseTraces, Series, SweepRow, metrics_figure, modes_figure,
    response_figure,
};

/// Checks `svg`: XML that parses, one `<svg>` root with a size, at least
/// one drawn curve, every text inside the canvas (its width estimated at
/// [`CHAR_W_11PX`] per 11 px), no text of 11 px or more inside a plot
/// area (legends and tick labels sit outside), no NaN or inf anywhere.
pub fn assert_figure(svg: &str, what: &str) {
    let doc = roxmltree::Document::parse(svg).unwrap_or_else(|e| panic!("{what}: not XML: {e}"));
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "svg", "{what}");
    let num = |n: roxmltree::Node, a: &str| -> f64 {
        n.attribute(a)
            .unwrap_or_else(|| panic!("{what}: <{}> without {a}", n.tag_name().name()))
            .parse()
            .unwrap_or_else(|_| panic!("{what}: {a} is not a number"))
    };
    let (width, height) = (num(root, "width"), num(root, "height"));
    assert!(
        !svg.contains("NaN") && !svg.contains("inf"),
        "{what}: a non-number is drawn"
    );
    let plots: Vec<(f64, f64, f64, f64)> = root
        .descendants()
        .filter(|n| n.has_tag_name("rect") && n.attribute("stroke") == Some("black"))
        .map(|n| (num(n, "x"), num(n, "y"), num(n, "width"), num(n, "height")))
        .collect();
    assert!(!plots.is_empty(), "{what}: no plot area");
    let curves = root
        .descendants()
        .filter(|n| n.has_tag_name("path") && n.attribute("d").is_some_and(|d| !d.is_empty()))
        .count();
    assert!(curves > 0, "{what}: nothing drawn");
    for t in root.descendants().filter(|n| n.has_tag_name("text")) {
        let text: String = t.text().unwrap_or("").to_string();
        let size = num(t, "font-size");
        let w = text.chars().count() as f64 * CHAR_W_11PX * size / 11.0;
        let (x, y) = (num(t, "x"), num(t, "y"));
        let (lo, hi) = match t.attribute("text-anchor").unwrap_or("start") {
            "middle" => (-w / 2.0, w / 2.0),
            "end" => (-w, 0.0),
            _ => (0.0, w),
        };
        let rotated = t
            .attribute("transform")
            .is_some_and(|r| r.starts_with("rotate(-90"));
        let (x0, x1, y0, y1) = if rotated {
            (x - size, x, y - hi, y - lo)
        } else {
            (x + lo, x + hi, y - size, y)
        };
        assert!(
            x0 >= 0.0 && x1 <= width && y0 >= 0.0 && y1 <= height,
            "{what}: text {text:?} at ({x0:.0}..{x1:.0}, {y0:.0}..{y1:.0}) leaves the {width}×{height} canvas"
        );
        if size >= 11.0 {
            for &(px, py, pw, ph) in &plots {
                let inside = x0 > px && x1 < px + pw && y0 > py && y1 < py + ph;
                assert!(!inside, "{what}: text {text:?} covers a plot area");
            }
        }
    }
}

fn load(name: &str) -> Problem {
    Problem::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("problems").join(name)).unwrap()
}

#[test]
fn every_figure_kind_is_well_formed_and_its_text_fits() {
    let p = load("paper_sine.toml");
    let model = Model::new(p.arm.clone());
    let basis = ModalBasis::for_dynamics(&model, 6).unwrap();
    let r = simulate(&model, &basis, &p.torques, &p.simulation).unwrap();
    let traces = ResponseTraces::of(&r);
    assert_figure(
        &response_figure("paper-sine: response", &[(String::new(), &traces)]).to_svg(),
        "response",
    );
    let long = "links.2.length_m = 1.25 m (a long legend label)".to_string();
    assert_figure(
        &response_figure("overlay", &[("initial".into(), &traces), (long, &traces)]).to_svg(),
        "overlay",
    );
    assert_figure(&modes_figure("paper", &model, &basis).to_svg(), "modes");
    let metrics = ResponseMetrics::of(&r);
    let rows: Vec<SweepRow> = (0..4)
        .map(|i| SweepRow {
            value: i.to_string(),
            number: Some(i as f64),
            fundamental_hz: 20.0 + i as f64,
            second_hz: Some(60.0 + i as f64),
            metrics: metrics.clone(),
            optimization: None,
            warnings: vec![],
        })
        .collect();
    assert_figure(
        &metrics_figure("sweep", "payload.mass_kg", &rows).to_svg(),
        "metrics",
    );
}

/// Regression (adversarial run): `rayleigh = { alpha = 1e308 }` made
/// report/plot.rs panic, leaving a partial result. Any series draws.
#[test]
fn issue_plots_survive_any_series() {
    let hostile = vec![
        vec![(0.0, f64::NAN), (1.0, f64::INFINITY)],
        vec![(0.0, 1e308), (1.0, -1e308), (2.0, f64::NEG_INFINITY)],
        vec![(0.0, 5e-324), (1.0, 0.0)],
        vec![],
        vec![(f64::NAN, 1.0), (0.5, 0.5)],
    ];
    for (i, points) in hostile.into_iter().enumerate() {
        let panel = |curve: Curve| Panel {
            title: "hostile".into(),
            x: Axis::new("t", "s"),
            y: Axis::new("w", "m"),
            series: vec![
                Series {
                    label: "a".into(),
                    curve,
                },
                Series::line("reference", vec![(0.0, 0.0), (1.0, 1.0)]),
            ],
            guides: vec![],
        };
        let band = Curve::Band(points.iter().map(|&(x, y)| (x, y, y)).collect());
        let fig = Figure {
            title: format!("case {i}"),
            columns: 2,
            panels: vec![
                panel(Curve::Line(points.clone())),
                panel(band),
                panel(Curve::Points(points)),
            ],
        };
        assert_figure(&fig.to_svg(), &format!("hostile case {i}"));
    }
}
