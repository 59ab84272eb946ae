//! A 20-value sweep (modes + the seed's 4-s run at Δt = 1e-4 per value),
//! on one thread and on two: the ratio is the parallel speed-up.

use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use flexarm::commands::run_variants;
use flexarm::problem::Problem;

fn sweep_20(c: &mut Criterion) {
    let base =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/paper_sine.toml"))
            .unwrap();
    let values: Vec<String> = (0..20).map(|i| format!("{}", 0.01 * i as f64)).collect();
    let text = format!(
        "{base}\n[sweep]\nparameter = \"payload.mass_ratio\"\nvalues = [{}]\n",
        values.join(", ")
    );
    let p = Problem::parse(Path::new("sweep20.toml"), &text).unwrap();
    let variants = p.sweep.unwrap().variants;
    let mut g = c.benchmark_group("sweep_20_values");
    g.sample_size(10);
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        g.bench_function(format!("{threads}_threads"), |b| {
            b.iter(|| pool.install(|| run_variants(&variants, None, &|| {}).unwrap()))
        });
    }
    g.finish();
}

criterion_group!(benches, sweep_20);
criterion_main!(benches);
