//! Writes the assembled model of a problem file as JSON (M and K dense,
//! the joint-angle and tip coordinates, the torques, the time grid), for
//! cross-checks and timings against other tools, e.g.
//! `benches/numpy_reference.py`.
//!
//! ```sh
//! cargo run --release --example export_model -- problems/paper_sine.toml > model.json
//! ```

use std::path::PathBuf;

use flexarm::model::Model;
use flexarm::problem::Problem;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path: PathBuf = std::env::args().nth(1).ok_or("usage: export_model FILE")?.into();
    let problem = Problem::load(&path)?;
    let model = Model::try_new(problem.arm.clone())?;
    let dense = |m: nalgebra::DMatrix<f64>| -> Vec<Vec<f64>> {
        (0..m.nrows())
            .map(|i| m.row(i).iter().copied().collect())
            .collect()
    };
    let links = model.arm.links.len();
    let json = serde_json::json!({
        "mass": dense(model.mass.to_dense()),
        "stiffness": dense(model.stiffness.to_dense()),
        "theta": model.dofs.theta,
        "tip": (0..links).map(|k| model.dofs.tip_deflection(k)).collect::<Vec<_>>(),
        "y_tip": model.kinematics.tip_position.last(),
        "torques": problem.torques,
        "time_step_s": problem.simulation.time_step_s,
        "steps": problem.simulation.steps(),
    });
    println!("{json}");
    Ok(())
}
