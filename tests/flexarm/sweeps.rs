//! Parametric sweeps: the seed's trends from real `sweep.csv` files, and a
//! one-value sweep equal to a plain `simulate`.

use std::collections::HashMap;
use std::path::Path;
use std::process::Command;

/// Runs `flexarm sweep FILE` into a temp dir; sweep.csv as column → values.
fn sweep_csv(file: &str) -> (Vec<String>, HashMap<String, Vec<f64>>) {
    let tmp = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_flexarm"))
        .args(["sweep", file, "--quiet", "--out", tmp.path().to_str().unwrap()])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    for f in ["sweep.csv", "sweep.svg", "summary.json"] {
        assert!(tmp.path().join(f).is_file(), "{f}");
    }
    let mut table = csv::Reader::from_path(tmp.path().join("sweep.csv")).unwrap();
    let header: Vec<String> = table.headers().unwrap().iter().map(String::from).collect();
    let mut values = Vec::new();
    let mut cols: HashMap<String, Vec<f64>> = HashMap::new();
    for record in table.records() {
        let cells = record.unwrap();
        values.push(cells[0].to_string());
        // Empty cells (a tip that never settles) are left out, and the
        // warnings are text.
        for (h, c) in header.iter().zip(&cells).skip(1) {
            if !c.is_empty() && h != "warnings" {
                cols.entry(h.clone()).or_default().push(c.parse().unwrap());
            }
        }
    }
    let runs = std::fs::read_dir(tmp.path())
        .unwrap()
        .filter(|e| e.as_ref().unwrap().path().is_dir())
        .count();
    assert_eq!(runs, values.len(), "one subfolder per run");
    (values, cols)
}

fn increasing(x: &[f64]) -> bool {
    x.windows(2).all(|w| w[1] > w[0])
}

fn decreasing(x: &[f64]) -> bool {
    x.windows(2).all(|w| w[1] < w[0])
}

/// Fig. 4: as the payload rises, the hub and joint angles fall (in
/// magnitude: the hub, driven only by the joint's reaction, turns backwards).
#[test]
fn fig4_heavier_payload_gives_smaller_angles() {
    let (_, c) = sweep_csv("problems/paper_fig4_payload.toml");
    let (t1, t2) = (&c["final_theta1_rad"], &c["final_theta2_rad"]);
    assert!(t1.iter().all(|&v| v < 0.0) && increasing(t1), "θ1 {t1:?}");
    assert!(t2.iter().all(|&v| v > 0.0) && decreasing(t2), "θ2 {t2:?}");
}

/// Fig. 5: a shorter second link gives less residual vibration of tip 2
/// (reproduced); the seed's larger hub and joint angles for a shorter link
/// are not (see the README's table).
#[test]
fn fig5_shorter_second_link_gives_less_residual_vibration_at_the_tip() {
    let (_, c) = sweep_csv("problems/paper_fig5_length_ratio.toml");
    assert!(
        increasing(&c["residual_peak_tip2_m"]),
        "{:?}",
        c["residual_peak_tip2_m"]
    );
    assert!(
        increasing(&c["residual_rms_tip2_m"]),
        "{:?}",
        c["residual_rms_tip2_m"]
    );
    assert!(decreasing(&c["fundamental_hz"]));
}

/// Fig. 6: raising τ2 lowers the hub angle, raises the joint angle (signed)
/// and raises the residual vibration of tip 2.
#[test]
fn fig6_larger_joint_torque_lowers_hub_angle_and_raises_joint_angle_and_tip2_vibration() {
    let (_, c) = sweep_csv("problems/paper_fig6_joint_torque.toml");
    assert!(decreasing(&c["final_theta1_rad"]), "{:?}", c["final_theta1_rad"]);
    assert!(increasing(&c["final_theta2_rad"]), "{:?}", c["final_theta2_rad"]);
    assert!(increasing(&c["residual_peak_tip2_m"]) && increasing(&c["residual_rms_tip2_m"]));
}

/// Fig. 8: bang-bang gives the largest angles and by far (≥ 10×) the
/// largest residual vibration; triangular the smallest hub angle.
#[test]
fn fig8_bang_bang_is_largest_and_triangular_smallest() {
    let (values, c) = sweep_csv("problems/paper_fig8_profiles.toml");
    let at = |name: &str| values.iter().position(|v| v == name).unwrap();
    let (bang, tri) = (at("bang-bang"), at("triangular"));
    for col in ["peak_theta1_rad", "peak_theta2_rad"] {
        let x: Vec<f64> = c[col].iter().map(|v| v.abs()).collect();
        assert!((0..x.len()).all(|i| i == bang || x[i] < x[bang]), "{col}: {x:?}");
    }
    for tip in [
        "residual_peak_tip1_m",
        "residual_peak_tip2_m",
        "residual_rms_tip1_m",
        "residual_rms_tip2_m",
    ] {
        let x = &c[tip];
        assert!(
            (0..x.len()).all(|i| i == bang || 10.0 * x[i] < x[bang]),
            "{tip}: {x:?}"
        );
    }
    let hub: Vec<f64> = c["peak_theta1_rad"].iter().map(|v| v.abs()).collect();
    assert!(
        (0..hub.len()).all(|i| i == tri || hub[i] > hub[tri]),
        "hub {hub:?}"
    );
}

/// A sweep of one value runs exactly the problem a plain `simulate` runs.
#[test]
fn one_value_sweep_equals_simulate() {
    let tmp = tempfile::tempdir().unwrap();
    let base = crate::problem_text("paper_sine.toml");
    let file = tmp.path().join("one.toml");
    std::fs::write(
        &file,
        format!("{base}\n[sweep]\nparameter = \"payload.mass_ratio\"\nvalues = [0.02]\n"),
    )
    .unwrap();
    let run = |cmd: &str, out: &Path| {
        let o = Command::new(env!("CARGO_BIN_EXE_flexarm"))
            .args([
                cmd,
                file.to_str().unwrap(),
                "--quiet",
                "--out",
                out.to_str().unwrap(),
            ])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    run("sweep", &tmp.path().join("sweep"));
    run("simulate", &tmp.path().join("simulate"));
    let read = |p: &Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
    };
    let a = read(&tmp.path().join("sweep/01-0.02/summary.json"));
    let b = read(&tmp.path().join("simulate/summary.json"));
    assert_eq!(a["response"], b["response"]);
    assert_eq!(a["frequencies_hz"], b["frequencies_hz"]);
    let ra = std::fs::read(tmp.path().join("sweep/01-0.02/response.csv")).unwrap();
    let rb = std::fs::read(tmp.path().join("simulate/response.csv")).unwrap();
    assert!(ra == rb, "identical response.csv");
    // Its warnings (θ₂ turns 0.86 rad, out of the linear model's range)
    // are the run's in the sweep's summary and its row of sweep.csv.
    let warnings: Vec<&str> = b["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w.as_str().unwrap())
        .collect();
    assert!(warnings.iter().any(|w| w.starts_with("θ2 moves")), "{warnings:?}");
    let sweep = read(&tmp.path().join("sweep/summary.json"));
    assert_eq!(sweep["runs"][0]["warnings"], b["warnings"]);
    let mut table = csv::Reader::from_path(tmp.path().join("sweep/sweep.csv")).unwrap();
    let last = table.headers().unwrap().len() - 1;
    assert_eq!(&table.headers().unwrap()[last], "warnings");
    let row = table.records().next().unwrap().unwrap();
    assert_eq!(&row[last], warnings.join(" | "));
}

/// `problems/pose_sweep.toml`: f₁ and f₂ against the joint angle θ₂ of the
/// linear model about each pose. Mirrored poses give the same spectrum
/// (1e-10), the straight arm is stiffest, and both frequencies fall
/// monotonically as the joint bends towards ±π/2 (measured: f₂ from
/// 35.1 Hz to 28.6 Hz, the coupling of link 2's lateral motion into link
/// 1's axial, rigid, direction; f₁ by 7 %). The straight values are the
/// seed arm's (checked against the exact chain in `modes.rs`).
#[test]
fn pose_sweep_gives_symmetric_falling_frequencies() {
    let (values, c) = sweep_csv("problems/pose_sweep.toml");
    let (f1, f2) = (&c["fundamental_hz"], &c["second_hz"]);
    let n = values.len();
    assert_eq!(n, 9);
    for i in 0..n {
        let j = n - 1 - i;
        assert!((f1[i] - f1[j]).abs() < 1e-10 * f1[i] && (f2[i] - f2[j]).abs() < 1e-10 * f2[i]);
    }
    for i in n / 2..n - 1 {
        assert!(f1[i + 1] < f1[i] && f2[i + 1] < f2[i], "θ₂ = {}", values[i + 1]);
    }
    assert!((f1[n / 2] - 20.022).abs() < 1e-3 && (f2[n / 2] - 35.096).abs() < 1e-3);
}

/// The seed's Fig. 5 study with the nonlinear model (README, "Large
/// motion"): at α = 0.5 the hub and the joint turn most (θ₁ and |θ₂| the
/// largest of the study), θ₂ keeps the sign of the longer links' (the
/// linear model's +1.32 rad flip is gone), and α = 1 is `paper_sine`'s
/// nonlinear run (θ₂ = −1.0456 rad).
#[test]
fn fig5_with_the_nonlinear_model_turns_the_shortest_link_most() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/problems/paper_fig5_length_ratio.toml"
    ))
    .unwrap()
    .replacen("[simulation]", "[simulation]\nmodel = \"nonlinear\"", 1);
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("fig5_nonlinear.toml");
    std::fs::write(&file, text).unwrap();
    let (values, cols) = sweep_csv(file.to_str().unwrap());
    assert_eq!(values, ["0.5", "0.75", "1", "1.25", "1.5"]);
    let (t1, t2) = (&cols["final_theta1_rad"], &cols["final_theta2_rad"]);
    assert!(t1.iter().skip(1).all(|&x| x < t1[0]), "θ1 {t1:?}");
    assert!(t2.iter().skip(1).all(|&x| x.abs() < t2[0].abs()), "θ2 {t2:?}");
    assert!(t2.iter().all(|&x| x < 0.0), "θ2 {t2:?}");
    assert!((t2[2] + 1.0456).abs() < 1e-3, "θ2 at α = 1: {}", t2[2]);
}

/// `problems/paper_optimize_payload_sweep.toml`: a sweep of optimizations.
/// The row at the main study's payload equals `flexarm optimize` on
/// paper_optimize.toml bit for bit, its folder holds what optimize
/// writes, and the optimal shape buys less as the payload grows (a
/// heavier tip mass pins the fundamental mode's shape; measured gain
/// 1.165 at no payload to 1.066 at μ = 0.5).
#[test]
fn a_sweep_of_optimizations_equals_optimize_per_value() {
    let (values, c) = sweep_csv("problems/paper_optimize_payload_sweep.toml");
    assert_eq!(values, ["0", "0.02", "0.1", "0.5"]);
    assert!(decreasing(&c["gain"]), "{:?}", c["gain"]);
    assert!(c["gain"].iter().all(|&g| g > 1.0));
    let tmp = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_flexarm"))
        .args([
            "optimize",
            "problems/paper_optimize.toml",
            "--json",
            "--out",
            tmp.path().to_str().unwrap(),
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(out.status.success());
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let o = &json["optimization"];
    for (col, key) in [
        ("optimized_fundamental_hz", "optimized_fundamental_hz"),
        ("initial_fundamental_hz", "initial_fundamental_hz"),
        ("gain", "gain"),
    ] {
        assert_eq!(c[col][1].to_bits(), o[key].as_f64().unwrap().to_bits(), "{col}");
    }
    let response = &o["comparison"]["optimized"]["final_theta_rad"];
    assert_eq!(
        c["final_theta1_rad"][1].to_bits(),
        response[0].as_f64().unwrap().to_bits()
    );
}

/// `[sweep] run = "optimize"` needs an `[optimization]`.
#[test]
fn a_sweep_of_optimizations_needs_an_optimization() {
    let tmp = tempfile::tempdir().unwrap();
    let base = crate::problem_text("paper_sine.toml");
    let file = tmp.path().join("s.toml");
    std::fs::write(
        &file,
        format!("{base}\n[sweep]\nrun = \"optimize\"\nparameter = \"payload.mass_ratio\"\nvalues = [0.02]\n"),
    )
    .unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_flexarm"))
        .args([
            "sweep",
            file.to_str().unwrap(),
            "--out",
            tmp.path().join("o").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("sweep.run") && err.contains("needs an [optimization]"),
        "{err}"
    );
}
