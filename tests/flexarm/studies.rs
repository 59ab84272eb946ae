//! `flexarm study` and `flexarm merge` end to end (docs/studies.md): rows
//! against single runs of the same variants, shards and Slurm arrays merged
//! byte for byte, resume after a kill, the samplers' statistics, failing
//! variants.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn flexarm_env(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_flexarm"));
    c.args(args).current_dir(env!("CARGO_MANIFEST_DIR"));
    for var in [
        "SLURM_ARRAY_TASK_ID",
        "SLURM_ARRAY_TASK_MIN",
        "SLURM_ARRAY_TASK_COUNT",
    ] {
        c.env_remove(var);
    }
    c.envs(env.iter().copied());
    c.output().expect("the binary runs")
}

fn flexarm(args: &[&str]) -> Output {
    flexarm_env(args, &[])
}

fn ok(out: &Output) {
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Runs the study `file` as shards 1/n … n/n into `dir`/shard1 … shardn.
fn run_shards(file: &Path, dir: &Path, n: u64) -> Vec<PathBuf> {
    (1..=n)
        .map(|k| {
            let out = dir.join(format!("shard{k}"));
            let shard = format!("{k}/{n}");
            ok(&flexarm(&[
                "study",
                s(file),
                "--shard",
                &shard,
                "--out",
                s(&out),
                "--quiet",
            ]));
            out
        })
        .collect()
}

/// The seed's two-link arm (Sec. 4) with the paper's sine torques, then `tail`.
fn seed_arm(tail: &str) -> String {
    let link = "[[links]]\nlength_m = 1.0\nelements = 10\nyoungs_modulus_pa = 69.0e9\ndensity_kg_m3 = 2766.7\ndiameter_m = 0.01\n";
    format!(
        "name = \"s\"\n{link}{link}[hub]\nmass_ratio = 5.0\nradius_m = 0.05\n[[joints]]\nmass_ratio = 0.01\n[payload]\nmass_ratio = 0.02\n\
         [[torques]]\nprofile = \"sine\"\namplitude_nm = 0.2\nduration_s = 2.0\n\
         [[torques]]\nprofile = \"sine\"\namplitude_nm = 0.04\nduration_s = 2.0\n\
         [simulation]\nend_time_s = 3.0\ntime_step_s = 1.0e-3\n{tail}"
    )
}

/// Runs the study `file` into `out` with `--keep runs`.
fn run_kept(file: &Path, out: &Path) {
    ok(&flexarm(&[
        "study",
        s(file),
        "--out",
        s(out),
        "--quiet",
        "--keep",
        "runs",
    ]));
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// study.csv as a header and rows of cells.
fn table(dir: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::Reader::from_path(dir.join("study.csv")).unwrap();
    let header = r.headers().unwrap().iter().map(String::from).collect();
    let rows = r
        .records()
        .map(|rec| rec.unwrap().iter().map(String::from).collect())
        .collect();
    (header, rows)
}

fn column(header: &[String], name: &str) -> usize {
    header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name}"))
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

/// Each row of a grid study's `fundamental_hz` is, bit for bit, what
/// `flexarm modes` prints for that variant written out by hand; the grid
/// varies the last parameter fastest.
#[test]
fn grid_rows_equal_single_modes_runs() {
    let tmp = tempfile::tempdir().unwrap();
    let study = "[study]\nrun = \"modes\"\ndesign = \"grid\"\n\
        [[study.parameters]]\npath = \"payload.mass_ratio\"\nvalues = [0.0, 0.1, 0.5]\n\
        [[study.parameters]]\npath = \"links.2.length_m\"\nrange = { from = 0.5, to = 1.5, steps = 3 }\n";
    let file = write(tmp.path(), "grid.toml", &seed_arm(study));
    let out = tmp.path().join("out");
    ok(&flexarm(&["study", s(&file), "--out", s(&out), "--quiet"]));
    let (header, rows) = table(&out);
    assert_eq!(rows.len(), 9);
    let (payload, length, f1) = (
        column(&header, "payload.mass_ratio"),
        column(&header, "links.2.length_m"),
        column(&header, "fundamental_hz"),
    );
    let mut k = 0;
    for mu in ["0.0", "0.1", "0.5"] {
        for l2 in ["0.5", "1.0", "1.5"] {
            let row = &rows[k];
            assert_eq!(row[0], k.to_string());
            assert_eq!(row[payload].parse::<f64>().unwrap(), mu.parse::<f64>().unwrap());
            assert_eq!(row[length].parse::<f64>().unwrap(), l2.parse::<f64>().unwrap());
            // The variant by hand: the same file with the two keys edited.
            let text = seed_arm("")
                .replacen("mass_ratio = 0.02", &format!("mass_ratio = {mu}"), 1)
                .rsplitn(2, "length_m = 1.0")
                .collect::<Vec<_>>()
                .into_iter()
                .rev()
                .collect::<Vec<_>>()
                .join(&format!("length_m = {l2}"));
            let single = write(tmp.path(), &format!("v{k}.toml"), &text);
            let run = flexarm(&[
                "modes",
                s(&single),
                "--json",
                "--out",
                s(&tmp.path().join(format!("v{k}"))),
            ]);
            ok(&run);
            let json: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
            let expected = json["frequencies_hz"][0].as_f64().unwrap();
            assert_eq!(
                row[f1].parse::<f64>().unwrap().to_bits(),
                expected.to_bits(),
                "variant {k} (μ = {mu}, L2 = {l2})"
            );
            k += 1;
        }
    }
    let sum = summary(&out);
    assert_eq!(
        (
            sum["variants"].as_u64(),
            sum["completed"].as_u64(),
            sum["failed"].as_u64()
        ),
        (Some(9), Some(9), Some(0))
    );
    let f: Vec<f64> = rows.iter().map(|r| r[f1].parse().unwrap()).collect();
    let stats = &sum["metrics"]["fundamental_hz"];
    assert_eq!(
        stats["min"].as_f64().unwrap(),
        f.iter().copied().fold(f64::INFINITY, f64::min)
    );
    assert_eq!(
        stats["max"].as_f64().unwrap(),
        f.iter().copied().fold(f64::NEG_INFINITY, f64::max)
    );
    let mean = f.iter().sum::<f64>() / 9.0;
    assert!((stats["mean"].as_f64().unwrap() - mean).abs() <= 1e-15 * mean);
}

/// A Monte Carlo study of `samples` modes runs of the seed arm.
fn monte_carlo(samples: usize, seed: u64) -> String {
    seed_arm(&format!(
        "[study]\nrun = \"modes\"\ndesign = \"monte-carlo\"\nsamples = {samples}\nseed = {seed}\n\
         [[study.parameters]]\npath = \"links.*.youngs_modulus_pa\"\nuniform = [65.55e9, 72.45e9]\n\
         [[study.parameters]]\npath = \"payload.mass_ratio\"\nnormal = [0.02, 0.002]\n"
    ))
}

/// Three shards by `--shard` and by a Slurm array numbered 4-6, merged in
/// any order, give the unsharded `study.csv` byte for byte; an array that
/// is not contiguous is refused.
#[test]
fn shards_and_slurm_arrays_merge_to_the_unsharded_study() {
    let tmp = tempfile::tempdir().unwrap();
    let file = write(tmp.path(), "mc.toml", &monte_carlo(40, 3));
    let whole = tmp.path().join("whole");
    ok(&flexarm(&["study", s(&file), "--out", s(&whole), "--quiet"]));
    let expected = std::fs::read(whole.join("study.csv")).unwrap();
    let mut flags = Vec::new();
    let mut slurm = Vec::new();
    for k in 1..=3 {
        let dir = tmp.path().join(format!("flag{k}"));
        ok(&flexarm(&[
            "study",
            s(&file),
            "--shard",
            &format!("{k}/3"),
            "--out",
            s(&dir),
            "--quiet",
        ]));
        let sdir = tmp.path().join(format!("slurm{k}"));
        let id = (k + 3).to_string();
        let env = [
            ("SLURM_ARRAY_TASK_ID", id.as_str()),
            ("SLURM_ARRAY_TASK_MIN", "4"),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
        ];
        ok(&flexarm_env(
            &["study", s(&file), "--out", s(&sdir), "--quiet"],
            &env,
        ));
        assert_eq!(
            std::fs::read(dir.join("study.csv")).unwrap(),
            std::fs::read(sdir.join("study.csv")).unwrap(),
            "Slurm task {id} of 4-6 is shard {k}/3"
        );
        assert_eq!(summary(&sdir)["shard"]["index"].as_u64(), Some(k));
        flags.push(dir);
        slurm.push(sdir);
    }
    for (order, name) in [([2, 0, 1], "merged-a"), ([0, 1, 2], "merged-b")] {
        let merged = tmp.path().join(name);
        let mut args = vec!["merge".to_string()];
        args.extend(order.iter().map(|&i| s(&flags[i]).to_string()));
        args.extend(["--out".into(), s(&merged).into(), "--quiet".into()]);
        ok(&flexarm(&args.iter().map(String::as_str).collect::<Vec<_>>()));
        assert!(
            std::fs::read(merged.join("study.csv")).unwrap() == expected,
            "{name}"
        );
        assert_eq!(summary(&merged)["metrics"], summary(&whole)["metrics"]);
    }
    // A missing shard, a non-contiguous array.
    let out = flexarm(&[
        "merge",
        s(&flags[0]),
        s(&flags[2]),
        "--out",
        s(&tmp.path().join("partial")),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(!tmp.path().join("partial").exists());
    let env = [
        ("SLURM_ARRAY_TASK_ID", "9"),
        ("SLURM_ARRAY_TASK_MIN", "4"),
        ("SLURM_ARRAY_TASK_COUNT", "3"),
    ];
    let out = flexarm_env(&["study", s(&file), "--out", s(&tmp.path().join("gap"))], &env);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--shard"));
    assert!(!tmp.path().join("gap").exists());
}

/// A study's and a merge's files, and a single command's folder and
/// files, have the permissions of any the user creates (the umask's): not
/// a temporary file's owner-only 0600, which the user's group could not
/// read on a cluster.
#[cfg(unix)]
#[test]
fn study_and_merge_files_have_the_users_permissions() {
    use std::os::unix::fs::PermissionsExt;
    let tmp = tempfile::tempdir().unwrap();
    let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
    let users = mode(&write(tmp.path(), "mc.toml", &monte_carlo(6, 1)));
    let file = tmp.path().join("mc.toml");
    let mut folders = run_shards(&file, tmp.path(), 2);
    let merged = tmp.path().join("merged");
    ok(&flexarm(&[
        "merge",
        s(&folders[0]),
        s(&folders[1]),
        "--out",
        s(&merged),
        "--quiet",
    ]));
    folders.push(merged);
    for dir in &folders {
        for name in ["study.csv", "summary.json", "problem.toml"] {
            let p = dir.join(name);
            assert_eq!(mode(&p), users, "{}", p.display());
        }
    }
    // A single command's folder (staged, then renamed) and its files.
    let users_folder = tmp.path().join("made");
    std::fs::create_dir(&users_folder).unwrap();
    let single = tmp.path().join("modes");
    ok(&flexarm(&["modes", s(&file), "--out", s(&single), "--quiet"]));
    assert_eq!(mode(&single), mode(&users_folder));
    assert_eq!(mode(&folders[0]), mode(&users_folder));
    assert_eq!(mode(&single.join("modes.csv")), users);
}

/// The same seed gives the same file byte for byte; another seed other
/// samples. The sample mean and variance of each parameter lie within 4
/// standard errors of the distribution's.
#[test]
fn monte_carlo_is_deterministic_and_samples_its_distributions() {
    let tmp = tempfile::tempdir().unwrap();
    let n = 2000;
    let file = write(tmp.path(), "mc.toml", &monte_carlo(n, 11));
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    ok(&flexarm(&["study", s(&file), "--out", s(&a), "--quiet"]));
    ok(&flexarm(&["study", s(&file), "--out", s(&b), "--quiet"]));
    assert!(std::fs::read(a.join("study.csv")).unwrap() == std::fs::read(b.join("study.csv")).unwrap());
    let other = write(tmp.path(), "mc2.toml", &monte_carlo(n, 12));
    let c = tmp.path().join("c");
    ok(&flexarm(&["study", s(&other), "--out", s(&c), "--quiet"]));
    let (header, rows) = table(&a);
    let (_, rows_c) = table(&c);
    let e = column(&header, "links.*.youngs_modulus_pa");
    assert_ne!(rows[0][e], rows_c[0][e]);
    let stats = |k: usize| {
        let x: Vec<f64> = rows.iter().map(|r| r[k].parse().unwrap()).collect();
        let mean = x.iter().sum::<f64>() / n as f64;
        let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        (mean, var)
    };
    let nf = n as f64;
    // Uniform on [a, b]: mean (a+b)/2, variance w²/12, Var(s²) = (w⁴/80 − w⁴/144)/n.
    let (lo, hi) = (65.55e9, 72.45e9);
    let w: f64 = hi - lo;
    let (mean, var) = stats(e);
    assert!(
        (mean - (lo + hi) / 2.0).abs() < 4.0 * (w * w / 12.0 / nf).sqrt(),
        "mean {mean}"
    );
    let se_var = (w.powi(4) * (1.0 / 80.0 - 1.0 / 144.0) / nf).sqrt();
    assert!((var - w * w / 12.0).abs() < 4.0 * se_var, "variance {var}");
    assert!(
        rows.iter()
            .all(|r| (lo..=hi).contains(&r[e].parse::<f64>().unwrap()))
    );
    // Normal(μ, σ): SE of the mean σ/√n, of the variance σ²√(2/(n−1)).
    let (mu, sd) = (0.02, 0.002);
    let (mean, var) = stats(column(&header, "payload.mass_ratio"));
    assert!((mean - mu).abs() < 4.0 * sd / nf.sqrt(), "mean {mean}");
    assert!(
        (var - sd * sd).abs() < 4.0 * sd * sd * (2.0 / (nf - 1.0)).sqrt(),
        "variance {var}"
    );
    let q = &summary(&a)["metrics"]["fundamental_hz"]["quantiles"];
    assert!(q["p05"].as_f64() < q["p50"].as_f64() && q["p50"].as_f64() < q["p95"].as_f64());
}

/// Φ(x) by Simpson on the density: independent of the tool's inverse.
fn normal_cdf(x: f64) -> f64 {
    let n = 4000;
    let h = x / n as f64;
    let phi = |t: f64| (-0.5 * t * t).exp() / (2.0 * std::f64::consts::PI).sqrt();
    let mut acc = phi(0.0) + phi(x);
    for i in 1..n {
        acc += if i % 2 == 1 { 4.0 } else { 2.0 } * phi(i as f64 * h);
    }
    0.5 + acc * h / 3.0
}

/// Latin hypercube: each parameter's n equal-probability strata hold
/// exactly one sample each, a uniform one directly, a normal one through
/// its CDF.
#[test]
fn latin_hypercube_strata_each_hold_one_sample() {
    let tmp = tempfile::tempdir().unwrap();
    let n = 97;
    let file = write(
        tmp.path(),
        "lhs.toml",
        &seed_arm(&format!(
            "[study]\nrun = \"modes\"\ndesign = \"latin-hypercube\"\nsamples = {n}\nseed = 5\n\
             [[study.parameters]]\npath = \"hub.mass_ratio\"\nuniform = [4.5, 5.5]\n\
             [[study.parameters]]\npath = \"payload.mass_ratio\"\nnormal = [0.02, 0.002]\n"
        )),
    );
    let out = tmp.path().join("out");
    ok(&flexarm(&["study", s(&file), "--out", s(&out), "--quiet"]));
    let (header, rows) = table(&out);
    assert_eq!(rows.len(), n);
    let strata = |k: usize, to_p: &dyn Fn(f64) -> f64| {
        let mut seen = vec![0; n];
        for r in &rows {
            let p = to_p(r[k].parse().unwrap());
            seen[((p * n as f64).floor() as usize).min(n - 1)] += 1;
        }
        seen
    };
    assert_eq!(
        strata(column(&header, "hub.mass_ratio"), &|x| (x - 4.5) / 1.0),
        vec![1; n]
    );
    assert_eq!(
        strata(column(&header, "payload.mass_ratio"), &|x| normal_cdf(
            (x - 0.02) / 0.002
        )),
        vec![1; n]
    );
}

/// A variant that is not a valid problem and one whose solver fails get
/// their rows with the error; the others run; the exit code is 1.
#[test]
fn failing_variants_get_error_rows_and_exit_1() {
    let tmp = tempfile::tempdir().unwrap();
    let text = "[[links]]\nlength_m = 1.0\nelements = 4\nyoungs_modulus_pa = 69.0e9\ndensity_kg_m3 = 2766.7\ndiameter_m = 0.01\n\
        [hub]\ninertia_kg_m2 = 0.01\n[[torques]]\nprofile = \"bang-bang\"\namplitude_nm = 0.01\nduration_s = 0.5\n\
        [simulation]\nend_time_s = 0.5\ntime_step_s = 1e-3\nmodel = \"nonlinear\"\n\
        [study]\n[[study.parameters]]\npath = \"torques.1.amplitude_nm\"\nvalues = [0.01, 1000.0]\n\
        [[study.parameters]]\npath = \"links.1.length_m\"\nvalues = [1.0, -1.0]\n";
    let file = write(tmp.path(), "fail.toml", text);
    let out_dir = tmp.path().join("out");
    let out = flexarm(&["study", s(&file), "--out", s(&out_dir), "--quiet"]);
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("3 of 4 variants failed"));
    let (header, rows) = table(&out_dir);
    let (err, f1) = (column(&header, "error"), column(&header, "fundamental_hz"));
    assert_eq!(rows[0][err], "");
    assert!(!rows[0][f1].is_empty());
    for k in [1, 3] {
        assert!(rows[k][err].contains("links.1.length_m = -1"), "{}", rows[k][err]);
        assert!(rows[k][err].contains("must be > 0"), "{}", rows[k][err]);
        assert_eq!(rows[k][f1], "");
    }
    assert!(rows[2][err].contains("Newton"), "{}", rows[2][err]);
    let sum = summary(&out_dir);
    assert_eq!(
        (sum["completed"].as_u64(), sum["failed"].as_u64()),
        (Some(1), Some(3))
    );
    assert_eq!(sum["failures"][1]["variant"].as_u64(), Some(2));

    // `check` validates the variants as the study does, and runs none.
    let out = flexarm(&["check", s(&file)]);
    ok(&out);
    assert!(
        String::from_utf8_lossy(&out.stdout).ends_with("\n  study: 4 variants, 2 not valid problems: they would get rows with their errors (the first, variant 1: torques.1.amplitude_nm = 0.01, links.1.length_m = -1 gives an invalid problem: links[1].length_m: must be > 0, got -1)\n"),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    // Validation, before any run, says how many variants are invalid and
    // which is the first. With `--keep runs` the rows are the same, and an
    // invalid variant leaves no files.
    let kept_dir = tmp.path().join("kept");
    let out = flexarm(&["study", s(&file), "--out", s(&kept_dir), "--keep", "runs"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("warning: study: 2 of 4 variants are not valid problems and get rows with their errors (the first, variant 1: torques.1.amplitude_nm = 0.01, links.1.length_m = -1 gives an invalid problem: links[1].length_m: must be > 0, got -1); the others run\n"),
        "{stderr}"
    );
    assert_eq!(table(&kept_dir), (header, rows));
    let kept: Vec<String> = std::fs::read_dir(kept_dir.join("runs"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".toml"))
        .collect();
    assert_eq!(kept.len(), 2, "{kept:?}");
    assert!(
        !kept.iter().any(|n| n.starts_with('1') || n.starts_with('3')),
        "{kept:?}"
    );
}

/// Starts `flexarm study file --out dir` and kills it (SIGKILL) once its
/// journal holds `lines` lines; returns the journal's path.
fn kill_when_journaled(file: &Path, dir: &Path, lines: usize) -> PathBuf {
    let mut child = Command::new(env!("CARGO_BIN_EXE_flexarm"))
        .args(["study", s(file), "--out", s(dir), "--quiet"])
        .spawn()
        .unwrap();
    let journal = dir.join("study.journal");
    let t0 = std::time::Instant::now();
    while std::fs::read(&journal).map_or(0, |b| b.iter().filter(|&&c| c == b'\n').count()) < lines {
        assert!(t0.elapsed().as_secs() < 120, "the study writes its journal");
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    journal
}

/// Killed mid-study (a real SIGKILL, then a half-written row added), the
/// study resumes: the final file equals an uninterrupted run's byte for
/// byte, and only the rows that were not complete are computed again.
/// A changed problem file or another shard layout is refused.
#[test]
fn resume_after_a_kill_recomputes_only_what_was_missing() {
    let tmp = tempfile::tempdir().unwrap();
    let study = "[study]\nrun = \"simulate\"\ndesign = \"monte-carlo\"\nsamples = 300\n\
        [[study.parameters]]\npath = \"payload.mass_ratio\"\nuniform = [0.01, 0.03]\n";
    let file = write(tmp.path(), "r.toml", &seed_arm(study));
    let fresh = tmp.path().join("fresh");
    ok(&flexarm(&["study", s(&file), "--out", s(&fresh), "--quiet"]));
    let expected = std::fs::read(fresh.join("study.csv")).unwrap();
    let dir = tmp.path().join("killed");
    let journal = kill_when_journaled(&file, &dir, 12);
    // Killed after ~10 of 300 rows (the whole study takes ~0.3 s): mid-run.
    assert!(journal.exists(), "the study was killed before it finished");
    // A row cut off mid-write, as a kill can leave it.
    let mut f = std::fs::OpenOptions::new().append(true).open(&journal).unwrap();
    std::io::Write::write_all(&mut f, b"299,0.0123").unwrap();
    let complete = std::fs::read(&journal)
        .unwrap()
        .iter()
        .filter(|&&c| c == b'\n')
        .count()
        - 2;
    assert!(complete < 300);
    let out = flexarm(&["study", s(&file), "--out", s(&dir), "--resume", "--json"]);
    ok(&out);
    let sum: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(sum["skipped"].as_u64(), Some(complete as u64));
    assert_eq!(sum["ran"].as_u64(), Some(300 - complete as u64));
    assert!(std::fs::read(dir.join("study.csv")).unwrap() == expected);
    assert!(!journal.exists());
    // Resuming a finished study runs nothing and rewrites the same file.
    let out = flexarm(&["study", s(&file), "--out", s(&dir), "--resume", "--json"]);
    ok(&out);
    let sum: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(
        (sum["skipped"].as_u64(), sum["ran"].as_u64()),
        (Some(300), Some(0))
    );
    assert!(std::fs::read(dir.join("study.csv")).unwrap() == expected);
    // Killed between writing the table and the summary (or its disk
    // filled): the table resumes as a journal would, the summary is written.
    std::fs::remove_file(dir.join("summary.json")).unwrap();
    let out = flexarm(&["study", s(&file), "--out", s(&dir), "--resume", "--json"]);
    ok(&out);
    let sum: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(
        (sum["skipped"].as_u64(), sum["ran"].as_u64()),
        (Some(300), Some(0))
    );
    assert_eq!(summary(&dir)["rows"].as_u64(), Some(300));
    assert!(std::fs::read(dir.join("study.csv")).unwrap() == expected);
    // Another file, another layout: refused, nothing changed.
    let changed = write(tmp.path(), "r.toml", &seed_arm(&study.replace("0.03", "0.04")));
    let out = flexarm(&["study", s(&changed), "--out", s(&dir), "--resume"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("differs"));
    let file = write(tmp.path(), "r.toml", &seed_arm(study));
    let out = flexarm(&["study", s(&file), "--out", s(&dir), "--resume", "--shard", "1/2"]);
    assert_eq!(
        out.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(std::fs::read(dir.join("study.csv")).unwrap() == expected);
    // Without a summary to say so, the table's rows show the other layout.
    std::fs::remove_file(dir.join("summary.json")).unwrap();
    let out = flexarm(&["study", s(&file), "--out", s(&dir), "--resume", "--shard", "1/2"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("not in the order flexarm writes"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(std::fs::read(dir.join("study.csv")).unwrap() == expected);
}

/// A study of several chunks (docs/studies.md: 4096 variants each),
/// killed after its first chunk: the journal holds chunk 0's rows before
/// any later one's, and the resumed study equals an uninterrupted run
/// byte for byte, computing only what was missing.
#[test]
fn a_study_of_many_chunks_resumes_to_the_same_table() {
    const CHUNK: usize = 4096;
    let tmp = tempfile::tempdir().unwrap();
    let file = write(tmp.path(), "mc.toml", &monte_carlo(6 * CHUNK + 100, 5));
    let fresh = tmp.path().join("fresh");
    ok(&flexarm(&["study", s(&file), "--out", s(&fresh), "--quiet"]));
    let expected = std::fs::read(fresh.join("study.csv")).unwrap();
    let dir = tmp.path().join("killed");
    let journal = kill_when_journaled(&file, &dir, 2 + CHUNK + 300);
    assert!(journal.exists(), "the study was killed before it finished");
    let text = String::from_utf8(std::fs::read(&journal).unwrap()).unwrap();
    let variants: Vec<usize> = text
        .lines()
        .skip(2)
        .filter_map(|l| l.split(',').next()?.parse().ok())
        .collect();
    let complete = text.matches('\n').count() - 2;
    assert!(complete > CHUNK && complete < 6 * CHUNK, "{complete} rows");
    let first_later = variants.iter().position(|&v| v >= CHUNK).unwrap();
    assert_eq!(first_later, CHUNK, "chunk 0's rows come first, all of them");
    let out = flexarm(&["study", s(&file), "--out", s(&dir), "--resume", "--json"]);
    ok(&out);
    let sum: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(sum["skipped"].as_u64(), Some(complete as u64));
    assert_eq!(sum["ran"].as_u64(), Some((6 * CHUNK + 100 - complete) as u64));
    assert!(std::fs::read(dir.join("study.csv")).unwrap() == expected);
    assert_eq!(summary(&dir)["metrics"], summary(&fresh)["metrics"]);
}

/// While a study (here: this test, holding its lock) writes a folder, a
/// second study, a resume or a merge into it is refused (exit 2) and the
/// folder is left as it was; once the lock is released they run, and
/// clear what killed runs left half-written. Two
/// studies started into one folder used to mix their journals, and the
/// first reported success with the second's partial rows.
#[test]
fn a_folder_being_written_is_refused_to_a_second_run() {
    let tmp = tempfile::tempdir().unwrap();
    let file = write(tmp.path(), "mc.toml", &monte_carlo(40, 3));
    let dir = tmp.path().join("busy");
    ok(&flexarm(&["study", s(&file), "--out", s(&dir), "--quiet"]));
    let before = std::fs::read(dir.join("study.csv")).unwrap();
    let lock = std::fs::File::options()
        .write(true)
        .open(dir.join(".flexarm-lock"))
        .unwrap();
    lock.try_lock().unwrap();
    let shard = tmp.path().join("shard");
    ok(&flexarm(&["study", s(&file), "--out", s(&shard), "--quiet"]));
    for args in [
        vec!["study", s(&file), "--out", s(&dir)],
        vec!["study", s(&file), "--out", s(&dir), "--resume"],
        vec!["merge", s(&shard), "--out", s(&dir)],
    ] {
        let out = flexarm(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains("another flexarm study or merge is writing this folder"),
            "{err}"
        );
        assert!(std::fs::read(dir.join("study.csv")).unwrap() == before);
        assert!(!dir.join("study.journal").exists());
    }
    drop(lock);
    ok(&flexarm(&["study", s(&file), "--out", s(&dir), "--quiet"]));
    assert!(std::fs::read(dir.join("study.csv")).unwrap() == before);
    // A part file that a run killed while writing study.csv left behind is
    // removed by the next run that takes the folder, a resume too.
    let part = dir.join(".flexarm-part-Ab12Cd");
    std::fs::write(&part, "0,half a tab").unwrap();
    ok(&flexarm(&[
        "study",
        s(&file),
        "--out",
        s(&dir),
        "--resume",
        "--quiet",
    ]));
    assert!(!part.exists());
    assert!(std::fs::read(dir.join("study.csv")).unwrap() == before);
}

/// A study or merge whose folder cannot be made is refused as a single
/// command's is: exit 2, "cannot prepare the results folder", naming the
/// folder asked for (a study said "cannot write results to", exit 1, as
/// if it had failed while writing). /proc takes no new folders, even from
/// root.
#[cfg(target_os = "linux")]
#[test]
fn an_unmakeable_study_folder_is_refused_like_a_single_commands() {
    let tmp = tempfile::tempdir().unwrap();
    let file = write(tmp.path(), "mc.toml", &monte_carlo(4, 3));
    let shard = tmp.path().join("shard");
    ok(&flexarm(&["study", s(&file), "--out", s(&shard), "--quiet"]));
    let expected = "error: cannot prepare the results folder /proc/flexarm-study: No such file or directory (os error 2)\n";
    for args in [
        vec!["study", s(&file), "--out", "/proc/flexarm-study"],
        vec!["merge", s(&shard), "--out", "/proc/flexarm-study"],
        vec!["modes", s(&file), "--out", "/proc/flexarm-study"],
    ] {
        let out = flexarm(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert_eq!(String::from_utf8_lossy(&out.stderr), expected, "{args:?}");
    }
}

/// Text values with a line break, a quote and a comma are one field each
/// in `study.csv` (quoted), through the journal, a resume and a merge of
/// shards. The journal was read line by line: a line break in a value
/// failed the study at its end ("line 4 has no variant number"). A merge
/// of a table cut mid-row is refused, and leaves earlier results (or no
/// folder) as they were: it emptied the folder first.
#[test]
fn text_values_with_line_breaks_survive_journal_resume_and_merge() {
    let tmp = tempfile::tempdir().unwrap();
    let values = ["line one\nline two", "plain", "quote \" and, comma"];
    let study = "[study]\nrun = \"modes\"\ndesign = \"grid\"\n[[study.parameters]]\npath = \"description\"\n\
                 values = [\"line one\\nline two\", \"plain\", \"quote \\\" and, comma\"]\n";
    let file = write(tmp.path(), "t.toml", &seed_arm(study));
    let whole = tmp.path().join("whole");
    ok(&flexarm(&["study", s(&file), "--out", s(&whole), "--quiet"]));
    let (header, rows) = table(&whole);
    let col = column(&header, "description");
    let got: Vec<&str> = rows.iter().map(|r| r[col].as_str()).collect();
    assert_eq!(got, values);
    assert!(rows.iter().all(|r| r[column(&header, "error")].is_empty()));
    let expected = std::fs::read(whole.join("study.csv")).unwrap();
    ok(&flexarm(&[
        "study",
        s(&file),
        "--out",
        s(&whole),
        "--resume",
        "--quiet",
    ]));
    assert!(std::fs::read(whole.join("study.csv")).unwrap() == expected);
    let shards = run_shards(&file, tmp.path(), 2);
    let merged = tmp.path().join("merged");
    ok(&flexarm(&[
        "merge",
        s(&shards[1]),
        s(&shards[0]),
        "--out",
        s(&merged),
        "--quiet",
    ]));
    assert!(std::fs::read(merged.join("study.csv")).unwrap() == expected);
    // A shard's table cut inside its quoted line break is not merged.
    let table = shards[0].join("study.csv");
    let text = std::fs::read_to_string(&table).unwrap();
    std::fs::write(&table, &text[..text.find("line two").unwrap()]).unwrap();
    let cut = tmp.path().join("cut");
    let out = flexarm(&["merge", s(&shards[0]), s(&shards[1]), "--out", s(&cut)]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("ends in the middle of a row"));
    assert!(!cut.exists(), "a failed merge leaves no folder it made");
    // Into an empty folder: it stays empty (no lock file either, which a
    // single command would refuse as a file not its own), and usable.
    std::fs::create_dir(&cut).unwrap();
    let out = flexarm(&["merge", s(&shards[0]), s(&shards[1]), "--out", s(&cut)]);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(std::fs::read_dir(&cut).unwrap().count(), 0);
    ok(&flexarm(&["modes", s(&file), "--out", s(&cut), "--quiet"]));
    // Into earlier results: they stay as they were.
    let summary = std::fs::read(merged.join("summary.json")).unwrap();
    let out = flexarm(&["merge", s(&shards[0]), s(&shards[1]), "--out", s(&merged)]);
    assert_eq!(out.status.code(), Some(2));
    assert!(std::fs::read(merged.join("study.csv")).unwrap() == expected);
    assert!(std::fs::read(merged.join("summary.json")).unwrap() == summary);
}

/// A `static` study of an arm that cannot hold itself (free actuators:
/// allowed with gravity only by the nonlinear model) is found invalid
/// variant by variant before any run, by `check` too, which said "all
/// valid" of a study whose every variant then failed.
#[test]
fn static_variants_with_free_actuators_are_invalid_before_any_run() {
    let tmp = tempfile::tempdir().unwrap();
    let tail = "model = \"nonlinear\"\n[gravity]\nacceleration_m_s2 = 9.81\n[study]\nrun = \"static\"\n\
                [[study.parameters]]\npath = \"payload.mass_ratio\"\nvalues = [0.02, 0.2]\n";
    let file = write(tmp.path(), "free.toml", &seed_arm(tail));
    let why = format!(
        "{}: actuator 1 is free, so the arm has no static equilibrium under gravity; give it a [[drives]] entry of kind \"servo\" or \"locked\"",
        file.display()
    );
    let out = flexarm(&["check", s(&file)]);
    ok(&out);
    let expected = format!(
        "\n  study: 2 variants, 2 not valid problems: they would get rows with their errors (the first, variant 0: {why})\n"
    );
    assert!(
        String::from_utf8_lossy(&out.stdout).ends_with(&expected),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    let dir = tmp.path().join("free");
    let out = flexarm(&["study", s(&file), "--out", s(&dir)]);
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    let expected = format!(
        "warning: study: 2 of 2 variants are not valid problems and get rows with their errors (the first, variant 0: {why}); none runs\n\
         error: 2 of 2 variants failed (the `error` column of {})\n",
        dir.join("study.csv").display()
    );
    assert_eq!(stderr, expected);
    let (header, rows) = table(&dir);
    let error = column(&header, "error");
    assert!(rows.iter().all(|r| r[error] == why), "{rows:?}");
}

/// `static` and `optimize` per variant report what the single commands
/// report; `--keep runs` leaves each variant's problem file and results.
#[test]
fn static_and_optimize_variants_match_the_single_commands() {
    let tmp = tempfile::tempdir().unwrap();
    let base = crate::problem_text("tube_arm_vertical.toml");
    let base = base.split("[study]").next().unwrap().to_string();
    let file = write(
        tmp.path(),
        "st.toml",
        &format!(
            "{base}\n[study]\nrun = \"static\"\n[[study.parameters]]\npath = \"payload.mass_ratio\"\nvalues = [0.02, 0.2]\n"
        ),
    );
    let out = tmp.path().join("st");
    run_kept(&file, &out);
    let (header, rows) = table(&out);
    let single = flexarm(&[
        "static",
        "problems/tube_arm_vertical.toml",
        "--json",
        "--out",
        s(&tmp.path().join("single")),
    ]);
    ok(&single);
    let json: serde_json::Value = serde_json::from_slice(&single.stdout).unwrap();
    let col = column(&header, "static_tip_deflection2_m");
    assert_eq!(
        rows[0][col].parse::<f64>().unwrap(),
        json["static"]["tip_deflection_m"][1].as_f64().unwrap()
    );
    let stress = column(&header, "peak_stress1_pa");
    assert_eq!(
        rows[0][stress].parse::<f64>().unwrap(),
        json["static"]["peak_stress"][0]["stress_pa"].as_f64().unwrap()
    );
    // A heavier payload sags more.
    assert!(rows[1][col].parse::<f64>().unwrap() < rows[0][col].parse::<f64>().unwrap());
    let kept = summary(&out.join("runs/1"));
    assert_eq!(
        kept["static"]["tip_deflection_m"][1].as_f64().unwrap(),
        rows[1][col].parse::<f64>().unwrap()
    );
    assert!(out.join("runs/1.toml").is_file() && out.join("runs/1/deflection.csv").is_file());

    let opt = crate::problem_text("paper_optimize.toml");
    let file = write(
        tmp.path(),
        "opt.toml",
        &format!(
            "{opt}\n[study]\nrun = \"optimize\"\n[[study.parameters]]\npath = \"payload.mass_ratio\"\nvalues = [0.02]\n"
        ),
    );
    let out = tmp.path().join("opt");
    ok(&flexarm(&["study", s(&file), "--out", s(&out), "--quiet"]));
    let (header, rows) = table(&out);
    let single = flexarm(&[
        "optimize",
        "problems/paper_optimize.toml",
        "--json",
        "--out",
        s(&tmp.path().join("o1")),
    ]);
    ok(&single);
    let json: serde_json::Value = serde_json::from_slice(&single.stdout).unwrap();
    let o = &json["optimization"];
    for (name, key) in [
        ("optimized_fundamental_hz", "optimized_fundamental_hz"),
        ("gain", "gain"),
    ] {
        assert_eq!(
            rows[0][column(&header, name)].parse::<f64>().unwrap(),
            o[key].as_f64().unwrap(),
            "{name}"
        );
    }
    assert_eq!(
        rows[0][column(&header, "termination")],
        o["termination"].as_str().unwrap()
    );
}

/// Bad `[study]` input is exit 2 with the key and the reason, before any
/// run and with no folder written.
#[test]
fn bad_studies_are_refused_before_any_run() {
    let tmp = tempfile::tempdir().unwrap();
    let cases = [
        (
            "[study]\n[[study.parameters]]\npath = \"payload.mas_ratio\"\nvalues = [1.0]\n",
            "has no key \"mas_ratio\"",
        ),
        (
            "[study]\n[[study.parameters]]\npath = \"links.1.length_m\"\nuniform = [1.0, 2.0]\n",
            "`uniform` is for latin-hypercube",
        ),
        (
            "[study]\ndesign = \"monte-carlo\"\n[[study.parameters]]\npath = \"payload.mass_ratio\"\nuniform = [1.0, 2.0]\n",
            "needs `samples`",
        ),
        (
            "[study]\ndesign = \"monte-carlo\"\nsamples = 10\n[[study.parameters]]\npath = \"payload.mass_ratio\"\nnormal = [1.0, -2.0]\n",
            "the sd must be > 0",
        ),
        (
            "[study]\nrun = \"static\"\n[[study.parameters]]\npath = \"payload.mass_ratio\"\nvalues = [1.0]\n",
            "needs a load",
        ),
        (
            "[study]\ndesign = \"grid\"\n[[study.parameters]]\npath = \"links.1.elements\"\nrange = { from = 1, to = 1000, steps = 1000 }\n[[study.parameters]]\npath = \"payload.mass_ratio\"\nrange = { from = 0.0, to = 1.0, steps = 1000000 }\n",
            "combinations",
        ),
        (
            "[study]\nsamples = 3\n[[study.parameters]]\npath = \"payload.mass_ratio\"\nvalues = [1.0]\n",
            "a grid has one variant per combination",
        ),
        (
            "[study]\ndesign = \"monte-carlo\"\nsamples = 3\n[[study.parameters]]\npath = \"payload.mass_ratio\"\nuniform = [nan, 0.1]\n",
            "uniform[1]: must be a finite number, got NaN",
        ),
    ];
    for (k, (study, message)) in cases.iter().enumerate() {
        let file = write(tmp.path(), &format!("bad{k}.toml"), &seed_arm(study));
        let dir = tmp.path().join(format!("out{k}"));
        let out = flexarm(&["study", s(&file), "--out", s(&dir)]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{study}: {err}");
        assert!(err.contains(message), "{study}: {err}");
        assert!(err.contains(&format!("bad{k}.toml:")), "located: {err}");
        assert!(!dir.exists());
    }
}

/// A variant's warnings are its row's `warnings` cell, exactly the single
/// command's (the summary of its kept run), and the summary tallies them
/// by kind, the same after shards are merged. The seed arm's sine torques
/// scaled down keep θ₂ inside the linear model's range; at full size it
/// leaves it (θ₂ ≈ −0.86 rad), so two variants warn alike, with different
/// numbers.
#[test]
fn variants_warnings_are_in_their_rows_and_tallied_by_kind() {
    let tmp = tempfile::tempdir().unwrap();
    let file = write(
        tmp.path(),
        "w.toml",
        &seed_arm(
            "[study]\nrun = \"simulate\"\n[[study.parameters]]\npath = \"torques.*.amplitude_nm\"\nvalues = [0.001, 0.2, 0.25]\n",
        ),
    );
    let out = tmp.path().join("w");
    let run = flexarm(&["study", s(&file), "--out", s(&out)]);
    ok(&run);
    let (header, rows) = table(&out);
    let col = column(&header, "warnings");
    assert_eq!(col, header.len() - 2, "warnings come just before error");
    let kept = tmp.path().join("kept");
    run_kept(&file, &kept);
    for (i, row) in rows.iter().enumerate() {
        let single = summary(&kept.join(format!("runs/{i}")));
        let expected: Vec<&str> = single["warnings"]
            .as_array()
            .map_or(vec![], |w| w.iter().map(|w| w.as_str().unwrap()).collect());
        assert_eq!(row[col], expected.join(" | "), "variant {i}");
    }
    assert_eq!(rows[0][col], "", "small torques keep θ₂ in range");
    for row in &rows[1..] {
        assert!(row[col].contains("θ2 moves"), "{}", row[col]);
    }
    assert_ne!(rows[1][col], rows[2][col], "the same kind, other numbers");
    let sum = summary(&out);
    assert_eq!(sum["warned"], 2);
    let kinds = sum["warnings"].as_array().unwrap();
    let theta = kinds
        .iter()
        .find(|k| k["warning"].as_str().unwrap().starts_with("θ2 moves"))
        .expect("the joint-range kind");
    assert_eq!(theta["variants"], 2);
    assert_eq!(theta["first_variant"], 1);
    assert!(rows[1][col].split(" | ").any(|w| w == theta["warning"]));
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(
        stderr.contains("2 of 3 variants ran with warnings")
            && stderr.contains("2 variants (the first, variant 1): θ2 moves"),
        "{stderr}"
    );
    // Merged shards: the same table, so the same tally.
    let shards = run_shards(&file, tmp.path(), 2);
    let merged = tmp.path().join("merged");
    let mut args = vec!["merge"];
    args.extend(shards.iter().map(|p| s(p)));
    args.extend(["--out", s(&merged), "--quiet"]);
    ok(&flexarm(&args));
    let m = summary(&merged);
    assert_eq!((&m["warned"], &m["warnings"]), (&sum["warned"], &sum["warnings"]));
}

/// `--variant N` prints a row's variant as a problem file that reruns it,
/// the one `--keep runs` keeps: `flexarm modes` on it gives the row's
/// frequencies bit for bit, under a name of its own (its results do not
/// replace the study's). No such
/// variant, an invalid one, or a flag of a study run is exit 2, and
/// nothing is written.
#[test]
fn a_variant_prints_as_a_problem_file_that_reruns_its_row() {
    let tmp = tempfile::tempdir().unwrap();
    let file = write(tmp.path(), "mc.toml", &monte_carlo(6, 3));
    let out = tmp.path().join("mc");
    ok(&flexarm(&["study", s(&file), "--out", s(&out), "--quiet"]));
    let (header, rows) = table(&out);
    let printed = flexarm(&["study", s(&file), "--variant", "4"]);
    ok(&printed);
    let text = String::from_utf8(printed.stdout).unwrap();
    assert!(
        text.contains("name = \"s-variant-4\"") && !text.contains("[study]"),
        "{text}"
    );
    // The same file `--keep runs` keeps.
    let kept = tmp.path().join("kept");
    run_kept(&file, &kept);
    assert_eq!(std::fs::read_to_string(kept.join("runs/4.toml")).unwrap(), text);
    let v = write(tmp.path(), "v4.toml", &text);
    let single = flexarm(&["modes", s(&v), "--json", "--out", s(&tmp.path().join("v4"))]);
    ok(&single);
    let json: serde_json::Value = serde_json::from_slice(&single.stdout).unwrap();
    for (name, i) in [("fundamental_hz", 0), ("second_hz", 1)] {
        assert_eq!(
            rows[4][column(&header, name)].parse::<f64>().unwrap().to_bits(),
            json["frequencies_hz"][i].as_f64().unwrap().to_bits(),
            "{name}"
        );
    }
    let refused = |args: &[&str], message: &str| {
        let o = flexarm(args);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(message), "{args:?}: {stderr}");
        assert!(o.stdout.is_empty(), "{args:?}");
    };
    refused(
        &["study", s(&file), "--variant", "6"],
        "--variant must be in 0..=5, got 6",
    );
    refused(
        &["study", s(&file), "--variant", "1", "--shard", "1/2"],
        "cannot be used with",
    );
    let bad = write(
        tmp.path(),
        "bad.toml",
        &seed_arm("[study]\n[[study.parameters]]\npath = \"links.1.length_m\"\nvalues = [1.0, -1.0]\n"),
    );
    refused(
        &["study", s(&bad), "--variant", "1"],
        "variant 1: links.1.length_m = -1 gives an invalid problem: links[1].length_m: must be > 0, got -1",
    );
    assert!(!Path::new(env!("CARGO_MANIFEST_DIR")).join("results/s").exists());
}
