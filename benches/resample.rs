//! Resampling M pre-generated weights: every method against the bare sum.
//!
//! Throughput is per candidate. Run with `cargo bench --bench resample`.

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use rand::distr::Distribution;
use rand::distr::weighted::WeightedIndex;
use rand::{Rng, RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use ris::cdf::{self, AliasTable, Cdf};
use ris::{MultiReservoir, Reservoir};

const SIZES: [usize; 6] = [8, 32, 128, 1024, 10_000, 1_000_000];

fn weights(m: usize) -> Vec<f64> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(m as u64);
    (0..m).map(|_| rng.random::<f64>()).collect()
}

/// Chao's textbook rule: one uniform per candidate, accept with w/S.
fn chao_coin<R: Rng>(weights: &[f64], rng: &mut R) -> Option<usize> {
    let (mut sum, mut selected) = (0.0, None);
    for (i, &w) in weights.iter().enumerate() {
        sum += w;
        if rng.random::<f64>() * sum < w {
            selected = Some(i);
        }
    }
    selected
}

/// The jump rule with a plain running sum and a rounded threshold S/u:
/// what `Reservoir` would cost without compensation, scaling and exact
/// compares.
fn plain_jump<R: Rng>(weights: &[f64], rng: &mut R) -> Option<usize> {
    let (mut sum, mut threshold, mut selected) = (0.0, 0.0, None);
    for (i, &w) in weights.iter().enumerate() {
        if !(0.0..f64::INFINITY).contains(&w) {
            continue;
        }
        sum += w;
        if sum > threshold {
            selected = Some(i);
            threshold = sum / (1.0 - rng.random::<f64>());
        }
    }
    selected
}

fn multi<const K: usize>(weights: &[f64], rng: &mut Xoshiro256PlusPlus) -> usize {
    let mut r = MultiReservoir::<usize, K>::new();
    for (i, &w) in weights.iter().enumerate() {
        r.push(i, w, rng);
    }
    r.samples().sum()
}

fn resample(c: &mut Criterion) {
    let mut group = c.benchmark_group("resample");
    group
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(1))
        .sample_size(20);
    for m in SIZES {
        let w = weights(m);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        group.throughput(Throughput::Elements(m as u64));
        group.bench_with_input(BenchmarkId::new("bare-sum", m), &w, |b, w| {
            b.iter(|| black_box(w).iter().sum::<f64>())
        });
        group.bench_with_input(BenchmarkId::new("cdf-scan", m), &w, |b, w| {
            b.iter(|| cdf::scan(black_box(w), rng.random::<f64>()))
        });
        group.bench_with_input(BenchmarkId::new("cdf-table", m), &w, |b, w| {
            b.iter(|| Cdf::new(black_box(w)).unwrap().sample(&mut rng))
        });
        group.bench_with_input(BenchmarkId::new("alias-table", m), &w, |b, w| {
            b.iter(|| AliasTable::new(black_box(w)).unwrap().sample(&mut rng))
        });
        group.bench_with_input(BenchmarkId::new("rand-weighted-index", m), &w, |b, w| {
            b.iter(|| WeightedIndex::new(black_box(w)).unwrap().sample(&mut rng))
        });
        group.bench_with_input(BenchmarkId::new("chao-coin", m), &w, |b, w| {
            b.iter(|| chao_coin(black_box(w), &mut rng))
        });
        group.bench_with_input(BenchmarkId::new("plain-jump", m), &w, |b, w| {
            b.iter(|| plain_jump(black_box(w), &mut rng))
        });
        group.bench_with_input(BenchmarkId::new("reservoir", m), &w, |b, w| {
            b.iter(|| {
                let mut r = Reservoir::new();
                for (i, &x) in black_box(w).iter().enumerate() {
                    r.push(i, x, &mut rng);
                }
                r.into_sample()
            })
        });
        group.bench_with_input(BenchmarkId::new("multi-1", m), &w, |b, w| {
            b.iter(|| multi::<1>(black_box(w), &mut rng))
        });
        group.bench_with_input(BenchmarkId::new("multi-4", m), &w, |b, w| {
            b.iter(|| multi::<4>(black_box(w), &mut rng))
        });
        group.bench_with_input(BenchmarkId::new("multi-16", m), &w, |b, w| {
            b.iter(|| multi::<16>(black_box(w), &mut rng))
        });
        for k in [4, 16] {
            group.bench_with_input(BenchmarkId::new(format!("cdf-scan-x{k}"), m), &w, |b, w| {
                b.iter(|| {
                    (0..k)
                        .filter_map(|_| cdf::scan(black_box(w), rng.random::<f64>()))
                        .sum::<usize>()
                })
            });
        }
    }
    group.finish();
}

criterion_group!(benches, resample);
criterion_main!(benches);
