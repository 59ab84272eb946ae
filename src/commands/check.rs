//! `flexarm check FILE…`: validate problem files, run nothing.

use std::path::PathBuf;

use crate::model::DofMap;
use crate::problem::{Problem, ProblemError};

/// One line per valid file on Ok; every error (all files are checked) on Err.
pub fn check(paths: &[PathBuf]) -> Result<String, Vec<ProblemError>> {
    let mut ok = String::new();
    let mut errors = Vec::new();
    for path in paths {
        match Problem::load(path) {
            Ok(p) => {
                let dofs = DofMap::new(&p.arm).len;
                ok.push_str(&format!(
                    "ok {}: {} ({} links, {} DOFs)\n",
                    path.display(),
                    p.name,
                    p.arm.links.len(),
                    dofs
                ));
            }
            Err(e) => errors.push(e),
        }
    }
    if errors.is_empty() { Ok(ok) } else { Err(errors) }
}
