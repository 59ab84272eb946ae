//! Dynamic similarity: an arm c times larger in every length, of the same
//! materials, driven by torques c³ times larger over times c times longer
//! under gravity 1/c as strong, moves exactly as the original does on a
//! clock c times slower. Every quantity then scales by c to the power of
//! its dimension in length and time: angles and stresses are the same,
//! deflections c, frequencies 1/c, torques and servo gains (N·m/rad) c³,
//! dampers c⁴, masses c³, inertias c⁵ (ρ c³ volumes, c² lever arms). A term
//! of either model, or a threshold of a solver, metric or output, that is
//! not dimensionally consistent breaks the scaling; roundoff and the
//! solvers' relative tolerances do not (measured at c = 3: response
//! histories within 4e-10 of their peaks in the linear model, 2e-12 in the
//! nonlinear one, 1e-13 in the static deflections).
//!
//! The mirror image of a run (the arm reflected about the vertical: hub
//! angle π − θ₁, joint angles, torques and moves negated, gravity the same)
//! is its reflection: the angles from the pose, deflections, torques and
//! stresses change sign, nothing else does (measured: 2.4e-10 of the
//! peaks in the linear model, 1e-11 in the nonlinear one, static exactly).
//! Reflected about another axis, gravity would load the arm differently.
//!
//! c = 3 is not a power of two, so the scaled inputs carry roundoff: a
//! trapezoidal move's acceleration corners then fell on the other side of
//! a step time, and its rigid feed-forward moved a step (2.6e-3 in the
//! linear model's peak stress) until corners took the mean of their sides.

use std::path::Path;

use serde_json::Value;

/// The length scale.
const C: f64 = 3.0;
/// Largest difference accepted in a history, relative to the scaled peak
/// of its column: 25× the worst measured, 4e-10 (the linear model's modal
/// solve, converged to relative residuals of 1e-10 from start vectors
/// that do not scale).
const HISTORY_TOLERANCE: f64 = 1e-8;
/// Largest difference accepted in a summary number, relative to its scaled
/// value: 18× the worst measured (5.6e-9, a residual peak of the
/// optimized design's comparison run, a small part of its run's motion,
/// whose histories agree to 4e-10 of their peaks).
const SUMMARY_TOLERANCE: f64 = 1e-7;

/// Two tube and solid tapered links at a bent pose, servo hub and joint
/// each following a move (quintic with rigid feed-forward, trapezoidal),
/// a tabulated joint torque, gravity, Rayleigh damping, stresses: the
/// original's `twin`.
fn arm(twin: Twin, model: &str, optimization: &str) -> String {
    let Twin { c, mirrored } = twin;
    let sign = if mirrored { -1.0 } else { 1.0 };
    let hub = if mirrored { std::f64::consts::PI - 0.4 } else { 0.4 };
    let l = |x: f64| x * c;
    let t = |x: f64| x * c;
    let mass = |x: f64| x * c.powi(3);
    let inertia = |x: f64| x * c.powi(5);
    let torque = |x: f64| x * c.powi(3);
    format!(
        r#"name = "similar"
pose_rad = [{hub:?}, {:?}]

[[links]]
length_m = {}
elements = 8
youngs_modulus_pa = 69.0e9
density_kg_m3 = 2700.0
taper = {{ root_m = {}, tip_m = {} }}
section = {{ tube_wall_m = {} }}
yield_strength_pa = 2.4e8

[[links]]
length_m = {}
elements = 6
youngs_modulus_pa = 69.0e9
density_kg_m3 = 2700.0
diameters_m = [{}]
yield_strength_pa = 2.4e8

[hub]
mass_ratio = 3.0
radius_m = {}

[[joints]]
mass_kg = {}
inertia_kg_m2 = {}

[payload]
mass_kg = {}
inertia_kg_m2 = {}

[[drives]]
kind = "servo"
stiffness_nm_rad = {}
damping_nms_rad = {}
move = {{ angle_rad = {:?}, duration_s = {}, shape = "quintic", start_s = {} }}
feedforward = "rigid"

[[drives]]
kind = "servo"
stiffness_nm_rad = {}
damping_nms_rad = {}
move = {{ angle_rad = {:?}, duration_s = {}, shape = "trapezoidal", ramp_fraction = 0.3 }}

[[torques]]
profile = "none"

[[torques]]
profile = "table"
times_s = [0.0, {}, {}]
values_nm = [0.0, {}, 0.0]

[gravity]
acceleration_m_s2 = {}

[simulation]
model = "{model}"
end_time_s = {}
time_step_s = {}
rayleigh = {{ alpha = {}, beta = {} }}

[metrics]
settle_band_m = {}

{optimization}
"#,
        -0.3 * sign,
        l(0.8),
        l(0.03),
        l(0.02),
        l(0.002),
        l(0.6),
        (0..7)
            .map(|i| format!("{:?}", l(0.02 - 0.001 * i as f64)))
            .collect::<Vec<_>>()
            .join(", "),
        l(0.05),
        mass(0.3),
        inertia(1e-4),
        mass(0.2),
        inertia(2e-4),
        torque(800.0),
        torque(10.0) * c,
        0.8 * sign,
        t(0.4),
        t(0.05),
        torque(200.0),
        torque(2.0) * c,
        -0.5 * sign,
        t(0.3),
        t(0.1),
        t(0.2),
        torque(0.5) * sign,
        9.81 / c,
        t(1.5),
        t(5e-4),
        0.5 / c,
        1e-5 * c,
        l(1e-4),
    )
}

/// The power of c in the unit a key ends with, or `None` for a count.
fn dimension(key: &str) -> Option<i32> {
    const UNITS: [(&str, i32); 10] = [
        ("_kg_m2", 5),
        ("_m_s2", -1),
        ("_rad_s", -1),
        ("_hz", -1),
        ("_rad", 0),
        ("_pa", 0),
        ("_nm", 3),
        ("_kg", 3),
        ("_m", 1),
        ("_s", 1),
    ];
    if matches!(key, "damping_ratios" | "safety_factor" | "gain") {
        return Some(0);
    }
    if matches!(
        key,
        "schema_version" | "dofs" | "elements" | "link" | "links" | "iterations"
    ) {
        return None;
    }
    let unit = UNITS.iter().find(|(suffix, _)| key.ends_with(suffix));
    Some(
        unit.unwrap_or_else(|| panic!("{key}: no dimension known; add its unit"))
            .1,
    )
}

/// A run's transformed copy: lengths scaled by `c`, and reflected.
#[derive(Debug, Clone, Copy)]
struct Twin {
    c: f64,
    mirrored: bool,
}

const ORIGINAL: Twin = Twin {
    c: 1.0,
    mirrored: false,
};

/// What the original's value under `key` becomes in `twin`: c to the
/// power of its dimension, negated for a signed angle, deflection, torque
/// or stress of a mirrored run; `None` for a count.
fn factor(twin: Twin, key: &str) -> Option<f64> {
    // Columns name their link or actuator: theta2_rad is a theta_rad.
    let kind: String = key.chars().filter(|c| !c.is_ascii_digit()).collect();
    let signed = [
        "final_theta_rad",
        "peak_theta_rad",
        "peak_rate_rad_s",
        "peak_tip_m",
        "tip_deflection_m",
        "theta_rad",
        "theta_ref_rad",
        "final_rad",
        "max_rad",
        "slope_rad",
        "stress_pa",
        "moment_nm",
        "tau_nm",
        "tip_m",
        "w_m",
        "x_tip_m",
    ];
    let sign = if twin.mirrored && signed.contains(&kind.as_str()) {
        -1.0
    } else {
        1.0
    };
    dimension(key).map(|d| sign * twin.c.powi(d))
}

/// Every number of `a` (the original's summary) against `b`'s, its
/// `twin`'s, transformed by [`factor`] of the key it is under.
fn compare(twin: Twin, a: &Value, b: &Value, key: &str, path: &str) {
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            for (k, v) in x {
                if k == "timings_s" || k == "inputs" {
                    continue;
                }
                compare(twin, v, &y[k], k, &format!("{path}/{k}"));
            }
        }
        (Value::Array(x), Value::Array(y)) => {
            assert_eq!(x.len(), y.len(), "{path}");
            for (i, (u, v)) in x.iter().zip(y).enumerate() {
                compare(twin, u, v, key, &format!("{path}/{i}"));
            }
        }
        (Value::Number(x), Value::Number(y)) => {
            let Some(f) = factor(twin, key) else {
                assert_eq!(x, y, "{path}");
                return;
            };
            let expected = x.as_f64().unwrap() * f;
            let found = y.as_f64().unwrap();
            // A tracking error θ_ref − θ is a difference of angles of
            // about a radian (the moves': 0.8 and −0.5 rad), and is
            // compared at their scale.
            let scale = if path.contains("tracking_error_rad") {
                1.0
            } else {
                expected.abs()
            };
            assert!(
                (found - expected).abs() <= SUMMARY_TOLERANCE * scale,
                "{path}: {found} where the original transformed is {expected}"
            );
        }
        // The same warnings and the same reason to stop, whatever numbers
        // they quote.
        (Value::String(x), Value::String(y)) if key == "warnings" || key == "termination" => {
            let words = |s: &str| s.replace(|c: char| c.is_ascii_digit() || c == '.' || c == '-', "");
            assert_eq!(words(x), words(y), "{path}");
        }
        _ => assert_eq!(a, b, "{path}"),
    }
}

/// Every column of a results table against its `twin`'s, row by row.
fn compare_table(twin: Twin, a: &Path, b: &Path) {
    let read = |p: &Path| {
        let mut r = csv::Reader::from_path(p).unwrap();
        let header: Vec<String> = r.headers().unwrap().iter().map(str::to_string).collect();
        let rows: Vec<Vec<f64>> = r
            .records()
            .map(|row| row.unwrap().iter().map(|v| v.parse().unwrap()).collect())
            .collect();
        (header, rows)
    };
    let ((header, x), (other, y)) = (read(a), read(b));
    assert_eq!(header, other);
    assert_eq!(x.len(), y.len(), "{}", a.display());
    for (j, key) in header.iter().enumerate() {
        let Some(scale) = factor(twin, key) else { continue };
        let peak = x.iter().fold(0.0f64, |m, row| m.max(row[j].abs())) * scale.abs();
        let worst = x
            .iter()
            .zip(&y)
            .fold(0.0f64, |m, (u, v)| m.max((u[j] * scale - v[j]).abs()));
        assert!(
            worst <= HISTORY_TOLERANCE * peak,
            "{}: {key} differs by {worst:e} from the original's {twin:?} (peak {peak:e})",
            a.display()
        );
    }
}

/// Runs `command` on the arm and on its `twin` (with the `[optimization]`
/// section `optimization(c)`); compares the summaries and `table`.
fn similar(twin: Twin, command: &str, model: &str, table: &str, optimization: fn(f64) -> String) {
    let tmp = tempfile::tempdir().unwrap();
    let run = |twin: Twin, name: &str| {
        let out = crate::run_problem(
            command,
            tmp.path(),
            name,
            &arm(twin, model, &optimization(twin.c)),
        );
        let summary: Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
        (out, summary)
    };
    let (a, sa) = run(ORIGINAL, "original");
    let (b, sb) = run(twin, "twin");
    compare(twin, &sa, &sb, "", "");
    compare_table(twin, &a.join(table), &b.join(table));
}

const SCALED: Twin = Twin {
    c: C,
    mirrored: false,
};
const MIRRORED: Twin = Twin {
    c: 1.0,
    mirrored: true,
};

fn none(_: f64) -> String {
    String::new()
}

#[test]
fn the_linear_model_is_dynamically_similar() {
    similar(SCALED, "simulate", "linear", "response.csv", none);
}

#[test]
fn the_nonlinear_model_is_dynamically_similar() {
    similar(SCALED, "simulate", "nonlinear", "response.csv", none);
}

#[test]
fn the_static_equilibrium_is_similar() {
    similar(SCALED, "static", "linear", "deflection.csv", none);
}

/// The optimizer works in relative steps on rows scaled to O(1), so the
/// scaled design space (bounds c, masses c³, frequency targets 1/c) has the
/// same iterations and the similar optimum (measured 3e-13 for min-mass,
/// 1e-14 for max-fundamental on B-splines). A requirement it meets only
/// after a long creep is another matter: `tube_arm_min_mass`'s static
/// deflection limit, approached along the limit for 255 iterations at a
/// stalled move limit, ends 5e-5 apart in mass at c = 2 (its roundoff
/// changes the path), so it is not among these.
#[test]
fn optimized_designs_are_similar() {
    similar(SCALED, "optimize", "linear", "profile.csv", |c| {
        format!(
            "[optimization]\nobjective = \"min-mass\"\nfundamental_min_hz = {:?}\nlinks = [1, 2]\n\
             diameter_min_m = {:?}\ndiameter_max_m = {:?}\n",
            3.5 / c,
            0.008 * c,
            0.04 * c
        )
    });
    similar(SCALED, "optimize", "linear", "profile.csv", |c| {
        format!(
            "[optimization]\nlinks = [1, 2]\nparametrization = {{ bspline = 4 }}\n\
             diameter_min_m = {:?}\ndiameter_max_m = {:?}\nmass_max_kg = [{:?}, {:?}]\n",
            0.008 * c,
            0.04 * c,
            0.5 * c.powi(3),
            0.3 * c.powi(3)
        )
    });
}

#[test]
fn a_mirrored_arm_moves_as_the_mirror_image() {
    similar(MIRRORED, "simulate", "linear", "response.csv", none);
    similar(MIRRORED, "simulate", "nonlinear", "response.csv", none);
    similar(MIRRORED, "static", "linear", "deflection.csv", none);
}
