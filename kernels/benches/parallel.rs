//! A batch of N RIS estimates with rayon on 1 and 2 threads.
//!
//! Run with `cargo bench --bench parallel`; the ratio of the two times is
//! the scaling.

use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use ris::problems::book::Book;
use ris::{Estimator, Ris};

fn parallel(c: &mut Criterion) {
    let mut group = c.benchmark_group("parallel");
    group
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3))
        .sample_size(10);
    let (m, n) = (100, 20_000);
    let ris = Ris::new(m, 1).expect("M, K ≥ 1");
    group.throughput(Throughput::Elements((m * n) as u64));
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("a thread pool");
        group.bench_function(BenchmarkId::new("book-M100", threads), |b| {
            b.iter(|| pool.install(|| ris.run(&Book::new(), n, 1).expect("N ≥ 1").mean))
        });
    }
    group.finish();
}

criterion_group!(benches, parallel);
criterion_main!(benches);
