//! End-to-end RIS on the book's problem against the bare candidate loop.
//!
//! Throughput is per candidate. Run with `cargo bench --bench ris`.

use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use ris::{Resampler, Workspace};
use ris_kernels as kernels;

fn end_to_end(c: &mut Criterion) {
    let mut group = c.benchmark_group("ris");
    group
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(1))
        .sample_size(20);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    let mut workspace = Workspace::new();
    for (m, k) in kernels::END_TO_END {
        group.throughput(Throughput::Elements(m as u64));
        let id = format!("M{m}-K{k}");
        group.bench_function(BenchmarkId::new("bare-loop", &id), |b| {
            b.iter(|| kernels::book_bare_loop(m, &mut rng))
        });
        for (name, resampler) in [
            ("cdf-scan", Resampler::CdfScan),
            ("reservoir", Resampler::Reservoir),
        ] {
            let ris = kernels::book_estimator(m, k, resampler);
            group.bench_function(BenchmarkId::new(name, &id), |b| {
                b.iter(|| kernels::book_ris(&ris, &mut workspace, &mut rng))
            });
        }
    }
    group.finish();
}

criterion_group!(benches, end_to_end);
criterion_main!(benches);
