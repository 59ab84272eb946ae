//! The paper optimization: 22 nodal variables, both links, masses kept.

use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use flexarm::optimize::optimize;
use flexarm::problem::Problem;

fn paper_optimize(c: &mut Criterion) {
    let p =
        Problem::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/paper_optimize.toml")).unwrap();
    let settings = p.optimization.clone().unwrap();
    let mut g = c.benchmark_group("optimize");
    g.sample_size(20);
    g.bench_function("paper_22_variables", |b| {
        b.iter(|| optimize(&p.arm, &settings, None).unwrap())
    });
    g.finish();
}

criterion_group!(benches, paper_optimize);
criterion_main!(benches);
