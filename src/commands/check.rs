//! `flexarm check FILE…`: validate problem files, run nothing.

use std::path::PathBuf;

use rayon::prelude::*;

use super::study::invalid_variants;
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
                if let Some(study) = &p.study {
                    ok.push_str(&study_line(study));
                }
            }
            Err(e) => errors.push(e),
        }
    }
    if errors.is_empty() { Ok(ok) } else { Err(errors) }
}

/// A study's variants, validated as `study` validates them before any run:
/// the invalid ones would get error rows (and the study exit 1).
fn study_line(study: &crate::problem::Study) -> String {
    let n = study.variants();
    match invalid_variants(study, (0..n).into_par_iter(), &|| {}) {
        (_, None) => format!("  study: {n} variants, all valid\n"),
        (count, Some((i, e))) => format!(
            "  study: {n} variants, {count} not valid problems: they would get rows with their errors (the first, variant {i}: {e})\n"
        ),
    }
}
