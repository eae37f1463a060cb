//! Resampling M pre-generated weights: every method against the bare sum.
//!
//! Throughput is per candidate. Run with `cargo bench --bench resample`;
//! `ris compare` prints the same comparison as ratios in one table.

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use ris_kernels as kernels;

fn resample(c: &mut Criterion) {
    let mut group = c.benchmark_group("resample");
    group
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(1))
        .sample_size(20);
    for m in kernels::SIZES {
        let w = kernels::weights(m);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        group.throughput(Throughput::Elements(m as u64));
        for (name, draws, kernel) in kernels::RESAMPLERS {
            let id = if draws == 1 {
                name.to_string()
            } else {
                format!("{name}-{draws}")
            };
            group.bench_with_input(BenchmarkId::new(id, m), &w, |b, w| {
                b.iter(|| kernel(black_box(w), &mut rng))
            });
        }
    }
    group.finish();
}

criterion_group!(benches, resample);
criterion_main!(benches);
