//! The one integration-test binary: physics oracles, invariants, problem
//! files, and the real binary end to end.

mod bad_input;
mod cli;
mod drives;
mod dynamics;
mod exact;
mod figures;
mod hardening;
mod invariants;
mod modes;
mod nonlinear;
mod optimize;
mod pose;
mod problem_files;
mod scale;
mod sections;
mod similarity;
mod statics;
mod studies;
mod sweeps;

/// The text of `problems/<name>`, the files the tests edit into variants.
pub fn problem_text(name: &str) -> String {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("problems")
        .join(name);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Writes `text` as `<dir>/<name>.toml`, runs `flexarm <command>` on it
/// into `<dir>/<name>/` (quiet), checks that it succeeded and returns that
/// folder.
pub fn run_problem(command: &str, dir: &std::path::Path, name: &str, text: &str) -> std::path::PathBuf {
    let file = dir.join(format!("{name}.toml"));
    std::fs::write(&file, text).unwrap();
    let out = dir.join(name);
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_flexarm"))
        .args([
            command,
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    out
}
