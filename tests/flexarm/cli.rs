//! The real binary, end to end, on every file in problems/ and on bad input.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn flexarm(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_flexarm"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("the binary runs")
}

fn problems() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join("problems"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    v.sort();
    assert!(v.len() >= 4, "problems/ holds the studies");
    v
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

/// A well-formed figure (see [`crate::figures::assert_figure`]).
fn assert_svg(path: &Path) {
    let s = std::fs::read_to_string(path).unwrap();
    crate::figures::assert_figure(&s, &path.display().to_string());
}

#[test]
fn check_accepts_every_problem_file() {
    let files: Vec<String> = problems().iter().map(|p| p.display().to_string()).collect();
    let mut args = vec!["check"];
    args.extend(files.iter().map(String::as_str));
    let out = flexarm(&args);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    // One line per file, and one more per study: its variants all valid.
    let stdout = String::from_utf8_lossy(&out.stdout);
    let studies = stdout.matches("\n  study: ").count();
    assert!(studies >= 2, "{stdout}");
    assert_eq!(
        stdout.matches(" variants, all valid\n").count(),
        studies,
        "{stdout}"
    );
    assert_eq!(stdout.lines().count(), files.len() + studies);
}

#[test]
fn modes_runs_on_every_problem_file_and_writes_its_results() {
    for file in problems() {
        let tmp = tempfile::tempdir().unwrap();
        let out = flexarm(&[
            "modes",
            file.to_str().unwrap(),
            "--out",
            tmp.path().to_str().unwrap(),
        ]);
        assert!(
            out.status.success(),
            "{}: {}",
            file.display(),
            String::from_utf8_lossy(&out.stderr)
        );
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(stdout.contains("freq_hz"), "{stdout}");
        for f in ["summary.json", "modes.csv", "mode_shapes.csv", "modes.svg"] {
            assert!(tmp.path().join(f).is_file(), "{}: {f}", file.display());
        }
        assert_svg(&tmp.path().join("modes.svg"));
        let s = summary(tmp.path());
        let f: Vec<f64> = s["frequencies_hz"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        assert!(!f.is_empty() && f.windows(2).all(|w| w[0] < w[1]) && f[0] > 0.0);
        let csv = std::fs::read_to_string(tmp.path().join("modes.csv")).unwrap();
        assert_eq!(csv.lines().next(), Some("mode,freq_hz,omega_rad_s"));
        assert_eq!(csv.lines().count(), f.len() + 1);
        // The CSV carries the same numbers as the summary, exactly.
        let first: f64 = csv
            .lines()
            .nth(1)
            .unwrap()
            .split(',')
            .nth(1)
            .unwrap()
            .parse()
            .unwrap();
        assert!((first - f[0]).abs() <= f64::EPSILON * f[0]);
    }
}

#[test]
fn json_flag_prints_only_the_summary() {
    let tmp = tempfile::tempdir().unwrap();
    let out = flexarm(&[
        "modes",
        "problems/cantilever.toml",
        "--json",
        "--out",
        tmp.path().to_str().unwrap(),
    ]);
    assert!(out.status.success());
    let printed: serde_json::Value =
        serde_json::from_slice(&out.stdout).expect("stdout is JSON and nothing else");
    assert_eq!(printed, summary(tmp.path()));
    assert_eq!(printed["name"], "cantilever");
    assert_eq!(printed["tool_version"], env!("CARGO_PKG_VERSION"));
}

#[test]
fn simulate_writes_response_files() {
    let tmp = tempfile::tempdir().unwrap();
    let out = flexarm(&[
        "simulate",
        "problems/paper_sine.toml",
        "--out",
        tmp.path().to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    for f in ["summary.json", "response.csv", "response.svg"] {
        assert!(tmp.path().join(f).is_file(), "{f}");
    }
    assert_svg(&tmp.path().join("response.svg"));
    let svg = std::fs::read_to_string(tmp.path().join("response.svg")).unwrap();
    for panel in [
        "hub angle θ1",
        "joint angle θ2",
        "residual tip 1",
        "residual tip 2",
        "(rad)",
        "(µm)",
        "time t (s)",
    ] {
        assert!(svg.contains(panel), "missing {panel}");
    }
    let csv = std::fs::read_to_string(tmp.path().join("response.csv")).unwrap();
    assert_eq!(
        csv.lines().next(),
        Some("t_s,theta1_rad,theta2_rad,tip1_m,tip2_m,y_tip_m,tau1_nm,tau2_nm")
    );
    assert_eq!(csv.lines().count(), 40_002, "header + t = 0, 1e-4, …, 4");
    let r = &summary(tmp.path())["response"];
    assert_eq!(r["final_theta_rad"].as_array().unwrap().len(), 2);
    assert_eq!(r["peak_theta_rad"].as_array().unwrap().len(), 2);
    for tip in r["residual"].as_array().unwrap() {
        assert!(tip["peak_m"].as_f64().unwrap() > 0.0);
        assert!(tip["rms_m"].as_f64().unwrap() < tip["peak_m"].as_f64().unwrap());
        assert!(tip["dominant_hz"].as_f64().unwrap() > 0.0);
    }
}

#[test]
fn bad_input_exits_2_with_one_message_and_writes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let bad = tmp.path().join("bad.toml");
    std::fs::write(&bad, "[[links]]\nlength_m = -1.0\nelements = 4\nyoungs_modulus_pa = 1e9\ndensity_kg_m3 = 1e3\ndiameter_m = 0.01\n").unwrap();
    let out_dir = tmp.path().join("out");
    for cmd in ["modes", "simulate"] {
        let out = flexarm(&[cmd, bad.to_str().unwrap(), "--out", out_dir.to_str().unwrap()]);
        assert_eq!(out.status.code(), Some(2));
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            stderr.starts_with(&format!(
                "error: {}:2:12: links[1].length_m: must be > 0, got -1",
                bad.display()
            )),
            "{stderr}"
        );
        assert!(!stderr.contains("panicked") && !stderr.contains("backtrace"));
        assert!(out.stdout.is_empty());
        assert!(!out_dir.exists(), "nothing written for bad input");
    }
    let out = flexarm(&["check", bad.to_str().unwrap(), "problems/cantilever.toml"]);
    assert_eq!(out.status.code(), Some(2));
    let missing = flexarm(&["modes", "no/such/file.toml"]);
    assert_eq!(missing.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&missing.stderr).contains("no/such/file.toml: cannot read the problem file")
    );
    let usage = flexarm(&["modes"]);
    assert_eq!(usage.status.code(), Some(2));
}

#[test]
fn help_shows_an_example() {
    let out = flexarm(&["--help"]);
    assert!(out.status.success());
    let help = String::from_utf8_lossy(&out.stdout);
    assert!(help.contains("Examples:") && help.contains("flexarm modes problems/paper_uniform.toml"));
}

fn run_in(args: &[&str], out: &Path) -> Output {
    let mut a: Vec<&str> = args.to_vec();
    a.extend(["--out", out.to_str().unwrap()]);
    flexarm(&a)
}

/// The paper optimization passes the gain-1 gate, writes every file, keeps
/// the masses, and `optimized.toml` runs as is and reproduces the optimized
/// frequency (numbers are written in round-trip form: equal to 1e-12).
#[test]
fn optimize_passes_the_gate_and_optimized_toml_reproduces_the_frequency() {
    let tmp = tempfile::tempdir().unwrap();
    let out = run_in(
        &[
            "optimize",
            "problems/paper_optimize.toml",
            "--require-gain",
            "1.0",
            "--json",
        ],
        tmp.path(),
    );
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let printed: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for f in [
        "summary.json",
        "history.csv",
        "profile.csv",
        "shape.svg",
        "optimized.toml",
        "compare.svg",
    ] {
        assert!(tmp.path().join(f).is_file(), "{f}");
    }
    // profile.csv is optimized.toml's shape node by node, read back exactly.
    let optimized = flexarm::problem::Problem::load(&tmp.path().join("optimized.toml")).unwrap();
    let mut rows = csv::Reader::from_path(tmp.path().join("profile.csv")).unwrap();
    let rows: Vec<(usize, f64, f64)> = rows
        .records()
        .map(|r| {
            let r = r.unwrap();
            (
                r[0].parse().unwrap(),
                r[1].parse().unwrap(),
                r[2].parse().unwrap(),
            )
        })
        .collect();
    assert_eq!(rows.len(), 22);
    for (link, x, d) in rows {
        let l = &optimized.arm.links[link - 1];
        let j = (x / l.element_length_m()).round() as usize;
        assert_eq!(d, l.diameters_m[j], "link {link} x {x}");
    }
    assert_svg(&tmp.path().join("shape.svg"));
    assert_svg(&tmp.path().join("compare.svg"));
    let o = &printed["optimization"];
    let f_opt = o["optimized_fundamental_hz"].as_f64().unwrap();
    let f_init = o["initial_fundamental_hz"].as_f64().unwrap();
    assert!(f_opt > f_init);
    for (a, b) in o["initial_mass_kg"]
        .as_array()
        .unwrap()
        .iter()
        .zip(o["optimized_mass_kg"].as_array().unwrap())
    {
        let (a, b) = (a.as_f64().unwrap(), b.as_f64().unwrap());
        assert!((a - b).abs() < 1e-9 * a, "mass {a} → {b}");
    }
    assert_eq!(o["diameters_m"].as_array().unwrap().len(), 2);
    assert!(
        o["comparison"]["initial"]["residual"].is_array()
            && o["comparison"]["optimized"]["residual"].is_array()
    );
    let history = std::fs::read_to_string(tmp.path().join("history.csv")).unwrap();
    assert!(history.starts_with("iteration,f1_hz,f2_hz,f3_hz,mass1_kg,mass2_kg,max_violation,move_limit,step_norm,subproblem,accepted,mode_order\n"));
    assert_eq!(
        history.lines().count() as u64,
        o["iterations"].as_u64().unwrap() + 2,
        "header + start + iterations"
    );

    let again = tempfile::tempdir().unwrap();
    let toml = tmp.path().join("optimized.toml");
    let modes = run_in(&["modes", toml.to_str().unwrap(), "--json"], again.path());
    assert!(
        modes.status.success(),
        "{}",
        String::from_utf8_lossy(&modes.stderr)
    );
    let fresh: serde_json::Value = serde_json::from_slice(&modes.stdout).unwrap();
    let f_fresh = fresh["frequencies_hz"][0].as_f64().unwrap();
    assert!(
        (f_fresh - f_opt).abs() < 1e-12 * f_opt,
        "fresh modes {f_fresh} vs reported {f_opt}"
    );
    let sim = run_in(&["simulate", toml.to_str().unwrap(), "--quiet"], again.path());
    assert!(sim.status.success());
}

#[test]
fn an_unreachable_gain_fails_the_gate_with_exit_1() {
    let tmp = tempfile::tempdir().unwrap();
    let out = run_in(
        &[
            "optimize",
            "problems/paper_optimize.toml",
            "--require-gain",
            "10",
            "--quiet",
        ],
        tmp.path(),
    );
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.starts_with("error: gate failed: gain 1.12") && stderr.contains("< required 10"),
        "{stderr}"
    );
    assert_eq!(stderr.lines().count(), 1, "one line: {stderr}");
    assert!(
        tmp.path().join("summary.json").is_file(),
        "the study's results are still written"
    );
}

/// A gain that is not positive is refused in the gate's words, before any
/// run, negative numbers too (clap took "-1" for an unknown flag).
#[test]
fn a_gain_that_is_not_positive_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    for gain in ["-1", "-inf", "0", "nan"] {
        let args = ["optimize", "problems/paper_optimize.toml", "--require-gain", gain];
        let out = run_in(&args, tmp.path());
        assert_eq!(out.status.code(), Some(2), "{gain}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            stderr.starts_with("error: --require-gain must be a positive number, got "),
            "{stderr}"
        );
        assert_eq!(
            std::fs::read_dir(tmp.path()).unwrap().count(),
            0,
            "nothing written"
        );
    }
}

/// A run that ends before its excitation does has no residual window: the
/// residual metrics are null and not settled, the console says so, and the
/// figure is still well-formed (they read 0 m, settled at once).
#[test]
fn a_run_shorter_than_its_excitation_has_no_residual_metrics() {
    let tmp = tempfile::tempdir().unwrap();
    let text = crate::problem_text("paper_sine.toml").replace("end_time_s = 4.0", "end_time_s = 0.5");
    let file = tmp.path().join("short.toml");
    std::fs::write(&file, text).unwrap();
    let out_dir = tmp.path().join("out");
    let out = run_in(&["simulate", file.to_str().unwrap()], &out_dir);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("\n  no residual vibration: the run ends before the excitation does (t = 2 s)\n"),
        "{stdout}"
    );
    for tip in summary(&out_dir)["response"]["residual"].as_array().unwrap() {
        for key in ["peak_m", "rms_m", "dominant_hz", "settling_time_s"] {
            assert!(tip[key].is_null(), "{key}: {tip}");
        }
        assert_eq!(tip["settled"], false);
    }
    assert_svg(&out_dir.join("response.svg"));
}

fn write_problem(dir: &Path, body: &str) -> PathBuf {
    let path = dir.join("study.toml");
    let link =
        "[[links]]\nlength_m = 1.0\nelements = 10\nyoungs_modulus_pa = 69.0e9\ndensity_kg_m3 = 2766.7\n";
    std::fs::write(&path, format!("{link}{body}")).unwrap();
    path
}

#[test]
fn optimize_rejects_infeasible_mass_and_projects_a_start_outside_the_bounds() {
    let tmp = tempfile::tempdir().unwrap();
    let infeasible = write_problem(
        tmp.path(),
        "diameter_m = 0.01\n[hub]\nclamped = true\n[optimization]\ndiameter_min_m = 0.008\ndiameter_max_m = 0.02\nmass_max_kg = [0.1]\n",
    );
    let out = run_in(&["optimize", infeasible.to_str().unwrap()], &tmp.path().join("a"));
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("optimization.mass_max_kg: [1] must be ≥ 0.139070 kg, the mass of link 1 at diameter_min_m everywhere, got 0.1"), "{stderr}");
    assert!(!tmp.path().join("a").exists());

    let outside = write_problem(
        tmp.path(),
        "taper = { root_m = 0.025, tip_m = 0.004 }\n[hub]\nclamped = true\n[optimization]\ndiameter_min_m = 0.005\ndiameter_max_m = 0.02\n",
    );
    let out = run_in(&["optimize", outside.to_str().unwrap()], &tmp.path().join("b"));
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stderr).contains(
        "warning: the start design lies outside [0.005, 0.02] m and was projected into the bounds"
    ));
    let s = summary(&tmp.path().join("b"));
    let d: Vec<f64> = s["optimization"]["diameters_m"][0]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert!(d.iter().all(|&v| (0.005..=0.02).contains(&v)), "{d:?}");
    assert!(
        s["optimization"]["warnings"][0]
            .as_str()
            .unwrap()
            .contains("projected")
    );
}

#[test]
fn optimize_without_an_optimization_section_is_a_usage_error() {
    let tmp = tempfile::tempdir().unwrap();
    let out = run_in(&["optimize", "problems/paper_sine.toml"], tmp.path());
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("has no [optimization] section"));
}

/// With servo moves, `optimize` compares the same task: the initial and
/// the optimized arm make the same move (both end at the commanded angles,
/// to the servos' final tracking error), and the comparison carries each
/// one's tracking error and settling time.
#[test]
fn optimize_with_servo_moves_compares_the_same_move() {
    let tmp = tempfile::tempdir().unwrap();
    let root = env!("CARGO_MANIFEST_DIR");
    let servo = std::fs::read_to_string(format!("{root}/problems/servo_move.toml")).unwrap();
    let optimization = std::fs::read_to_string(format!("{root}/problems/paper_optimize.toml")).unwrap();
    let section = &optimization[optimization.find("[optimization]").unwrap()..];
    let input = tempfile::tempdir().unwrap();
    let file = input.path().join("servo_optimize.toml");
    std::fs::write(&file, format!("{servo}\n{section}")).unwrap();
    let out = run_in(&["optimize", file.to_str().unwrap(), "--json"], tmp.path());
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let printed: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let comparison = &printed["optimization"]["comparison"];
    let targets = [0.5, -0.3];
    for design in ["initial", "optimized"] {
        let r = &comparison[design];
        for (k, target) in targets.iter().enumerate() {
            let final_theta = r["final_theta_rad"][k].as_f64().unwrap();
            let tracking = &r["tracking_error_rad"][k];
            let final_error = tracking["final_rad"].as_f64().unwrap();
            // θ_ref − θ at the end is the reported final tracking error.
            assert!(
                (target - final_theta - final_error).abs() < 1e-12,
                "{design} actuator {}",
                k + 1
            );
            // The servo holds the move's end: within a milliradian.
            assert!(
                final_error.abs() < 1e-3,
                "{design} actuator {}: {final_error}",
                k + 1
            );
        }
        for tip in r["residual"].as_array().unwrap() {
            assert!(tip["settled"].as_bool().unwrap(), "{design}");
            assert!(tip["settling_time_s"].as_f64().unwrap() >= 0.0);
        }
    }
    let optimized = std::fs::read_to_string(tmp.path().join("optimized.toml")).unwrap();
    assert_eq!(optimized.matches("shape = \"cycloidal\"").count(), 2);
}

/// The seed's sine study turns the joint to −0.86 rad: `simulate` says
/// that the linear model is out of its range, on stderr and in the
/// summary, and `--quiet` keeps stderr empty.
#[test]
fn simulate_warns_when_the_joint_leaves_the_linear_range() {
    let tmp = tempfile::tempdir().unwrap();
    let out = run_in(&["simulate", "problems/paper_sine.toml"], tmp.path());
    assert!(out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("warning: θ2 moves -0.858 rad from the pose"),
        "{stderr}"
    );
    let warnings = summary(tmp.path())["warnings"].clone();
    let first = warnings[0].as_str().unwrap();
    assert!(first.contains("off by 35 %"), "{warnings}");
    assert!(first.contains("model = \"nonlinear\""), "{warnings}");
    let quiet = run_in(&["simulate", "problems/paper_sine.toml", "--quiet"], tmp.path());
    assert!(quiet.status.success() && quiet.stderr.is_empty());
}

/// The same study with the nonlinear model: no range warning, the model
/// named in the summary, `x_tip_m` and `y_tip_m` absolute (the straight
/// arm's 2 m at rest, and on the circle of the links' reach), and the
/// angles the linear model misses by 10–18 %.
#[test]
fn simulate_runs_the_nonlinear_model_end_to_end() {
    let tmp = tempfile::tempdir().unwrap();
    let out = run_in(&["simulate", "problems/paper_sine_nonlinear.toml"], tmp.path());
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let s = summary(tmp.path());
    assert_eq!(s["inputs"]["simulation"]["model"], "nonlinear", "{}", s["inputs"]);
    assert!(s["warnings"].is_null(), "{}", s["warnings"]);
    let csv = std::fs::read_to_string(tmp.path().join("response.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (x, y, t1, t2) = (
        col("x_tip_m"),
        col("y_tip_m"),
        col("theta1_rad"),
        col("theta2_rad"),
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!((rows[0][x], rows[0][y]), (2.0, 0.0));
    for r in rows.iter().step_by(997) {
        // Rigid reach with the joint angle, to the deflections (< 1e-3 m).
        let reach = (r[x] * r[x] + r[y] * r[y]).sqrt();
        let rigid = (2.0 + 2.0 * r[t2].cos()).sqrt();
        assert!((reach - rigid).abs() < 1e-3, "t = {}: {reach} vs {rigid}", r[0]);
    }
    let last = rows.last().unwrap();
    // 25× the hub torque as bang-bang bends link 1 by ~17 % of its length:
    // the model says that this is beyond its moderate deflections.
    let text = crate::problem_text("paper_sine_nonlinear.toml")
        .replacen("amplitude_nm = 0.2", "amplitude_nm = 5.0", 1)
        .replace("profile = \"sine\"", "profile = \"bang-bang\"")
        .replace("time_step_s = 1.0e-4", "time_step_s = 1.0e-3");
    let violent = tmp.path().join("violent.toml");
    std::fs::write(&violent, text).unwrap();
    let hard = tmp.path().join("hard");
    let out = run_in(&["simulate", violent.to_str().unwrap()], &hard);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let warnings = summary(&hard)["warnings"].to_string();
    assert!(warnings.contains("tip 1 deflects by 17"), "{warnings}");
    // At Δt = 3e-3 s the first step's iterations, from the step load's
    // huge first acceleration, lost their way (exit 1); tried again from
    // −q̈₀ the run completes, its final angles within 2 % of the Δt = 1e-3
    // run's (which are 1.4 % and 1.7 % from Δt = 1e-4's).
    let coarse = |dt: &str, name: &str| {
        let text = std::fs::read_to_string(&violent)
            .unwrap()
            .replace("time_step_s = 1.0e-3", &format!("time_step_s = {dt}"));
        let file = tmp.path().join(format!("{name}.toml"));
        std::fs::write(&file, text).unwrap();
        let dir = tmp.path().join(name);
        (run_in(&["simulate", file.to_str().unwrap()], &dir), dir)
    };
    let (out, dir) = coarse("3.0e-3", "coarse");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let fine = &summary(&hard)["response"]["final_theta_rad"];
    let rough = &summary(&dir)["response"]["final_theta_rad"];
    for k in 0..2 {
        let (a, b) = (fine[k].as_f64().unwrap(), rough[k].as_f64().unwrap());
        assert!((b / a - 1.0).abs() < 0.02, "θ{}: {b} vs {a}", k + 1);
    }
    // At Δt = 0.05 s (80 steps) they diverge: exit 1, the time named, no
    // results folder.
    let (out, failed) = coarse("5.0e-2", "failed");
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("Newton iterations did not converge at t = 0.2 s"),
        "{stderr}"
    );
    assert!(!failed.exists());
    let linear = (0.4790, -0.8579);
    assert!((last[t1] - linear.0) / last[t1] > 0.08, "θ1 {}", last[t1]);
    assert!((last[t2] - linear.1) / last[t2] > 0.15, "θ2 {}", last[t2]);
}

/// `flexarm static` on the vertical tube arm: the servos hold the weight,
/// so each servo's sag is the gravity moment outboard of it over k_p,
/// exactly (the consistent loads carry the exact weight and its moment
/// arm); the root stress of link 1 is that moment times c/I to the
/// element-end moment's error (~5e-4 at 10 elements per link); `simulate`
/// starts from that equilibrium. Gravity with a free joint is a usage
/// error (exit 2).
#[test]
fn static_holds_the_weight_by_hand_and_gravity_elsewhere_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let out = run_in(
        &["static", "problems/tube_arm_vertical.toml", "--json"],
        tmp.path(),
    );
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    for f in ["summary.json", "deflection.csv", "static.svg"] {
        assert!(tmp.path().join(f).is_file(), "{f}");
    }
    assert_svg(&tmp.path().join("static.svg"));
    let s: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let st = &s["static"];
    let mass: Vec<f64> = s["links"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| l["mass_kg"].as_f64().unwrap())
        .collect();
    let problem = flexarm::problem::Problem::load(Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/problems/tube_arm_vertical.toml"
    )))
    .unwrap();
    let (joint, payload) = (problem.arm.joints[0].mass_kg, problem.arm.payload.mass_kg);
    let g = 9.81;
    // Moments about the hub and about the joint (links 1 m, straight arm).
    let hub_moment = g * (mass[0] * 0.5 + mass[1] * 1.5 + joint * 1.0 + payload * 2.0);
    let joint_moment = g * (mass[1] * 0.5 + payload * 1.0);
    let theta: Vec<f64> = st["theta_rad"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert!(
        (theta[0] + hub_moment / 400.0).abs() < 1e-10 * hub_moment / 400.0,
        "{}",
        theta[0]
    );
    assert!(
        (theta[1] + joint_moment / 60.0).abs() < 1e-10 * joint_moment / 60.0,
        "{}",
        theta[1]
    );
    let (d, t): (f64, f64) = (0.03, 0.001);
    let inertia = std::f64::consts::PI * (d.powi(4) - (d - 2.0 * t).powi(4)) / 64.0;
    let root = &st["peak_stress"][0];
    assert_eq!(root["x_m"].as_f64().unwrap(), 0.0);
    let sigma = hub_moment * (d / 2.0) / inertia;
    let rel = (root["stress_pa"].as_f64().unwrap().abs() - sigma).abs() / sigma;
    assert!(rel < 1e-3, "{rel:e}");
    // 6061-T6's 240 MPa over the peak stress.
    let safety = root["safety_factor"].as_f64().unwrap();
    assert_eq!(safety, 2.4e8 / root["stress_pa"].as_f64().unwrap().abs());
    // `simulate` starts at rest in that equilibrium: the servos' torques
    // at t = 0 are the gravity moments.
    let sim_dir = tempfile::tempdir().unwrap();
    let simulate = run_in(
        &["simulate", "problems/tube_arm_vertical.toml", "--quiet"],
        sim_dir.path(),
    );
    assert!(
        simulate.status.success(),
        "{}",
        String::from_utf8_lossy(&simulate.stderr)
    );
    let csv = std::fs::read_to_string(sim_dir.path().join("response.csv")).unwrap();
    let first: Vec<f64> = csv
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    assert!(
        (first[6] - hub_moment).abs() < 1e-9 * hub_moment,
        "{} vs {hub_moment}",
        first[6]
    );
    assert!(
        (first[7] - joint_moment).abs() < 1e-9 * joint_moment,
        "{} vs {joint_moment}",
        first[7]
    );
    let input = tempfile::tempdir().unwrap();
    let free = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/problems/tube_arm_vertical.toml"
    ))
    .unwrap()
    .replacen(
        "kind = \"servo\"\nstiffness_nm_rad = 60.0\ndamping_nms_rad = 3.0",
        "kind = \"free\"",
        1,
    );
    let file = input.path().join("free.toml");
    std::fs::write(&file, &free).unwrap();
    let out = run_in(&["static", file.to_str().unwrap()], tmp.path());
    assert_eq!(out.status.code(), Some(2));
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains("gravity: actuator 2 is free"), "{e}");
    // The nonlinear model accepts the free joint for a run, not for `static`.
    assert!(!free.contains("[simulation]"));
    let nonlinear = format!("{free}\n[simulation]\nmodel = \"nonlinear\"\n");
    std::fs::write(&file, nonlinear).unwrap();
    let out = run_in(&["static", file.to_str().unwrap()], tmp.path());
    assert_eq!(out.status.code(), Some(2));
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(
        e.contains("actuator 2 is free, so the arm has no static equilibrium"),
        "{e}"
    );
}

/// Plausibility warnings. A 25 m "diameter" (meant as mm) is a legal
/// input that weighs 1358 t: `modes` runs and warns of the mass and the
/// slenderness. And Δt = 4 ms on the seed's sine study resolves the
/// residual vibration with 12.7 steps per period: the warning's estimate
/// of Newmark's period elongation, (ω₁Δt)²/12, is what the run shows (the
/// dominant residual frequency sits below f₁ by that ratio, to 5 % of it).
#[test]
fn implausible_inputs_and_coarse_steps_warn() {
    let input = tempfile::tempdir().unwrap();
    let root = env!("CARGO_MANIFEST_DIR");
    let thick = std::fs::read_to_string(format!("{root}/problems/paper_uniform.toml"))
        .unwrap()
        .replace("diameter_m = 0.01", "diameter_m = 25.0");
    let file = input.path().join("thick.toml");
    std::fs::write(&file, thick).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let out = run_in(&["modes", file.to_str().unwrap()], tmp.path());
    assert!(out.status.success());
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains("link 1 weighs 1358101 kg, more than a tonne"), "{e}");
    assert!(e.contains("link 2 is thicker than a fifth of its length"), "{e}");
    assert!(
        !e.contains("payload weighs"),
        "a heavy link's payload (a ratio of its mass) is the link's warning: {e}"
    );
    // The hub's radius in mm typed as m, and a link of 1 µm: named. Link 1
    // then weighs nothing, so J_h = ½ β m r² = ½ · 5 · 0.2173 kg · (50 m)²
    // and m L² = 0.2173 kg · (2 m)².
    let uniform = std::fs::read_to_string(format!("{root}/problems/paper_uniform.toml")).unwrap();
    // What `modes` of `text` prints to stderr.
    let modes_stderr = |name: &str, text: String| {
        let file = input.path().join(name);
        std::fs::write(&file, text).unwrap();
        let out = run_in(&["modes", file.to_str().unwrap()], tmp.path());
        String::from_utf8_lossy(&out.stderr).into_owned()
    };
    let e = modes_stderr(
        "slips.toml",
        uniform.replace("radius_m = 0.05", "radius_m = 50.0").replacen(
            "diameter_m = 0.01",
            "diameter_m = 1e-6",
            1,
        ),
    );
    assert!(
        e.contains("the hub's inertia (1358 kg·m²) is over a thousand times the links' scale about it (m L² = 0.8692 kg·m²)"),
        "{e}"
    );
    assert!(
        e.contains("link 1 is thinner than a ten-thousandth of its length (d = 1e-6 m, L = 1 m)"),
        "{e}"
    );
    // A 2.5 kg payload typed in grams: 2500 kg at the tip of 0.2 kg links.
    let grams = uniform.replace("[payload]\nmass_ratio = 0.02", "[payload]\nmass_kg = 2500.0");
    assert!(grams.contains("mass_kg = 2500.0"));
    let e = modes_stderr("grams.toml", grams);
    assert!(
        e.contains("the payload weighs 2500 kg, more than a tonne: a unit slip (g typed as kg)?"),
        "{e}"
    );
    // Units slipped on the modulus (GPa typed as Pa) and the density
    // (g/cm³ as kg/m³) of link 2: legal, computed, and named. The seed's
    // own link 1 (69 GPa, 2766.7 kg/m³) gives neither warning.
    let mut slipped = std::fs::read_to_string(format!("{root}/problems/paper_uniform.toml")).unwrap();
    for (from, to) in [
        ("youngs_modulus_pa = 69.0e9", "youngs_modulus_pa = 69.0"),
        ("density_kg_m3 = 2766.7", "density_kg_m3 = 2.7667"),
    ] {
        let at = slipped.rfind(from).unwrap();
        slipped.replace_range(at..at + from.len(), to);
    }
    let file = input.path().join("slipped.toml");
    std::fs::write(&file, slipped).unwrap();
    let out = run_in(&["modes", file.to_str().unwrap()], tmp.path());
    assert!(out.status.success());
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(
        e.contains(
            "link 2: youngs_modulus_pa = 69 Pa is outside the range of engineering materials (1e5 to 2e12 Pa"
        ),
        "{e}"
    );
    assert!(
        e.contains("link 2: density_kg_m3 = 2.7667 kg/m³ is outside the range of structural solids (100 to 25000 kg/m³"),
        "{e}"
    );
    assert!(!e.contains("link 1:"), "{e}");
    let coarse = std::fs::read_to_string(format!("{root}/problems/paper_sine.toml"))
        .unwrap()
        .replace("time_step_s = 1.0e-4", "time_step_s = 4.0e-3");
    let file = input.path().join("coarse.toml");
    std::fs::write(&file, coarse).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let out = run_in(&["simulate", file.to_str().unwrap(), "--json"], tmp.path());
    assert!(out.status.success());
    let s: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let warnings = s["warnings"].to_string();
    assert!(warnings.contains("12.7 steps per period"), "{warnings}");
    let f1 = s["frequencies_hz"][0].as_f64().unwrap();
    let dominant = s["response"]["residual"][1]["dominant_hz"].as_f64().unwrap();
    let wdt = std::f64::consts::TAU * f1 * 4e-3;
    let predicted = wdt * wdt / 12.0;
    let seen = f1 / dominant - 1.0;
    assert!(
        (seen - predicted).abs() < 0.05 * predicted,
        "seen {seen}, predicted {predicted}"
    );
}

/// `optimize` with `pareto`: `pareto.csv` has one row per level, masses
/// r × the initial, the r = 1 row the plain optimization's frequency (the
/// summary's), rising with mass; `pareto.svg` is a well-formed figure.
#[test]
fn optimize_writes_the_pareto_front() {
    let tmp = tempfile::tempdir().unwrap();
    let out = run_in(&["optimize", "problems/paper_pareto.toml", "--quiet"], tmp.path());
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_svg(&tmp.path().join("pareto.svg"));
    let csv = std::fs::read_to_string(tmp.path().join("pareto.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some("mass_kg,mass_ratio,fundamental_hz,iterations,termination")
    );
    let rows: Vec<Vec<String>> = lines
        .map(|l| l.splitn(5, ',').map(String::from).collect())
        .collect();
    assert_eq!(rows.len(), 9);
    let s = summary(tmp.path());
    let o = &s["optimization"];
    let f_opt = o["optimized_fundamental_hz"].as_f64().unwrap();
    let m0: f64 = o["initial_mass_kg"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .sum();
    let num = |r: &Vec<String>, i: usize| r[i].parse::<f64>().unwrap();
    for (i, r) in rows.iter().enumerate() {
        let ratio = 0.6 + 0.1 * i as f64;
        assert!((num(r, 1) - ratio).abs() < 1e-12, "ratio {}", r[1]);
        assert!((num(r, 0) - ratio * m0).abs() < 1e-9, "mass {}", r[0]);
        assert!(r[4].starts_with("Solver converged"), "{}", r[4]);
    }
    assert!(
        (num(&rows[4], 2) - f_opt).abs() < 1e-9 * f_opt,
        "r = 1: {} vs {f_opt}",
        rows[4][2]
    );
    assert!(rows.windows(2).all(|w| num(&w[1], 2) > num(&w[0], 2)));
    assert_eq!(s["pareto"].as_array().unwrap().len(), 9);
}

/// `objective = "min-mass"` end to end: the seed arm reaches 25 Hz at less
/// mass than it has (the mass split free); the tube arm in a vertical
/// plane meets both its frequency target and its sag limit, and
/// `flexarm static` on its `optimized.toml` (an independent path: the
/// written design, the static command) finds the same sag; a target out
/// of reach is exit 1 with its reason and the closest design written.
#[test]
fn min_mass_designs_meet_their_requirements_end_to_end() {
    let tmp = tempfile::tempdir().unwrap();
    let out = run_in(
        &["optimize", "problems/min_mass_25hz.toml", "--json"],
        &tmp.path().join("a"),
    );
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let s: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let o = &s["optimization"];
    assert_eq!(o["objective"], "min-mass");
    assert_eq!(o["fundamental_min_hz"].as_f64(), Some(25.0));
    assert!(o["optimized_fundamental_hz"].as_f64().unwrap() >= 25.0 * (1.0 - 1e-6));
    let total = |o: &serde_json::Value, k: &str| {
        o[k].as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .sum::<f64>()
    };
    assert!(total(o, "optimized_mass_kg") < total(o, "initial_mass_kg"));

    let dir = tmp.path().join("b");
    let out = run_in(&["optimize", "problems/tube_arm_min_mass.toml", "--json"], &dir);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let s: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let o = &s["optimization"];
    let w = o["static_tip_deflection_m"]["optimized"].as_f64().unwrap();
    assert!(w.abs() <= 4e-4 * (1.0 + 1e-6), "{w}");
    assert!(o["optimized_fundamental_hz"].as_f64().unwrap() >= 3.0 * (1.0 - 1e-6));
    assert!(total(o, "optimized_mass_kg") < 0.7 * total(o, "initial_mass_kg"));
    let check = run_in(
        &["static", dir.join("optimized.toml").to_str().unwrap(), "--json"],
        &tmp.path().join("c"),
    );
    assert!(
        check.status.success(),
        "{}",
        String::from_utf8_lossy(&check.stderr)
    );
    let st: serde_json::Value = serde_json::from_slice(&check.stdout).unwrap();
    let w_static = st["static"]["tip_deflection_m"][1].as_f64().unwrap();
    assert!((w_static - w).abs() <= 1e-9 * w.abs(), "{w_static} vs {w}");

    let text = crate::problem_text("min_mass_25hz.toml")
        .replace("fundamental_min_hz = 25.0", "fundamental_min_hz = 100.0");
    let file = tmp.path().join("far.toml");
    std::fs::write(&file, text).unwrap();
    let dir = tmp.path().join("d");
    let out = run_in(&["optimize", file.to_str().unwrap()], &dir);
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("fundamental_min_hz = 100 Hz is not reached"),
        "{stderr}"
    );
    let s = summary(&dir);
    assert!(
        s["optimization"]["unmet"]
            .as_str()
            .unwrap()
            .contains("is not reached")
    );
    // The best frequency in plain notation, to 7 significant digits of
    // the one in summary.json.
    let best = stderr
        .split_once("(best ")
        .and_then(|(_, rest)| rest.split_once(" Hz)"))
        .map(|(number, _)| number)
        .unwrap_or_else(|| panic!("{stderr}"));
    assert!(!best.contains('e'), "{best}");
    let f = s["optimization"]["optimized_fundamental_hz"].as_f64().unwrap();
    assert!(
        (best.parse::<f64>().unwrap() / f - 1.0).abs() <= 5e-7,
        "{best} vs {f}"
    );
    // Stopped by the iteration limit (19 iterations converge above), the
    // reason says so: --quiet hides the warning that also does.
    let short = std::fs::read_to_string(&file).unwrap().replace(
        "fundamental_min_hz = 100.0",
        "fundamental_min_hz = 100.0\nmax_iterations = 3",
    );
    std::fs::write(&file, short).unwrap();
    let out = run_in(
        &["optimize", file.to_str().unwrap(), "--quiet"],
        &tmp.path().join("e"),
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("is not reached")
            && stderr.contains("in max_iterations = 3 iterations; more may get closer"),
        "{stderr}"
    );
}

/// Mass-proportional damping α = 300 s⁻¹ overdamps the first mode (ζ₁ =
/// α/2ω₁ = 1.19): the damped modes are the undamped ones from the second
/// on, each with its own natural frequency (|s| = ω for Rayleigh damping)
/// and ζ = α/2ω, in summary.json and in the console's table of damped
/// modes. The ratios used to be printed beside the undamped modes by
/// position, so mode 1 showed mode 2's ζ.
#[test]
fn damped_modes_are_listed_with_their_own_frequencies() {
    let tmp = tempfile::tempdir().unwrap();
    let text = crate::problem_text("paper_sine.toml").replace(
        "rayleigh = { alpha = 0.0, beta = 0.0 }",
        "rayleigh = { alpha = 300.0, beta = 0.0 }",
    );
    assert!(text.contains("alpha = 300.0"));
    let file = tmp.path().join("damped.toml");
    std::fs::write(&file, text).unwrap();
    let dir = tmp.path().join("d");
    let out = run_in(&["modes", file.to_str().unwrap()], &dir);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let s = summary(&dir);
    let numbers = |key: &str| -> Vec<f64> {
        s[key]
            .as_array()
            .unwrap_or_else(|| panic!("{key}"))
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect()
    };
    let (f, omega) = (numbers("frequencies_hz"), numbers("omega_rad_s"));
    let (zeta, natural) = (numbers("damping_ratios"), numbers("damped_natural_hz"));
    let damped = numbers("damped_frequencies_hz");
    assert!(300.0 / (2.0 * omega[0]) > 1.0 && 300.0 / (2.0 * omega[1]) < 1.0);
    assert_eq!((zeta.len(), natural.len(), damped.len()), (6, 6, 6));
    // The first five are the undamped modes 2-6; the sixth lies beyond them.
    for i in 0..5 {
        assert!(
            (natural[i] / f[i + 1] - 1.0).abs() < 1e-9,
            "{i}: {} vs {}",
            natural[i],
            f[i + 1]
        );
        let closed = 300.0 / (2.0 * omega[i + 1]);
        assert!(
            (zeta[i] / closed - 1.0).abs() < 1e-9,
            "{i}: ζ {} vs {closed}",
            zeta[i]
        );
        let fd = f[i + 1] * (1.0 - closed * closed).sqrt();
        assert!((damped[i] / fd - 1.0).abs() < 1e-9, "{i}: {} vs {fd}", damped[i]);
    }
    assert!(natural[5] > f[5]);
    // The console: the undamped table has no damping column; the damped
    // table's first row is the second undamped mode.
    let lines: Vec<&str> = stdout.lines().collect();
    let header = lines
        .iter()
        .position(|l| l.contains("damped_mode"))
        .expect("a damped table");
    assert!(lines[..header].iter().all(|l| !l.contains("damping")), "{stdout}");
    let first: Vec<&str> = lines[header + 1].split_whitespace().collect();
    assert_eq!(first[0], "1", "{stdout}");
    assert!(
        (first[1].parse::<f64>().unwrap() / f[1] - 1.0).abs() < 1e-6,
        "{stdout}"
    );
    assert!(
        (first[3].parse::<f64>().unwrap() / zeta[0] - 1.0).abs() < 1e-3,
        "{stdout}"
    );
}

/// Both models keep moderate deflections in each link's frame (docs/model.md,
/// "Range of the linear model"): a horizontal cantilever whose tip mass
/// sags it by 8 % of its length warns in `static` and in the linear
/// `simulate` (it warned in the nonlinear model only: a 27 % sag at 700 MPa
/// ran silently), with the share of the closed form
/// w = qL⁴/8EI + PL³/3EI to the warning's two digits; at 2 % neither warns.
#[test]
fn a_sag_beyond_moderate_deflections_warns_in_both_models() {
    use std::f64::consts::PI;
    let tmp = tempfile::tempdir().unwrap();
    let (e, rho, d, g): (f64, f64, f64, f64) = (69e9, 2766.7, 0.01, 9.81);
    let ei = e * PI * d.powi(4) / 64.0;
    let q = rho * PI * d * d / 4.0 * g;
    for (tip_kg, warns) in [(0.75, true), (0.12, false)] {
        let share = 100.0 * (q / (8.0 * ei) + tip_kg * g / (3.0 * ei));
        let file = tmp.path().join(format!("sag{tip_kg}.toml"));
        std::fs::write(
            &file,
            format!(
                "[[links]]\nlength_m = 1.0\nelements = 10\nyoungs_modulus_pa = {e:e}\ndensity_kg_m3 = {rho}\n\
                 diameter_m = {d}\n[hub]\nclamped = true\n[payload]\nmass_kg = {tip_kg}\n\
                 [gravity]\nacceleration_m_s2 = {g}\n[simulation]\nend_time_s = 0.05\n"
            ),
        )
        .unwrap();
        for command in ["static", "simulate"] {
            let dir = tmp.path().join(format!("{command}{tip_kg}"));
            let out = run_in(&[command, file.to_str().unwrap()], &dir);
            assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
            let warnings = summary(&dir)["warnings"].to_string();
            let found = warnings
                .split("tip 1 deflects by ")
                .nth(1)
                .and_then(|w| w.split(" %").next())
                .and_then(|w| w.parse::<f64>().ok());
            match found {
                Some(pct) => {
                    assert!(warns, "{command}, {share:.2} %: {warnings}");
                    assert!((pct / share - 1.0).abs() < 0.01, "{command}: {pct} vs {share}");
                }
                None => assert!(!warns, "{command}, {share:.2} %: {warnings}"),
            }
        }
    }
}

/// A raised arm (4° short of upright) whose servo is weaker than its
/// weight's moment has no stable equilibrium: `modes`, `static` and the
/// linear `simulate` say so (they reported a stable mode and a sag), and
/// the nonlinear model finds no equilibrium to start from (exit 1).
#[test]
fn an_arm_its_servo_cannot_hold_upright_is_named_unstable() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("upright.toml");
    let text = "pose_rad = [1.5]\n[[links]]\nlength_m = 1.0\nelements = 8\n\
                youngs_modulus_pa = 69e9\ndensity_kg_m3 = 2766.7\ndiameter_m = 0.02\n[hub]\n\
                inertia_kg_m2 = 0.1\n[payload]\nmass_kg = 0.5\n[[drives]]\nkind = \"servo\"\n\
                stiffness_nm_rad = 2.0\n[gravity]\nacceleration_m_s2 = 9.81\n[simulation]\nend_time_s = 0.05\n";
    std::fs::write(&file, text).unwrap();
    for command in ["modes", "static", "simulate"] {
        let dir = tmp.path().join(command);
        let out = run_in(&[command, file.to_str().unwrap()], &dir);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let warnings = summary(&dir)["warnings"].to_string();
        assert!(
            warnings.contains("under gravity the pose is no stable equilibrium"),
            "{command}: {warnings}"
        );
    }
    let nonlinear = tmp.path().join("nonlinear.toml");
    std::fs::write(&nonlinear, format!("{text}model = \"nonlinear\"\n")).unwrap();
    let out = run_in(&["simulate", nonlinear.to_str().unwrap()], &tmp.path().join("nl"));
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The frequency the weight's stiffness gives (the warning's "to … Hz",
/// Rayleigh–Ritz on the Hessian of the weight's potential) against an
/// independent measure: the nonlinear model's small vibration (a 1e-3 N·m
/// hub pulse) of a two-link arm held upright by its servos, 11.7 % below
/// the linear model's f₁. Tip 1's dominant residual frequency over 19.8 s
/// carries the Hann window's bias (~1e-4) and Newmark's period error
/// ((ωΔt)²/12 = 1.3e-5); measured 2e-5 apart.
#[test]
fn the_weight_stiffness_frequency_is_the_nonlinear_models_small_vibration() {
    const FREQUENCY_TOL: f64 = 5e-4;
    let tmp = tempfile::tempdir().unwrap();
    let link = |l: f64, d: f64| {
        format!(
            "[[links]]\nlength_m = {l}\nelements = 6\nyoungs_modulus_pa = 69e9\ndensity_kg_m3 = 2766.7\ndiameter_m = {d}\n"
        )
    };
    let servo = |k: f64| format!("[[drives]]\nkind = \"servo\"\nstiffness_nm_rad = {k}\n");
    let text = format!(
        "pose_rad = [1.5707963267948966, 0.0]\n{}{}[hub]\ninertia_kg_m2 = 0.01\n[[joints]]\nmass_kg = 0.2\n\
         [payload]\nmass_kg = 0.5\n{}{}[[torques]]\nprofile = \"sine\"\namplitude_nm = 0.001\nduration_s = 0.2\n\
         [[torques]]\nprofile = \"none\"\n[gravity]\nacceleration_m_s2 = 9.81\n[simulation]\nmodel = \"nonlinear\"\n\
         end_time_s = 20.0\ntime_step_s = 0.002\n",
        link(0.6, 0.02),
        link(0.5, 0.015),
        servo(60.0),
        servo(30.0)
    );
    let file = tmp.path().join("upright.toml");
    std::fs::write(&file, text).unwrap();
    let dir = tmp.path().join("out");
    let out = run_in(&["simulate", file.to_str().unwrap()], &dir);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let s = summary(&dir);
    let warnings = s["warnings"].to_string();
    let estimate: f64 = warnings
        .split("changes the fundamental frequency by -11.7 % (to ")
        .nth(1)
        .and_then(|w| w.split(" Hz").next())
        .and_then(|w| w.parse().ok())
        .unwrap_or_else(|| panic!("{warnings}"));
    let measured = s["response"]["residual"][0]["dominant_hz"].as_f64().unwrap();
    assert!(
        (measured / estimate - 1.0).abs() < FREQUENCY_TOL,
        "{measured} vs {estimate}"
    );
}

/// The residual's dominant frequency on the shipped tube arms
/// (docs/results.md). Held at its equilibrium under gravity,
/// `tube_arm_vertical`'s residual is roundoff (1e-10 of its sag): no
/// frequency, and no warning to reduce the step (it reported 494 Hz, near
/// the Nyquist frequency, with that warning). `tube_arm`'s residual (servo
/// hub, ζ₁ = 0.37) dies out in the window, and its frequency is its first
/// damped mode's (it was null: the Hann window weighted the decay by its
/// quiet middle): a decay A e^{−ζωt} cos(ω_d t + φ) peaks between
/// ω√(1 − 2ζ²) (φ = π/2) and ω (the bound over every phase).
#[test]
fn a_residual_that_is_roundoff_has_no_frequency_and_a_free_decay_has_its_modes() {
    let tmp = tempfile::tempdir().unwrap();
    let simulate = |problem: &str| {
        let out = tmp.path().join(problem);
        let o = flexarm(&[
            "simulate",
            &format!("problems/{problem}.toml"),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        (String::from_utf8_lossy(&o.stderr).into_owned(), summary(&out))
    };
    let (stderr, s) = simulate("tube_arm_vertical");
    assert!(!stderr.contains("steps per period"), "{stderr}");
    let r = &s["response"];
    let sag = r["peak_tip_m"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w.as_f64().unwrap().abs())
        .fold(0.0, f64::max);
    for tip in r["residual"].as_array().unwrap() {
        assert!(
            tip["peak_m"].as_f64().unwrap() < flexarm::analysis::RESIDUAL_NOISE * sag,
            "{tip}"
        );
        assert!(tip["dominant_hz"].is_null(), "{tip}");
    }
    assert!(s.get("warnings").is_none(), "{:?}", s["warnings"]);

    let (_, s) = simulate("tube_arm");
    let (f, zeta) = (
        s["damped_natural_hz"][0].as_f64().unwrap(),
        s["damping_ratios"][0].as_f64().unwrap(),
    );
    assert!(zeta > 0.3, "a heavily damped first mode: {zeta}");
    for tip in s["response"]["residual"].as_array().unwrap() {
        let dominant = tip["dominant_hz"].as_f64().unwrap_or_else(|| panic!("{tip}"));
        assert!(
            f * (1.0 - 2.0 * zeta * zeta).sqrt() <= dominant && dominant <= f,
            "{dominant} Hz, mode 1 at {f} Hz"
        );
    }
}

/// After a large move under gravity the nonlinear model's residual
/// vibration is measured about the equilibrium the arm settles to, not
/// about its start: the move changes how the weight bends the links.
/// `tube_arm_vertical_move` with stiffness-proportional damping
/// (β_R = 0.01 s) run to 4 s ends at rest where the same arm, posed at the
/// moves' final angles, starts (its static equilibrium): to 1e-9 of the
/// sag (measured 3e-13). Both tips then settle into a 1 µm band, and the
/// residual's rms is below a fifth of the change of sag (measured 0.007
/// and 0.05). About the start (as before), tip 1 kept the 1.15 mm change
/// of its sag as a "residual" and neither tip settled. The same with
/// trapezoidal moves, whose θ̈_ref at their last corner is the mean of its
/// sides: the equilibrium is taken at the inputs of the run's end (taken
/// at the excitation's end, that θ̈_ref's feed-forward moved it out of the
/// band, and tip 1 did not settle).
#[test]
fn after_a_large_move_under_gravity_the_residual_is_about_the_equilibrium_it_settles_to() {
    let tmp = tempfile::tempdir().unwrap();
    let damped = crate::problem_text("tube_arm_vertical_move.toml")
        .replace("end_time_s = 2.0", "end_time_s = 4.0\nrayleigh = { beta = 0.01 }")
        .replace("[gravity]", "[metrics]\nsettle_band_m = 1.0e-6\n\n[gravity]");
    let posed = damped
        .replace(
            "name = \"tube-arm-vertical-move\"",
            "name = \"posed\"\npose_rad = [1.2, -1.5]",
        )
        .replace(
            "move = { angle_rad = 1.2, duration_s = 1.0, shape = \"cycloidal\" }\n",
            "",
        )
        .replace(
            "move = { angle_rad = -1.5, duration_s = 1.0, shape = \"cycloidal\" }\n",
            "",
        );
    assert!(!posed.contains("move ="));
    let rows = |dir: &Path| -> Vec<Vec<f64>> {
        std::fs::read_to_string(dir.join("response.csv"))
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
            .collect()
    };
    let held = crate::run_problem("simulate", tmp.path(), "posed", &posed);
    let equilibrium = &rows(&held)[0];
    for shape in ["cycloidal", "trapezoidal"] {
        let moving = damped.replace("\"cycloidal\"", &format!("\"{shape}\""));
        let moved = crate::run_problem("simulate", tmp.path(), shape, &moving);
        let history = rows(&moved);
        let (start, end) = (&history[0], history.last().unwrap());
        let s = summary(&moved);
        for k in 0..2 {
            // Columns: t, θ₁, θ₂, tip 1, tip 2.
            let (w0, w, eq) = (start[3 + k], end[3 + k], equilibrium[3 + k]);
            assert!(
                (w - eq).abs() < 1e-9 * eq.abs(),
                "{shape}, tip {}: ends at {w} m, posed equilibrium {eq} m",
                k + 1
            );
            let residual = &s["response"]["residual"][k];
            assert!(
                residual["settled"].as_bool().unwrap(),
                "{shape}, tip {}: {residual}",
                k + 1
            );
            let rms = residual["rms_m"].as_f64().unwrap();
            assert!(
                rms < 0.2 * (w - w0).abs(),
                "{shape}, tip {}: rms {rms} m, sag change {} m",
                k + 1,
                w - w0
            );
        }
    }
}

/// A servo far too soft to hold its link upright (0.01 N·m/rad against a
/// weight moment of 1.2 N·m) raises it there with feed-forward: the
/// start, horizontal, is an equilibrium (the weight's moment does not
/// change with the angle there), the upright end is none that the relaxed
/// iterations find. The run goes on, and a warning says its residual is
/// measured about the start.
#[test]
fn a_move_to_a_pose_the_servo_cannot_hold_warns_where_its_residual_is_measured() {
    let tmp = tempfile::tempdir().unwrap();
    let text = r#"name = "upright"
[[links]]
length_m = 1.0
elements = 6
youngs_modulus_pa = 69.0e9
density_kg_m3 = 2700.0
diameter_m = 0.03
section = { tube_wall_m = 0.001 }
[hub]
inertia_kg_m2 = 0.01
[[drives]]
kind = "servo"
stiffness_nm_rad = 0.01
damping_nms_rad = 0.5
move = { angle_rad = 1.5707963267948966, duration_s = 1.0, shape = "cycloidal" }
feedforward = "rigid"
[gravity]
acceleration_m_s2 = 9.81
[simulation]
model = "nonlinear"
end_time_s = 1.5
time_step_s = 1.0e-3
"#;
    let out = crate::run_problem("simulate", tmp.path(), "upright", text);
    let warnings = summary(&out)["warnings"].to_string();
    assert!(
        warnings.contains(
            "no static equilibrium under gravity was found at the inputs after t = 1 s (the moves' final angles, the torques ended): the residual vibration and settling are measured about the start's"
        ),
        "{warnings}"
    );
}

/// `optimize` reports the warnings of its comparison runs, each naming
/// its design: exactly what `simulate` gives for the problem file (the
/// initial design) and for the `optimized.toml` it writes. The seed's
/// sine torques swing θ₂ outside the linear model's range in both (they
/// were dropped: `simulate` warned, `optimize` on the same file did not).
#[test]
fn optimize_reports_the_comparison_runs_warnings_as_simulate_gives_them() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = |name: &str| tmp.path().join(name);
    let run = |args: &[&str]| {
        let o = flexarm(args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    run(&[
        "optimize",
        "problems/paper_optimize.toml",
        "--out",
        dir("opt").to_str().unwrap(),
        "--quiet",
    ]);
    let optimized = dir("opt").join("optimized.toml");
    run(&[
        "simulate",
        "problems/paper_optimize.toml",
        "--out",
        dir("initial").to_str().unwrap(),
        "--quiet",
    ]);
    run(&[
        "simulate",
        optimized.to_str().unwrap(),
        "--out",
        dir("final").to_str().unwrap(),
        "--quiet",
    ]);
    let warnings = |name: &str| -> Vec<String> {
        summary(&dir(name))["warnings"]
            .as_array()
            .map_or(Vec::new(), |w| {
                w.iter().map(|v| v.as_str().unwrap().to_string()).collect()
            })
    };
    let (initial, fin) = (warnings("initial"), warnings("final"));
    assert!(
        !initial.is_empty() && !fin.is_empty(),
        "the seed's sine run leaves the linear range"
    );
    let expected: Vec<String> = initial
        .iter()
        .map(|w| {
            let design = if fin.contains(w) {
                "both designs"
            } else {
                "initial design"
            };
            format!("{design}: {w}")
        })
        .chain(
            fin.iter()
                .filter(|w| !initial.contains(w))
                .map(|w| format!("optimized design: {w}")),
        )
        .collect();
    let reported = warnings("opt");
    assert!(
        reported.ends_with(&expected),
        "optimize: {reported:#?}\nsimulate: {expected:#?}"
    );
}
