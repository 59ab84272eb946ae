//! The seed's 4-s run at Δt = 1e-4 (40,000 steps, 42 DOFs): free joints
//! under the sine torques (modal Newmark), and both joints servo-held with
//! damping making a move with rigid feed-forward (physical Newmark, as the
//! servo dampers require). Compare the two in one run.

use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use flexarm::analysis::{Loads, ModalBasis, simulate, simulate_driven};
use flexarm::model::Model;
use flexarm::problem::Problem;

fn paper_sine(c: &mut Criterion) {
    let p = Problem::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/paper_sine.toml")).unwrap();
    let model = Model::new(p.arm.clone());
    let basis = ModalBasis::dense(&model).unwrap();
    c.bench_function("simulate_paper_sine_40000_steps", |b| {
        b.iter(|| simulate(&model, &basis, &p.torques, &p.simulation).unwrap())
    });
    c.bench_function("modes_plus_simulate_paper_sine", |b| {
        b.iter(|| {
            let model = Model::new(p.arm.clone());
            let basis = ModalBasis::dense(&model).unwrap();
            simulate(&model, &basis, &p.torques, &p.simulation).unwrap()
        })
    });
}

fn servo_move(c: &mut Criterion) {
    let p = Problem::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/servo_move.toml")).unwrap();
    let model = Model::new(p.arm.clone());
    let basis = ModalBasis::dense(&model).unwrap();
    let loads = Loads::new(&model, &p.torques, &p.actuation);
    c.bench_function("simulate_servo_move_40000_steps", |b| {
        b.iter(|| simulate_driven(&model, &basis, &loads, p.excitation_end_s(), &p.simulation).unwrap())
    });
}

criterion_group!(benches, paper_sine, servo_move);
criterion_main!(benches);
