//! Optimize the paper arm's link shapes for its fundamental frequency,
//! printing each iteration, then the gain.
//!
//! ```sh
//! cargo run --release --example optimize -- problems/paper_optimize.toml
//! ```

use std::sync::Arc;

use flexarm::optimize::{IterationRecord, optimize};
use flexarm::problem::Problem;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args()
        .nth(1)
        .unwrap_or("problems/paper_optimize.toml".into());
    let problem = Problem::load(path.as_ref())?;
    let settings = problem
        .optimization
        .as_ref()
        .ok_or("the problem has no [optimization] section")?;
    let progress = Arc::new(|r: &IterationRecord| {
        let f1 = r.frequencies_hz.first().copied().unwrap_or(f64::NAN);
        println!("iteration {:>3}: f1 = {f1:.6} Hz", r.iteration);
    });
    let out = optimize(&problem.arm, settings, Some(progress))?;
    println!(
        "f1 {:.6} Hz → {:.6} Hz (×{:.4}), {}",
        out.initial_fundamental_hz,
        out.optimized_fundamental_hz,
        out.gain(),
        out.termination
    );
    Ok(())
}
