//! The seed's 4-s run at Δt = 1e-4 (40,000 steps, 42 DOFs).

use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use flexarm::analysis::{ModalBasis, simulate};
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

criterion_group!(benches, paper_sine);
criterion_main!(benches);
