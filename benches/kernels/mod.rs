//! The measured kernels, shared by the criterion benches and `ris compare`,
//! so both time exactly the same code.

#![allow(dead_code)]

use std::hint::black_box;

use rand::distr::Distribution;
use rand::distr::weighted::WeightedIndex;
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use ris::cdf::{self, AliasTable, Cdf};
use ris::problems::book::Book;
use ris::{Estimator, MultiReservoir, Problem, Resampler, Reservoir, Ris, Workspace};

/// The candidate counts of the resampling comparison.
pub const SIZES: [usize; 6] = [8, 32, 128, 1024, 10_000, 1_000_000];

/// The (M, K) pairs of the end-to-end comparison.
pub const END_TO_END: [(usize, usize); 6] = [
    (8, 1),
    (8, 10),
    (100, 1),
    (100, 10),
    (10_000, 1),
    (10_000, 10),
];

/// M uniform weights in [0, 1), fixed by M.
pub fn weights(m: usize) -> Vec<f64> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(m as u64);
    (0..m).map(|_| rng.random::<f64>()).collect()
}

/// A resampler over weights in memory: returns an index (or a sum of
/// indices for several draws) so the work cannot be optimised away.
pub type Kernel = fn(&[f64], &mut Xoshiro256PlusPlus) -> usize;

/// The limit: one pass that only sums the weights.
pub fn bare_sum(w: &[f64], _: &mut Xoshiro256PlusPlus) -> usize {
    black_box(w.iter().sum::<f64>()) as usize
}

/// The book's method: sum, then scan for u·Σw.
pub fn cdf_scan(w: &[f64], rng: &mut Xoshiro256PlusPlus) -> usize {
    cdf::scan(w, rng.random()).unwrap_or(0)
}

pub fn cdf_table(w: &[f64], rng: &mut Xoshiro256PlusPlus) -> usize {
    Cdf::new(w).map(|t| t.sample(rng)).unwrap_or(0)
}

pub fn alias_table(w: &[f64], rng: &mut Xoshiro256PlusPlus) -> usize {
    AliasTable::new(w).map(|t| t.sample(rng)).unwrap_or(0)
}

/// What a Rust user would pick instead: rand's `WeightedIndex`.
pub fn rand_weighted_index(w: &[f64], rng: &mut Xoshiro256PlusPlus) -> usize {
    WeightedIndex::new(w).map(|d| d.sample(rng)).unwrap_or(0)
}

/// Chao's textbook rule: one uniform per candidate, accept with w/S.
pub fn chao_coin(w: &[f64], rng: &mut Xoshiro256PlusPlus) -> usize {
    let (mut sum, mut selected) = (0.0, 0);
    for (i, &x) in w.iter().enumerate() {
        sum += x;
        if rng.random::<f64>() * sum < x {
            selected = i;
        }
    }
    selected
}

/// The jump rule with a plain running sum and a rounded threshold S/u:
/// what `Reservoir` would cost without compensation, scaling and exact
/// compares.
pub fn plain_jump(w: &[f64], rng: &mut Xoshiro256PlusPlus) -> usize {
    let (mut sum, mut threshold, mut selected) = (0.0, 0.0, 0);
    for (i, &x) in w.iter().enumerate() {
        if !(0.0..f64::INFINITY).contains(&x) {
            continue;
        }
        sum += x;
        if sum > threshold {
            selected = i;
            threshold = sum / (1.0 - rng.random::<f64>());
        }
    }
    selected
}

pub fn reservoir_push(w: &[f64], rng: &mut Xoshiro256PlusPlus) -> usize {
    let mut r = Reservoir::new();
    for (i, &x) in w.iter().enumerate() {
        r.push(i, x, rng);
    }
    r.into_sample().unwrap_or(0)
}

pub fn reservoir_extend(w: &[f64], rng: &mut Xoshiro256PlusPlus) -> usize {
    let mut r = Reservoir::new();
    r.extend_with(w, |i| i, rng);
    r.into_sample().unwrap_or(0)
}

fn multi_push<const K: usize>(w: &[f64], rng: &mut Xoshiro256PlusPlus) -> usize {
    let mut r = MultiReservoir::<usize, K>::new();
    for (i, &x) in w.iter().enumerate() {
        r.push(i, x, rng);
    }
    r.samples().sum()
}

fn multi_extend<const K: usize>(w: &[f64], rng: &mut Xoshiro256PlusPlus) -> usize {
    let mut r = MultiReservoir::<usize, K>::new();
    r.extend_with(w, |i| i, rng);
    r.samples().sum()
}

fn scans<const K: usize>(w: &[f64], rng: &mut Xoshiro256PlusPlus) -> usize {
    (0..K).filter_map(|_| cdf::scan(w, rng.random())).sum()
}

/// Every resampling kernel: name, draws K, function. The first is the limit.
pub const RESAMPLERS: [(&str, usize, Kernel); 16] = [
    ("bare-sum", 1, bare_sum),
    ("cdf-scan", 1, cdf_scan),
    ("cdf-table", 1, cdf_table),
    ("alias-table", 1, alias_table),
    ("rand-weighted-index", 1, rand_weighted_index),
    ("chao-coin", 1, chao_coin),
    ("plain-jump", 1, plain_jump),
    ("reservoir", 1, reservoir_push),
    ("reservoir-extend", 1, reservoir_extend),
    ("multi", 1, multi_push::<1>),
    ("multi", 4, multi_push::<4>),
    ("multi", 16, multi_push::<16>),
    ("multi-extend", 4, multi_extend::<4>),
    ("multi-extend", 16, multi_extend::<16>),
    ("cdf-scan", 4, scans::<4>),
    ("cdf-scan", 16, scans::<16>),
];

/// The end-to-end limit on the book's problem: draw M candidates, weigh and
/// sum them, select nothing.
pub fn book_bare_loop(m: usize, rng: &mut Xoshiro256PlusPlus) -> f64 {
    let book = Book::new();
    let mut sum = 0.0;
    for _ in 0..m {
        let c = book.draw(rng);
        sum += book.target(&c.sample) / c.pdf;
    }
    sum
}

/// One RIS estimate on the book's problem.
pub fn book_ris(ris: &Ris, workspace: &mut Workspace<f64>, rng: &mut Xoshiro256PlusPlus) -> f64 {
    ris.estimate(&Book::new(), workspace, rng).value
}

/// The estimator of an end-to-end row.
pub fn book_estimator(m: usize, k: usize, resampler: Resampler) -> Ris {
    Ris::new(m, k).expect("M, K ≥ 1").with_resampler(resampler)
}
