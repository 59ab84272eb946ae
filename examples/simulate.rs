//! Build an arm in code (no problem file), drive its hub with a bang-bang
//! torque and print the residual vibration of the tip.
//!
//! ```sh
//! cargo run --release --example simulate
//! ```

use flexarm::analysis::{ModalBasis, ResponseMetrics, Simulation, TorqueProfile, simulate};
use flexarm::model::{Arm, Hub, Link, LumpedBody, Model};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // One 1 m aluminium link, 10 mm diameter, on a hub of 0.003 kg·m².
    let arm = Arm {
        links: vec![Link::uniform(1.0, 10, 69.0e9, 2766.7, 0.01)],
        hub: Hub::Free { inertia_kg_m2: 0.003 },
        joints: vec![],
        payload: LumpedBody {
            mass_kg: 0.05,
            inertia_kg_m2: 0.0,
        },
        drives: vec![],
        pose_rad: Vec::new(),
    };
    let model = Model::try_new(arm)?;
    let basis = ModalBasis::for_dynamics(&model, 6)?;
    let torques = [TorqueProfile::BangBang {
        amplitude_nm: 0.1,
        duration_s: 1.0,
    }];
    let sim = Simulation {
        end_time_s: 2.0,
        time_step_s: 1e-4,
        ..Simulation::default()
    };
    let response = simulate(&model, &basis, &torques, &sim)?;
    let m = ResponseMetrics::of(&response);
    println!("hub turns by {:.4} rad", m.final_theta_rad[0]);
    let r = &m.residual[0];
    println!(
        "residual tip vibration after {} s: peak {:.3e} m, RMS {:.3e} m, at {:.3} Hz",
        m.excitation_end_s,
        r.peak_m.unwrap_or(f64::NAN),
        r.rms_m.unwrap_or(f64::NAN),
        r.dominant_hz.unwrap_or(f64::NAN)
    );
    Ok(())
}
