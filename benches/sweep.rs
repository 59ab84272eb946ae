//! A 20-value sweep (modes + the seed's 4-s run at Δt = 1e-4 per value),
//! on one thread and on two: the ratio is the parallel speed-up. And a
//! 2,000-variant Monte Carlo study of `modes` runs of the seed arm, the
//! whole command (validation, runs, journal, study.csv, statistics): its
//! time per variant against a NumPy/SciPy loop is `benches/study_ratio.sh`.

use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use flexarm::commands::{Options, StudyFlags, run_variants, study};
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

fn study_2000(c: &mut Criterion) {
    let base = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/study_monte_carlo.toml"),
    )
    .unwrap()
    .replace("run = \"simulate\"", "run = \"modes\"")
    .replace("samples = 1000", "samples = 2000");
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("study.toml");
    std::fs::write(&file, base).unwrap();
    let opts = Options {
        out: Some(tmp.path().join("out")),
        json: false,
        quiet: true,
    };
    let mut g = c.benchmark_group("study_modes_2000_variants");
    g.sample_size(10);
    g.bench_function("2_threads", |b| {
        b.iter(|| study(&file, &opts, &StudyFlags::default()).unwrap())
    });
    g.finish();
}

criterion_group!(benches, sweep_20, study_2000);
criterion_main!(benches);
