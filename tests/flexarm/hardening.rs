//! Regressions from the review and the adversarial run: every error path
//! ends in one clear message and the right exit code, nothing half-written,
//! no panic; the results folder holds one run's files; the library refuses
//! what it cannot build.

use std::io::Read;
use std::path::Path;
use std::process::{Command, Output, Stdio};

use flexarm::analysis::{
    Actuation, Loads, ModalBasis, ModalError, Move, MoveShape, Simulation, SimulationError, TorqueProfile,
    simulate, simulate_driven,
};
use flexarm::model::{Arm, ArmError, Drive, Hub, Link, LumpedBody, Model};
use flexarm::optimize::{OptimizationSettings, OptimizeError, Parametrization, optimize};
use flexarm::problem::{InputError, Problem};

use crate::optimize::settings;

const LINK: &str = "[[links]]\nlength_m = 1.0\nelements = 10\nyoungs_modulus_pa = 69.0e9\ndensity_kg_m3 = 2766.7\ndiameter_m = 0.01\n";

fn run(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_flexarm"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the binary runs")
}

/// Writes `text` as `name` in `dir` and runs `command` on it into `out/`.
fn run_text(dir: &Path, name: &str, text: &str, command: &str) -> Output {
    std::fs::write(dir.join(name), text).unwrap();
    run(dir, &[command, name, "--out", "out", "--quiet"])
}

/// The located error of problem text `text` (as file `p.toml`).
fn refused(text: &str) -> InputError {
    Problem::parse(Path::new("p.toml"), text).unwrap_err()
}

/// The arm of [`LINK`], for arms edited in code.
fn seed_link_arm() -> Arm {
    Problem::parse(Path::new("p.toml"), LINK).unwrap().arm
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Nothing but `keep` in `dir`: no results folder, no staging leftovers.
fn assert_only(dir: &Path, keep: &[&str]) {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, keep, "left in {}", dir.display());
}

#[test]
fn issue_each_cause_is_printed_once() {
    let tmp = tempfile::tempdir().unwrap();
    let o = run(tmp.path(), &["modes", "missing.toml"]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert_eq!(e.matches("No such file or directory").count(), 1, "{e}");
    std::fs::write(tmp.path().join("p.toml"), LINK).unwrap();
    std::fs::write(tmp.path().join("taken"), "a file").unwrap();
    let o = run(tmp.path(), &["modes", "p.toml", "--out", "taken"]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(stderr(&o).trim_end(), "error: taken exists and is not a folder");
}

/// Regression: `--json | head -c 10` panicked on the closed pipe.
#[test]
fn issue_a_closed_stdout_is_a_clean_exit() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("p.toml"), LINK).unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_flexarm"))
        .args(["simulate", "p.toml", "--json", "--out", "out"])
        .current_dir(tmp.path())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let mut err = String::new();
    child.stderr.take().unwrap().read_to_string(&mut err).unwrap();
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(0), "{err}");
    assert!(err.is_empty(), "{err}");
}

#[test]
fn help_of_help_and_the_generated_references() {
    let tmp = tempfile::tempdir().unwrap();
    for args in [
        &["help", "--help"][..],
        &["help", "simulate"],
        &["man"],
        &["completions", "bash"],
    ] {
        let o = run(tmp.path(), args);
        assert_eq!(o.status.code(), Some(0), "{args:?}: {}", stderr(&o));
        assert!(!o.stdout.is_empty(), "{args:?}");
    }
    let man = String::from_utf8(run(tmp.path(), &["man"]).stdout).unwrap();
    assert!(man.contains(".TH flexarm") && man.contains("simulate"));
    let bash = String::from_utf8(run(tmp.path(), &["completions", "bash"]).stdout).unwrap();
    assert!(bash.contains("optimize") && bash.contains("--require-gain"));
    assert_eq!(run(tmp.path(), &["help", "nonsense"]).status.code(), Some(2));
}

/// Regression (adversarial run): results that overflow were reported as
/// success. Each is now exit 1, one message, nothing written.
#[test]
fn issue_non_finite_results_are_exit_1_with_nothing_written() {
    let sine = "[[torques]]\nprofile = \"sine\"\namplitude_nm = 0.2\n";
    // E = 1e308 on the 10 mm rod is computed exactly (f₁ = 1.17e150 Hz,
    // the √E scaling of the seed link); on a 1 m rod EI overflows, which
    // the input check now refuses (exit 2, located) before any run.
    let tmp = tempfile::tempdir().unwrap();
    let overflowing = LINK
        .replace("69.0e9", "1e308")
        .replace("diameter_m = 0.01", "diameter_m = 1.0");
    let o = run_text(tmp.path(), "p.toml", &overflowing, "modes");
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("links[1]: gives a bending stiffness EI of inf"),
        "{}",
        stderr(&o)
    );
    assert_only(tmp.path(), &["p.toml"]);
    let cases = [
        (
            "stiffness damping",
            format!("{LINK}{sine}[simulation]\nrayleigh = {{ beta = 1e300 }}\n"),
            "simulate",
        ),
        (
            "modulus, sparse path",
            LINK.replace("69.0e9", "1e300")
                .replace("elements = 10", "elements = 200"),
            "modes",
        ),
    ];
    for (what, text, command) in cases {
        let tmp = tempfile::tempdir().unwrap();
        let o = run_text(tmp.path(), "p.toml", &text, command);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{what}: {e}");
        assert!(e.contains("not finite") && e.lines().count() == 1, "{what}: {e}");
        assert_only(tmp.path(), &["p.toml"]);
    }
}

/// Regression (adversarial run): `rayleigh = { alpha = 1e9 }` ran forever:
/// the damped modes' Schur iteration had no limit. Proportional damping is
/// now solved mode by mode in closed form (on the seed arm every mode is
/// then overdamped: no damping ratios), and the Schur form that servo
/// dampers need stops at its limit, which makes the damping ratios a
/// warning, not a failure of the run.
#[test]
fn issue_extreme_damping_ends() {
    let servo_hold =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/problems/servo_hold.toml")).unwrap();
    let cases = [
        (
            "mass damping",
            format!("{LINK}{LINK}[simulation]\nrayleigh = {{ alpha = 1e9 }}\n"),
            false,
        ),
        (
            "mass damping on servos",
            servo_hold.replace("[simulation]", "[simulation]\nrayleigh = { alpha = 1e8 }"),
            true,
        ),
    ];
    for (what, text, warned) in cases {
        let tmp = tempfile::tempdir().unwrap();
        std::fs::write(tmp.path().join("p.toml"), &text).unwrap();
        let mut child = Command::new(env!("CARGO_BIN_EXE_flexarm"))
            .args(["modes", "p.toml", "--out", "out", "--quiet"])
            .current_dir(tmp.path())
            .spawn()
            .unwrap();
        let start = std::time::Instant::now();
        let status = loop {
            if let Some(status) = child.try_wait().unwrap() {
                break status;
            }
            if start.elapsed().as_secs() > 120 {
                child.kill().unwrap();
                panic!("{what}: still running after 120 s");
            }
            std::thread::sleep(std::time::Duration::from_millis(20));
        };
        assert_eq!(status.code(), Some(0), "{what}");
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(tmp.path().join("out/summary.json")).unwrap())
                .unwrap();
        let warnings = summary["warnings"].to_string();
        assert_eq!(
            warnings.contains("damping ratios are not reported"),
            warned,
            "{what}: {warnings}"
        );
        if !warned {
            assert_eq!(summary["damping_ratios"], serde_json::json!([]), "{what}");
        }
    }
}

/// Regression (adversarial run): `hub.radius_m = 1e308` gave NaN
/// results with exit 0. The inertia it implies overflows: a located error.
#[test]
fn issue_overflowing_derived_inputs_are_located_errors() {
    let text = format!("{LINK}[hub]\nmass_ratio = 5.0\nradius_m = 1e308\n");
    let e = refused(&text);
    assert_eq!(
        e.to_string().lines().next().unwrap(),
        "p.toml:9:12: hub.radius_m: gives a hub inertia ½ m r² of inf kg·m², beyond double precision"
    );
    let text = LINK.replace("diameter_m = 0.01", "diameter_m = 1e200");
    let e = refused(&text);
    assert_eq!(e.message, "has a mass of inf kg, beyond double precision");
    // Underflows: M singular (d² → 0) or EI subnormal (d⁴, or a tiny E),
    // which modal analysis met as "the rigid mass is not positive definite".
    for (from, to, what) in [
        (
            "diameter_m = 0.01",
            "diameter_m = 1e-300",
            "a mass per length of 0 kg/m at d = 1e-300 m",
        ),
        (
            "diameter_m = 0.01",
            "diameter_m = 1e-80",
            "a bending stiffness EI of 3.38699187247e-311 N·m² at d = 1e-80 m",
        ),
        (
            "youngs_modulus_pa = 69.0e9",
            "youngs_modulus_pa = 1e-300",
            "a bending stiffness EI of 4.90873852123406e-310 N·m² at d = 0.01 m",
        ),
    ] {
        let text = LINK.replace(from, to);
        let e = refused(&text);
        assert_eq!((e.line, e.key.as_str()), (1, "links[1]"), "{to}");
        assert_eq!(
            e.message,
            format!(
                "gives {what}, outside the normal range of double precision (2.2e-308 to 1.8e308): use other units"
            )
        );
        // The same arm built in code is refused by the library alike.
        let mut arm = seed_link_arm();
        let link = &mut arm.links[0];
        match to.split_once(" = ").unwrap() {
            ("diameter_m", d) => link.diameters_m.iter_mut().for_each(|x| *x = d.parse().unwrap()),
            (_, e) => link.youngs_modulus_pa = e.parse().unwrap(),
        }
        let e = Model::try_new(arm).unwrap_err();
        assert_eq!(
            e.to_string(),
            format!(
                "link 1: gives {what}, outside the normal range of double precision (2.2e-308 to 1.8e308): use other units"
            )
        );
    }
    // Lengths whose powers leave the range: modal analysis failed on them
    // (exit 1, "not finite" or "K + inf·M is not positive definite").
    for (length, scale) in [
        ("1e-300", "EI/h³ (element stiffness) = inf"),
        ("1e-100", "EI/(ρA·h⁴) (highest frequency², 1/s²) = inf"),
        ("1e200", "EI/h³ (element stiffness) = 0"),
        ("3e77", "EI/(ρA·L⁴) (lowest frequency², 1/s²) = 0"),
    ] {
        let text = LINK.replace("length_m = 1.0", &format!("length_m = {length}"));
        let e = refused(&text);
        assert_eq!(
            (e.key.as_str(), e.message.as_str()),
            (
                "links[1]",
                format!("gives {scale}, outside the normal range of double precision (2.2e-308 to 1.8e308): use other units").as_str()
            ),
            "length_m = {length}"
        );
    }
    // The seed arm's scales, and those of a 1 mm link of 2000 elements, are far inside.
    Problem::parse(Path::new("p.toml"), LINK).unwrap();
    let fine = LINK
        .replace("length_m = 1.0", "length_m = 1e-3")
        .replace("elements = 10", "elements = 2000");
    Problem::parse(
        Path::new("p.toml"),
        &fine.replace("diameter_m = 0.01", "diameter_m = 1e-5"),
    )
    .unwrap();
}

/// Regression (a mutation run): numbers in messages were printed with
/// Rust's `{}`, which never uses an exponent: `length_m = -1e300` gave a
/// 302-character "got -1000…". Each number now reads as typed.
#[test]
fn issue_numbers_in_messages_read_as_typed() {
    let parse_error = |from: &str, to: &str| {
        let text = LINK.replace(from, to);
        assert_ne!(text, LINK, "{from} is in the link");
        refused(&text).message
    };
    assert_eq!(
        parse_error("length_m = 1.0", "length_m = -1e300"),
        "must be > 0, got -1e300"
    );
    assert_eq!(
        parse_error("elements = 10", "elements = 1e300"),
        "invalid type: float `1e300`, expected a whole number"
    );
    let text = format!("{LINK}[simulation]\nend_time_s = 1e-300\n");
    let e = refused(&text);
    assert!(
        e.message
            .starts_with("must be ≥ the time step 0.001 s, got 1e-300; "),
        "{}",
        e.message
    );
    // A range's bounds and an arm built in code.
    let text = format!("{LINK}[simulation]\nnewmark = {{ beta = 1e300, gamma = 0.5 }}\n");
    let e = refused(&text);
    assert!(e.message.ends_with("got 1e300"), "{}", e.message);
    let text = format!("{LINK}[simulation]\nend_time_s = 4.0\ntime_step_s = 5.0\n");
    let e = refused(&text);
    assert_eq!(e.message, "must be in [1e-9, 4], got 5");
    let mut arm = seed_link_arm();
    arm.links[0].length_m = -2.5e-300;
    let e = Model::try_new(arm).unwrap_err();
    assert!(e.to_string().ends_with("got -2.5e-300"), "{e}");
}

/// Regression (a mutation run): one link at E = 1e30 (the other at 69 GPa)
/// is beyond double precision, and the eigensolver's checks refuse it with
/// exit 1 ("a mode was missed"): the message now names the implausible
/// input that likely explains it.
#[test]
fn issue_a_failed_modal_analysis_names_the_implausible_input() {
    let tmp = tempfile::tempdir().unwrap();
    let text = format!("{LINK}{}", LINK.replace("69.0e9", "1e30"));
    let o = run_text(
        tmp.path(),
        "p.toml",
        &format!("{text}[[joints]]\nmass_ratio = 0.01\n"),
        "modes",
    );
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(
        e.starts_with(
            "error: modal analysis failed, perhaps because link 2: youngs_modulus_pa = 1e30 Pa is outside the range of engineering materials"
        ),
        "{e}"
    );
    assert_eq!(e.lines().count(), 1, "{e}");
    assert_only(tmp.path(), &["p.toml"]);
    // The same arm optimized: the optimization's modal analysis fails, and
    // names the input too.
    let o = run_text(
        tmp.path(),
        "p.toml",
        &format!(
            "{text}[[joints]]\nmass_ratio = 0.01\n[optimization]\nlinks = [1, 2]\ndiameter_min_m = 0.005\ndiameter_max_m = 0.02\n"
        ),
        "optimize",
    );
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(
        e.starts_with(
            "error: optimization failed: modal analysis failed, perhaps because link 2: youngs_modulus_pa = 1e30 Pa"
        ),
        "{e}"
    );
    assert_only(tmp.path(), &["p.toml"]);
}

/// Regression (a mutation run): link 1 at d = 4.6e18 m (4.6e40 kg, and a
/// payload of 2 % of that at the tip of a 0.2 kg link 2) puts M beyond
/// double precision. `simulate`'s dense solve returned a rigid motion as
/// elastic mode 1 at 0 Hz, with exit 0; an elastic eigenvalue must be
/// positive, so the run now fails and names the implausible input.
#[test]
fn issue_an_elastic_mode_at_zero_frequency_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let sine = "[[torques]]\nprofile = \"sine\"\namplitude_nm = 0.2\nduration_s = 0.1\n";
    let text = format!(
        "{}{LINK}[hub]\nmass_ratio = 5.0\nradius_m = 0.05\n[[joints]]\nmass_ratio = 0.01\n[payload]\nmass_ratio = 0.02\n\
         {sine}{sine}[simulation]\nend_time_s = 0.2\n",
        LINK.replace("diameter_m = 0.01", "diameter_m = 4611686018427387904")
    );
    let o = run_text(tmp.path(), "p.toml", &text, "simulate");
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(
        e.starts_with("error: modal analysis failed, perhaps because link 1 weighs"),
        "{e}"
    );
    assert!(
        e.contains("mode 1 has eigenvalue 0 ≤ 0: double precision cannot tell it from a rigid motion"),
        "{e}"
    );
    assert_only(tmp.path(), &["p.toml"]);
}

/// Regression (adversarial run): `rayleigh = { alpha = 1e308 }` with
/// short sine torques panicked in report/plot.rs, leaving a partial
/// folder. It now either succeeds with finite numbers or fails cleanly.
#[test]
fn issue_huge_mass_damping_neither_panics_nor_leaves_half_a_result() {
    let tmp = tempfile::tempdir().unwrap();
    let sine = "[[torques]]\nprofile = \"sine\"\namplitude_nm = 0.2\nduration_s = 0.25\n";
    let text = format!("{LINK}{LINK}{sine}{sine}[simulation]\nrayleigh = {{ alpha = 1e308 }}\n");
    let o = run_text(tmp.path(), "p.toml", &text, "simulate");
    assert!(!stderr(&o).contains("panicked"));
    match o.status.code() {
        Some(0) => {
            for f in ["summary.json", "response.csv", "response.svg", "modes.csv"] {
                assert!(tmp.path().join("out").join(f).is_file(), "{f}");
            }
            let svg = std::fs::read_to_string(tmp.path().join("out/response.svg")).unwrap();
            crate::figures::assert_figure(&svg, "alpha = 1e308");
        }
        Some(1) => assert_only(tmp.path(), &["p.toml"]),
        other => panic!("exit {other:?}: {}", stderr(&o)),
    }
}

/// Regression: with the default time step the step-count cap was skipped
/// (1e9 s allocated 8 TB, 1e308 s never ended, 1e-6 s ran past the end).
#[test]
fn issue_the_default_time_step_is_checked_like_an_explicit_one() {
    for (end, expect) in [
        ("1e9", "gives 1.000e12 steps"),
        ("1e308", "gives inf steps"),
        ("1e-6", "must be ≥ the time step 0.001 s"),
    ] {
        let text = format!("{LINK}[simulation]\nend_time_s = {end}\n");
        let e = refused(&text);
        assert_eq!(
            e.key,
            "simulation.end_time_s (with the default simulation.time_step_s = 0.001)"
        );
        assert_eq!((e.line, e.column), (8, 14), "{end}");
        assert!(e.message.contains(expect), "{end}: {}", e.message);
    }
}

/// Regression: a file named `...toml` without `name` wrote into the current
/// folder (its stem `..`); over-long names failed only after the run.
#[test]
fn issue_names_and_folder_names_are_checked_before_any_run() {
    let e = Problem::parse(Path::new("dir/...toml"), LINK).unwrap_err();
    assert_eq!(e.key, "name");
    assert!(
        e.message
            .starts_with("is not set and the file name \"..\" is not a valid default"),
        "{}",
        e.message
    );
    let long = "a".repeat(256);
    let e = refused(&format!("name = \"{long}\"\n{LINK}"));
    assert_eq!(
        e.message,
        "must be at most 200 characters (a folder name), got 256"
    );
    let value = "x".repeat(260);
    let text = format!("{LINK}[sweep]\nparameter = \"description\"\nvalues = [\"{value}\"]\n");
    let e = refused(&text);
    assert_eq!(e.key, "sweep.values[1]");
    assert!(
        e.message.contains("263 bytes long; at most 255 allowed"),
        "{}",
        e.message
    );
}

/// Limits that keep a run within the machine, each refused with a located
/// message before anything is allocated.
#[test]
fn issue_inputs_beyond_the_machine_are_refused_up_front() {
    let twenty: String = (0..20)
        .map(|_| LINK.replace("elements = 10", "elements = 100000"))
        .collect();
    let e = refused(&twenty);
    assert_eq!(
        e.to_string().lines().next().unwrap(),
        "p.toml:3:12: links[1].elements: must be in 1..=2000, got 100000"
    );
    let many: String = (0..20)
        .map(|_| LINK.replace("elements = 10", "elements = 2000"))
        .collect();
    let e = refused(&many);
    assert!(
        e.message.starts_with("give 80020 unknowns in all"),
        "{}",
        e.message
    );
    let e = refused(&format!("{LINK}[modes]\ncount = 400000\n"));
    assert_eq!(e.message, "must be in 1..=20, got 400000");
    let text = format!("{LINK}[simulation]\nend_time_s = 1.1e4\ntime_step_s = 1e-4\n");
    let e = refused(&text);
    assert_eq!(e.key, "simulation.time_step_s");
    assert!(e.message.starts_with("gives 1.100e8 steps"), "{}", e.message);
    let text = format!("{LINK}{LINK}[simulation]\nend_time_s = 9e3\ntime_step_s = 1e-4\n");
    let e = refused(&text);
    assert!(
        e.message
            .starts_with("needs 1.3 GiB for the residual tip deflections"),
        "{}",
        e.message
    );
    let tmp = tempfile::tempdir().unwrap();
    let o = run(tmp.path(), &["check", "/dev/zero"]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(
        stderr(&o).trim_end(),
        "error: /dev/zero: is larger than 16777216 bytes, the most a problem file may hold"
    );
}

#[test]
fn issue_small_validation_slips() {
    // A clamped hub leaves 2 × elements elastic modes, not one more.
    let clamped = LINK.replace("elements = 10", "elements = 2") + "[hub]\nclamped = true\n";
    assert!(Problem::parse(Path::new("p.toml"), &format!("{clamped}[modes]\ncount = 4\n")).is_ok());
    let e = refused(&format!("{clamped}[modes]\ncount = 5\n"));
    assert_eq!(e.message, "must be in 1..=4, got 5");
    // Invalid UTF-8 is located.
    let tmp = tempfile::tempdir().unwrap();
    let mut bytes = LINK.as_bytes().to_vec();
    bytes.extend_from_slice(b"description = \"caf\xe9\"\n");
    std::fs::write(tmp.path().join("p.toml"), bytes).unwrap();
    let e = Problem::load(&tmp.path().join("p.toml")).unwrap_err().to_string();
    assert!(e.contains("p.toml:7:19: (encoding): is not valid UTF-8"), "{e}");
}

/// Regression: a second command into the same folder left a mix of old and
/// new files; a run that fails leaves the previous results untouched.
#[test]
fn issue_a_results_folder_holds_one_runs_files() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("p.toml"), LINK).unwrap();
    assert!(
        run(tmp.path(), &["simulate", "p.toml", "--out", "out", "--quiet"])
            .status
            .success()
    );
    assert!(tmp.path().join("out/response.csv").is_file());
    assert!(
        run(tmp.path(), &["modes", "p.toml", "--out", "out", "--quiet"])
            .status
            .success()
    );
    assert!(
        !tmp.path().join("out/response.csv").exists(),
        "simulate's files are gone"
    );
    assert!(tmp.path().join("out/mode_shapes.csv").is_file());
    // A run that fails once its folder is staged (the response overflows).
    let overflowing = format!(
        "{LINK}[[torques]]\nprofile = \"sine\"\namplitude_nm = 0.2\n[simulation]\nrayleigh = {{ beta = 1e300 }}\n"
    );
    std::fs::write(tmp.path().join("bad.toml"), overflowing).unwrap();
    assert_eq!(
        run(tmp.path(), &["simulate", "bad.toml", "--out", "out"])
            .status
            .code(),
        Some(1)
    );
    assert!(
        tmp.path().join("out/mode_shapes.csv").is_file(),
        "the earlier results stay"
    );
    assert_only(tmp.path(), &["bad.toml", "out", "p.toml"]);
}

/// A folder that is not flexarm's, or a link planted at the target, is
/// never written through; an unusable target is found before computing.
#[test]
fn issue_foreign_folders_links_and_unwritable_targets_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("p.toml"), LINK).unwrap();
    std::fs::create_dir(tmp.path().join("mine")).unwrap();
    std::fs::write(tmp.path().join("mine/thesis.tex"), "precious").unwrap();
    let o = run(tmp.path(), &["modes", "p.toml", "--out", "mine"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("mine exists and is not a flexarm results folder"));
    assert_eq!(
        std::fs::read_to_string(tmp.path().join("mine/thesis.tex")).unwrap(),
        "precious"
    );
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink(tmp.path().join("mine"), tmp.path().join("link")).unwrap();
        let o = run(tmp.path(), &["modes", "p.toml", "--out", "link"]);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert_eq!(std::fs::read_dir(tmp.path().join("mine")).unwrap().count(), 1);
    }
    let o = run(tmp.path(), &["simulate", "p.toml", "--out", "p.toml/sub"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).starts_with("error: cannot prepare the results folder p.toml/sub"),
        "{}",
        stderr(&o)
    );
}

/// Regression: killed runs left hidden temporary files behind forever. The
/// next run beside them removes the staging folders of dead runs, whatever
/// target they were for (a study's kept runs are swept once, not once per
/// run: reading the folder for each run made such a study quadratic), and
/// leaves those of live processes.
#[test]
fn issue_staging_folders_of_killed_runs_are_removed() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("p.toml"), LINK).unwrap();
    // No process has PID 4294967294 (above Linux's pid_max).
    let stale = tmp.path().join(".out.flexarm-tmp-4294967294-abc123");
    std::fs::create_dir(&stale).unwrap();
    std::fs::write(stale.join("response.csv"), "half").unwrap();
    // Previous results moved aside by a run killed before it deleted them.
    let aside = tmp.path().join(".out.flexarm-tmp-4294967294-old-xyz789");
    std::fs::create_dir_all(aside.join("previous")).unwrap();
    std::fs::write(aside.join("previous/summary.json"), "{}").unwrap();
    // A dead run's staging for another target.
    let other = tmp.path().join(".0007.flexarm-tmp-4294967294-def456");
    std::fs::create_dir(&other).unwrap();
    // A live process's (this test's), for a target whose own name holds
    // the mark and a dead PID: the PID is the one after the last mark.
    let live = tmp.path().join(format!(
        ".x.flexarm-tmp-4294967294-y.flexarm-tmp-{}-ghi789",
        std::process::id()
    ));
    std::fs::create_dir(&live).unwrap();
    for _ in 0..2 {
        // The second run replaces the first's results (and moves them aside).
        assert!(
            run(tmp.path(), &["modes", "p.toml", "--out", "out", "--quiet"])
                .status
                .success()
        );
    }
    if Path::new("/proc/self").exists() {
        assert!(!stale.exists() && !aside.exists() && !other.exists());
        std::fs::remove_dir(&live).unwrap();
        assert_only(tmp.path(), &["out", "p.toml"]);
    }
}

/// Regression: a sweep over text values with a comma wrote a 7-field row
/// under a 6-field header.
#[test]
fn issue_csv_fields_with_commas_are_quoted() {
    let tmp = tempfile::tempdir().unwrap();
    let text =
        format!("{LINK}[sweep]\nparameter = \"description\"\nvalues = [\"a, b\", \"say \\\"hi\\\"\"]\n");
    let o = run_text(tmp.path(), "p.toml", &text, "sweep");
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(tmp.path().join("out/sweep.csv")).unwrap();
    let mut reader = csv::Reader::from_reader(csv.as_bytes());
    let width = reader.headers().unwrap().len();
    let values: Vec<String> = reader
        .records()
        .map(|r| {
            let r = r.unwrap();
            assert_eq!(r.len(), width);
            r[0].to_string()
        })
        .collect();
    assert_eq!(values, ["a, b", "say \"hi\""]);
}

#[test]
fn library_construction_refuses_invalid_arms_and_settings() {
    let link = Link::uniform(1.0, 4, 69e9, 2766.7, 0.01);
    let arm = |links: Vec<Link>, joints: usize| Arm {
        links,
        hub: Hub::Free { inertia_kg_m2: 0.0 },
        joints: vec![LumpedBody::default(); joints],
        payload: LumpedBody::default(),
        drives: vec![],
        pose_rad: Vec::new(),
    };
    assert_eq!(Model::try_new(arm(vec![], 0)).unwrap_err(), ArmError::NoLinks);
    let no_elements = Link {
        diameters_m: vec![0.01],
        ..link.clone()
    };
    assert!(matches!(
        Model::try_new(arm(vec![no_elements], 0)),
        Err(ArmError::NoElements { link: 1, nodes: 1 })
    ));
    let negative = link.clone().with_diameters(vec![0.01, 0.01, -0.01, 0.01, 0.01]);
    assert!(matches!(
        Model::try_new(arm(vec![link.clone(), negative], 1)),
        Err(ArmError::Diameter { link: 2, node: 3, .. })
    ));
    assert!(matches!(
        Model::try_new(arm(vec![link.clone()], 1)),
        Err(ArmError::Joints { .. })
    ));
    let good = arm(vec![link.clone()], 0);
    let bspline = settings(vec![0], Parametrization::Bspline(6), 0.005, 0.02);
    let e = optimize(&good, &bspline, None).unwrap_err();
    assert!(
        matches!(e, OptimizeError::Settings(ref m) if m.contains("needs 2 to 5")),
        "{e}"
    );
    // More modes in the bound than the arm has panicked in the sensitivities.
    let too_many = OptimizationSettings {
        modes_in_bound: 9,
        ..settings(vec![0], Parametrization::Nodal, 0.005, 0.02)
    };
    let e = optimize(&good, &too_many, None).unwrap_err();
    assert!(
        matches!(e, OptimizeError::Settings(ref m) if m == "modes_in_bound must be in 1..=8 (the arm's elastic modes), got 9"),
        "{e}"
    );
    // Count honoured on the dense path too.
    let basis = ModalBasis::solve(&Model::new(good.clone()), 3).unwrap();
    assert_eq!(basis.frequencies_hz().len(), 3);
    // A mesh the solver cannot resolve is refused, not answered.
    let fine = arm(vec![Link::uniform(1.0, 2001, 69e9, 2766.7, 0.01)], 0);
    assert!(matches!(
        ModalBasis::solve(&Model::new(fine), 3),
        Err(ModalError::TooFine {
            link: 1,
            elements: 2001,
            ..
        })
    ));
}

/// Settings and loads built in code are checked as a problem file's are:
/// a simulation out of range is an error naming it, never a panic or a run
/// that never ends (found by a run of random arms through the library:
/// end_time_s = inf ran until memory ran out, a table of two times and one
/// value panicked).
#[test]
fn library_simulations_refuse_settings_and_loads_out_of_range() {
    let model = Model::try_new(Arm {
        links: vec![Link::uniform(1.0, 4, 69e9, 2766.7, 0.01)],
        hub: Hub::Free { inertia_kg_m2: 0.003 },
        joints: vec![],
        payload: LumpedBody::default(),
        drives: vec![Drive::Servo {
            stiffness_nm_rad: 10.0,
            damping_nms_rad: 1.0,
        }],
        pose_rad: Vec::new(),
    })
    .unwrap();
    let basis = ModalBasis::for_dynamics(&model, 3).unwrap();
    let sine = TorqueProfile::Sine {
        amplitude_nm: 0.1,
        duration_s: 0.05,
    };
    let short = Simulation {
        end_time_s: 0.1,
        ..Simulation::default()
    };
    let invalid = |torques: &[TorqueProfile], sim: &Simulation| match simulate(&model, &basis, torques, sim) {
        Err(SimulationError::Invalid(why)) => why,
        other => panic!("{:?}", other.map(|r| r.time_s.len())),
    };
    let with = |f: fn(&mut Simulation)| {
        let mut s = short;
        f(&mut s);
        s
    };
    let sine = std::slice::from_ref(&sine);
    for (sim, expected) in [
        (
            with(|s| s.end_time_s = f64::INFINITY),
            "end_time_s must be > 0, got inf",
        ),
        (
            with(|s| s.time_step_s = f64::NAN),
            "time_step_s must be in (0, end_time_s = 0.1], got NaN",
        ),
        (
            with(|s| s.end_time_s = 1e9),
            "end_time_s / time_step_s gives 1.000e12 steps; at most 1e8 allowed",
        ),
        (
            with(|s| s.newmark.beta = 0.1),
            "newmark must have γ in [0.5, 1], β in [0, 1] and 2β ≥ γ (unconditional stability), got β = 0.1, γ = 0.5",
        ),
        (
            with(|s| s.rayleigh.alpha = -1.0),
            "rayleigh must have finite α, β ≥ 0, got α = -1, β = 0",
        ),
    ] {
        assert_eq!(invalid(sine, &sim), expected);
    }
    let table = TorqueProfile::Table {
        times_s: vec![0.0, 0.01],
        values_nm: vec![1.0],
    };
    assert_eq!(
        invalid(&[table], &short),
        "torques[1]: a table needs as many values_nm as times_s (at least 2), got 1 and 2"
    );
    let backwards = TorqueProfile::Table {
        times_s: vec![0.02, 0.01],
        values_nm: vec![1.0, 1.0],
    };
    assert_eq!(
        invalid(&[backwards], &short),
        "torques[1]: times_s must be ≥ 0, finite and strictly increasing"
    );
    let ramp = TorqueProfile::Trapezoidal {
        amplitude_nm: 0.1,
        duration_s: 0.05,
        ramp_fraction: 0.7,
    };
    assert_eq!(
        invalid(&[ramp], &short),
        "torques[1]: ramp_fraction must be in (0, 0.5], got 0.7"
    );
    assert_eq!(
        invalid(&[sine[0].clone(), sine[0].clone()], &short),
        "2 torques for 1 actuators (the hub, then each joint)"
    );
    let actuation = Actuation {
        moves: vec![Some(Move {
            angle_rad: 0.5,
            duration_s: -1.0,
            start_s: 0.0,
            shape: MoveShape::Quintic,
        })],
        feedforward: vec![false],
    };
    let loads = Loads::new(&model, &[], &actuation);
    match simulate_driven(&model, &basis, &loads, 0.0, &short) {
        Err(SimulationError::Invalid(why)) => {
            assert_eq!(why, "move of actuator 1: duration_s must be > 0, got -1")
        }
        other => panic!("{:?}", other.map(|r| r.time_s.len())),
    }
    // What a problem file accepts, the library accepts.
    for name in std::fs::read_dir("problems").unwrap() {
        let p = Problem::load(&name.unwrap().path()).unwrap();
        assert_eq!(p.simulation.invalid(), None, "{}", p.name);
        assert!(p.torques.iter().all(|t| t.invalid().is_none()), "{}", p.name);
        assert!(
            p.actuation.moves.iter().flatten().all(|m| m.invalid().is_none()),
            "{}",
            p.name
        );
    }
}

/// Twenty links of 100 elements (4020 unknowns, well inside the limits):
/// M's condition (about 1e15: the tip slope of a link and the next joint
/// angle turn the next link alike, told apart only by the last element)
/// passes double precision while the effective matrix's does not. From
/// rest under a sine the start needs no factor of M and the run goes on;
/// a bang-bang's torque at t = 0 needs M⁻¹ and is refused naming M. Both
/// were refused as "the effective matrix ... is not positive definite".
#[test]
fn a_long_fine_chain_runs_from_rest_and_names_m_when_its_start_needs_it() {
    let tmp = tempfile::tempdir().unwrap();
    let link = LINK
        .replace("length_m = 1.0", "length_m = 0.5")
        .replace("elements = 10", "elements = 100");
    let chain = format!(
        "{}[simulation]\nend_time_s = 0.002\ntime_step_s = 1e-4\n[[torques]]\nprofile = \"PROFILE\"\namplitude_nm = 0.2\nduration_s = 0.005\n{}",
        link.repeat(20),
        "[[torques]]\n".repeat(19)
    );
    let o = run_text(
        tmp.path(),
        "sine.toml",
        &chain.replace("PROFILE", "sine"),
        "simulate",
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let response = std::fs::read_to_string(tmp.path().join("out/response.csv")).unwrap();
    assert_eq!(response.lines().count(), 1 + 21);
    assert!(!response.contains("NaN") && !response.contains("inf"));
    std::fs::remove_dir_all(tmp.path().join("out")).unwrap();
    let o = run_text(
        tmp.path(),
        "bang.toml",
        &chain.replace("PROFILE", "bang-bang"),
        "simulate",
    );
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(
        stderr(&o),
        "error: simulation failed: the mass matrix M does not factor to double precision (its condition grows with shorter elements and more links); use fewer elements per link\n"
    );
    assert_only(tmp.path(), &["bang.toml", "sine.toml"]);
    // Held by servos under gravity, the chain starts at rest in its static
    // equilibrium: K q₀ = F_g exactly there, so the start needs no M⁻¹
    // either (the sum left the equilibrium solve's roundoff, and M was
    // factored), and it stays in the equilibrium (measured: 5e-10 of θ₁
    // over the 20 steps, the equilibrium solve's roundoff; without gravity
    // in the steps' forces it sprang up by O(1)).
    let held = format!(
        "{}{}[gravity]\nacceleration_m_s2 = 9.81\n[simulation]\nend_time_s = 0.002\ntime_step_s = 1e-4\n",
        link.repeat(20),
        "[[drives]]\nkind = \"servo\"\nstiffness_nm_rad = 500.0\n".repeat(20)
    );
    let o = run_text(tmp.path(), "held.toml", &held, "simulate");
    assert!(o.status.success(), "{}", stderr(&o));
    let response = std::fs::read_to_string(tmp.path().join("out/response.csv")).unwrap();
    let angles = |line: &str| -> Vec<f64> {
        line.split(',')
            .skip(1)
            .take(20)
            .map(|x| x.parse().unwrap())
            .collect()
    };
    let lines: Vec<&str> = response.lines().collect();
    let (first, last) = (angles(lines[1]), angles(lines[lines.len() - 1]));
    assert!(first[0] < -0.1, "the chain sags: θ1 = {}", first[0]);
    for (a, b) in first.iter().zip(&last) {
        assert!((a - b).abs() < 1e-6 * first[0].abs(), "{a} moved to {b}");
    }
}

/// `StartInfeasible` names the link whose mass the bounds cannot hold.
#[test]
fn issue_an_infeasible_start_names_its_link() {
    let links = vec![
        Link::uniform(1.0, 4, 69e9, 2766.7, 0.01),
        Link::uniform(1.0, 4, 69e9, 2766.7, 0.03),
    ];
    let arm = Arm {
        links,
        hub: Hub::Free { inertia_kg_m2: 0.01 },
        joints: vec![LumpedBody::default()],
        payload: LumpedBody::default(),
        drives: vec![],
        pose_rad: Vec::new(),
    };
    let s = settings(vec![0, 1], Parametrization::Nodal, 0.005, 0.02);
    match optimize(&arm, &s, None) {
        Err(OptimizeError::StartInfeasible { link }) => assert_eq!(link, 2),
        other => panic!("{:?}", other.map(|o| o.termination)),
    }
}

#[test]
fn problem_text_parses_without_a_path() {
    let p = Problem::parse_str(LINK).unwrap();
    assert_eq!(p.name, "problem");
    let e = Problem::parse_str(&LINK.replace("1.0", "-1.0")).unwrap_err();
    assert_eq!(
        e.to_string().lines().next().unwrap(),
        "<text>:2:12: links[1].length_m: must be > 0, got -1"
    );
}
