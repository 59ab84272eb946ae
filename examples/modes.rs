//! Load a problem file and print its natural frequencies.
//!
//! ```sh
//! cargo run --release --example modes -- problems/paper_uniform.toml
//! ```

use flexarm::analysis::ModalBasis;
use flexarm::model::Model;
use flexarm::problem::Problem;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args()
        .nth(1)
        .unwrap_or("problems/paper_uniform.toml".into());
    let problem = Problem::load(path.as_ref())?;
    let model = Model::try_new(problem.arm.clone())?;
    let modes = ModalBasis::solve(&model, problem.mode_count)?;
    for (i, f) in modes.frequencies_hz().iter().enumerate() {
        println!("mode {}: {f:.6} Hz", i + 1);
    }
    Ok(())
}
