//! The nonlinear model's cost: the seed's 4-s run at Δt = 1e-4 (40,000
//! steps) against the linear model's in one run, and its cost per step as
//! the mesh grows (10 to 80 elements per link: O(DOFs) per Newton
//! iteration). The whole process against Exudyn: benches/exudyn_ratio.py.

use std::path::Path;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use flexarm::analysis::{Equations, Loads, ModalBasis, Simulation, simulate_driven};
use flexarm::model::Model;
use flexarm::problem::Problem;

fn paper() -> Problem {
    Problem::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/paper_sine.toml")).unwrap()
}

fn run(p: &Problem, model: &Model, basis: &ModalBasis, sim: &Simulation) {
    let loads = Loads::open_loop(model, &p.torques);
    simulate_driven(model, basis, &loads, p.excitation_end_s(), sim).unwrap();
}

fn linear_against_nonlinear(c: &mut Criterion) {
    let p = paper();
    let model = Model::new(p.arm.clone());
    let basis = ModalBasis::dense(&model).unwrap();
    let mut group = c.benchmark_group("paper_sine_40000_steps");
    group.sample_size(10);
    for equations in [Equations::Linear, Equations::Nonlinear] {
        let sim = Simulation {
            model: equations,
            ..p.simulation
        };
        group.bench_function(format!("{equations:?}"), |b| {
            b.iter(|| run(&p, &model, &basis, &sim))
        });
    }
    group.finish();
}

fn nonlinear_mesh(c: &mut Criterion) {
    let p = paper();
    let mut group = c.benchmark_group("nonlinear_4000_steps_by_elements_per_link");
    group.sample_size(10);
    for elements in [10, 20, 40, 80] {
        let mut arm = p.arm.clone();
        for l in &mut arm.links {
            *l = l.uniform_on(elements);
        }
        let model = Model::new(arm);
        let basis = ModalBasis::solve(&model, 2).unwrap();
        let sim = Simulation {
            model: Equations::Nonlinear,
            end_time_s: 0.4,
            ..p.simulation
        };
        group.bench_with_input(BenchmarkId::from_parameter(elements), &elements, |b, _| {
            b.iter(|| run(&p, &model, &basis, &sim))
        });
    }
    group.finish();
}

criterion_group!(benches, linear_against_nonlinear, nonlinear_mesh);
criterion_main!(benches);
