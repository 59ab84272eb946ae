//! `flexarm modes FILE`: natural frequencies and mode shapes.

use std::path::Path;

use super::{CommandError, Options, analyze, commit, frequency_table, prepare, stdout, write};
use crate::problem::Problem;
use crate::report::{mode_shape_table, modes_figure, modes_table};

pub fn modes(path: &Path, opts: &Options) -> Result<String, CommandError> {
    let problem = Problem::load(path)?;
    let staging = prepare(opts, &problem.name)?;
    let a = analyze("modes", problem, false)?;
    let dir = staging.dir();
    let count = a.problem.mode_count;
    write(&dir, "modes.csv", modes_table(&a.basis, count))?;
    write(
        &dir,
        "mode_shapes.csv",
        mode_shape_table(&a.model, &a.basis, count),
    )?;
    write(
        &dir,
        "modes.svg",
        modes_figure(&a.problem.name, &a.model, &a.basis).to_svg(),
    )?;
    let json = a.summary.to_json();
    write(&dir, "summary.json", &json)?;
    let folder = commit(staging)?;
    super::warn(opts, "", &a.summary.warnings);
    Ok(stdout(opts, json, || {
        format!("{}results in {}\n", frequency_table(&a), folder.display())
    }))
}
