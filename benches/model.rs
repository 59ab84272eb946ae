//! Assembly and modal analysis of the paper arm over mesh sizes.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use flexarm::analysis::ModalBasis;
use flexarm::model::Model;

mod common;
use common::paper_arm;

fn assembly(c: &mut Criterion) {
    let mut g = c.benchmark_group("assemble");
    for n in [10, 100, 1000] {
        g.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, &n| {
            let arm = paper_arm(n);
            b.iter(|| Model::new(arm.clone()))
        });
    }
    g.finish();
}

fn modes(c: &mut Criterion) {
    let mut g = c.benchmark_group("modes");
    g.sample_size(10);
    // What `flexarm modes` runs: dense up to DENSE_MAX_DOFS, sparse above.
    for n in [10, 100, 1000] {
        let model = Model::new(paper_arm(n));
        g.bench_with_input(BenchmarkId::from_parameter(n), &model, |b, m| {
            b.iter(|| ModalBasis::solve(m, 6).unwrap())
        });
    }
    g.finish();
    // Dense is O(n³): at 1000 elements per link (4002 DOFs) it takes minutes
    // per solve, so the dense bench stops at 200 elements per link.
    let mut g = c.benchmark_group("modes_dense");
    g.sample_size(10);
    for n in [10, 100, 200] {
        let model = Model::new(paper_arm(n));
        g.bench_with_input(BenchmarkId::from_parameter(n), &model, |b, m| {
            b.iter(|| ModalBasis::dense(m).unwrap())
        });
    }
    g.finish();
}

criterion_group!(benches, assembly, modes);
criterion_main!(benches);
