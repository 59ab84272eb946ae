//! Shared by the benchmarks: the paper arm at any mesh size.

use flexarm::model::{Arm, Hub, Link, LumpedBody};

/// The seed's arm (Sec. 4) with `n` elements per link.
pub fn paper_arm(n: usize) -> Arm {
    let link = Link::uniform(1.0, n, 69e9, 2766.7, 0.01);
    let m = 2.0 * link.mass_kg();
    Arm {
        links: vec![link.clone(), link],
        hub: Hub::Free {
            inertia_kg_m2: 0.5 * 5.0 * m * 0.05 * 0.05,
        },
        joints: vec![LumpedBody {
            mass_kg: 0.01 * m,
            inertia_kg_m2: 0.0,
        }],
        payload: LumpedBody {
            mass_kg: 0.02 * m,
            inertia_kg_m2: 0.0,
        },
        drives: vec![],
        pose_rad: Vec::new(),
    }
}
