//! How cost grows with the mesh (the paper arm, 10…2000 elements per
//! link): modes, a fixed number of Newmark steps, and one optimization
//! iteration (evaluation with sensitivities, then the subproblem).

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use flexarm::analysis::{ModalBasis, Simulation, TorqueProfile, simulate};
use flexarm::model::Model;
use flexarm::optimize::{
    Design, MassTarget, Objective, OptimizationSettings, PENALTY, Parametrization, solve_subproblem,
};

mod common;
use common::paper_arm;

const SIZES: [usize; 5] = [10, 100, 500, 1000, 2000];
/// Newmark steps per simulate sample: the cost per step is what grows.
const STEPS: usize = 400;

fn modes(c: &mut Criterion) {
    let mut g = c.benchmark_group("scale_modes");
    g.sample_size(10);
    for n in SIZES {
        let model = Model::new(paper_arm(n));
        g.bench_with_input(BenchmarkId::from_parameter(n), &model, |b, m| {
            b.iter(|| ModalBasis::solve(m, 6).unwrap())
        });
    }
    g.finish();
}

fn steps(c: &mut Criterion) {
    let mut g = c.benchmark_group("scale_simulate_400_steps");
    g.sample_size(10);
    let torques = vec![
        TorqueProfile::Sine {
            amplitude_nm: 0.2,
            duration_s: 2.0,
        },
        TorqueProfile::Sine {
            amplitude_nm: 0.04,
            duration_s: 2.0,
        },
    ];
    let sim = Simulation {
        end_time_s: STEPS as f64 * 1e-4,
        time_step_s: 1e-4,
        ..Simulation::default()
    };
    for n in SIZES {
        let model = Model::new(paper_arm(n));
        // What `flexarm simulate` takes: complete basis (modal Newmark) up to
        // 500 DOFs, the profile-factored direct Newmark beyond.
        let basis = ModalBasis::for_dynamics(&model, 6).unwrap();
        g.bench_with_input(
            BenchmarkId::from_parameter(n),
            &(model, basis),
            |b, (m, basis)| b.iter(|| simulate(m, basis, &torques, &sim).unwrap()),
        );
    }
    g.finish();
}

fn optimization_iteration(c: &mut Criterion) {
    let mut g = c.benchmark_group("scale_optimization_iteration_nodal");
    g.sample_size(10);
    for n in SIZES {
        let settings = OptimizationSettings {
            objective: Objective::MaxFundamental,
            static_limit: None,
            links: vec![0, 1],
            parametrization: Parametrization::Nodal,
            diameter_min_m: 0.005,
            diameter_max_m: 0.02,
            mass: MassTarget::Initial,
            modes_in_bound: 3,
            max_iterations: 1,
            move_limit: 0.1,
            tolerance: 1e-6,
            poses_rad: Vec::new(),
        };
        let design = Design::new(paper_arm(n), settings);
        let x = design.initial_variables();
        g.bench_with_input(BenchmarkId::from_parameter(n), &design, |b, d| {
            b.iter(|| {
                let e = d.evaluate(&x).unwrap();
                solve_subproblem(d, &x, &e, 0.1, PENALTY).unwrap()
            })
        });
    }
    g.finish();
}

criterion_group!(benches, modes, steps, optimization_iteration);
criterion_main!(benches);
