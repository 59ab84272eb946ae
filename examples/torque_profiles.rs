//! Draws the torque profiles of the problem-file reference
//! (`docs/torque-profiles.svg`) from the profiles the simulations use.
//!
//! ```sh
//! cargo run --release --example torque_profiles > docs/torque-profiles.svg
//! ```

use flexarm::analysis::TorqueProfile;
use flexarm::report::{Axis, Figure, Panel, Series};

fn main() {
    let (amplitude_nm, duration_s) = (1.0, 2.0);
    let profiles = [
        TorqueProfile::Sine {
            amplitude_nm,
            duration_s,
        },
        TorqueProfile::BangBang {
            amplitude_nm,
            duration_s,
        },
        TorqueProfile::Triangular {
            amplitude_nm,
            duration_s,
        },
        TorqueProfile::Trapezoidal {
            amplitude_nm,
            duration_s,
            ramp_fraction: 0.25,
        },
        TorqueProfile::Table {
            times_s: vec![0.2, 0.6, 1.2, 1.8],
            values_nm: vec![0.0, 0.8, -0.5, 0.0],
        },
    ];
    let panels = profiles
        .iter()
        .map(|p| Panel {
            title: p.name().to_string(),
            x: Axis::new("time t", "s"),
            y: Axis::new("τ / τ_m", "-"),
            series: vec![Series::line(
                "",
                (0..=2500)
                    .map(|i| i as f64 * 1e-3)
                    .map(|t| (t, p.torque_nm(t)))
                    .collect(),
            )],
            guides: vec![],
        })
        .collect();
    let figure = Figure {
        title: "torque profiles over the excitation window T_e = 2 s, zero after it".into(),
        columns: 3,
        panels,
    };
    print!("{}", figure.to_svg());
}
