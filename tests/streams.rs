//! Keyed streams (`ris::stream::keyed`): the streams of neighbouring keys
//! and seeds are uniform and uncorrelated.
//!
//! Each test builds the joint table of (u, v) over 16 × 16 cells, where u
//! is the i-th 53-bit uniform of one stream and v the i-th of its
//! neighbour's, for positions i in 0..8 and 2¹⁵ neighbour pairs: 2¹⁸ pairs
//! per table, 1024 expected per cell. Under independence and uniformity
//! every cell has probability 1/256.
//!
//! Statistical thresholds: every test fails at p < 1e-6 (`common::ALPHA`);
//! each `goodness_of_fit` call is two tests (the pooled chi-square and the
//! exact tail test of rare cells). Four neighbour tables and two marginal
//! tables make 12 tests, so the Bonferroni bound on a false alarm in a run
//! is 1.2e-5. The seeds are fixed, so a run is deterministic.

mod common;

use common::{ALPHA, chi_square_power, goodness_of_fit};
use rand::Rng;
use ris::stream::keyed;

/// Neighbour pairs per table.
const PAIRS: u64 = 1 << 15;
/// Outputs compared per pair: the first ones are where weak seedings
/// show their correlation.
const POSITIONS: usize = 8;
/// Cells per axis.
const SIDE: usize = 16;

/// The first `POSITIONS` outputs of a stream, as cell indices on one axis.
fn cells(mut stream: impl Rng) -> [usize; POSITIONS] {
    core::array::from_fn(|_| (stream.next_u64() >> (64 - 4)) as usize)
}

/// The joint table of `(a(n), b(n))` over `n` in `0..PAIRS`, position by
/// position.
fn joint<A: Rng, B: Rng>(a: impl Fn(u64) -> A, b: impl Fn(u64) -> B) -> Vec<u64> {
    let mut table = vec![0u64; SIDE * SIDE];
    for n in 0..PAIRS {
        for (u, v) in cells(a(n)).into_iter().zip(cells(b(n))) {
            table[u * SIDE + v] += 1;
        }
    }
    table
}

fn uniform(cells: usize) -> Vec<f64> {
    vec![1.0 / cells as f64; cells]
}

/// Consecutive keys (pixel x and x + 1) under one seed are independent.
#[test]
fn consecutive_keys_are_uncorrelated() {
    let table = joint(|k| keyed(11, k), |k| keyed(11, k + 1));
    let p = goodness_of_fit(&table, &uniform(SIDE * SIDE));
    assert!(p >= ALPHA, "p = {p:e}");
}

/// Keys that differ in one high bit (the same pixel in the next frame,
/// with the frame packed above bit 40) are independent.
#[test]
fn keys_one_high_bit_apart_are_uncorrelated() {
    let table = joint(|k| keyed(11, k), |k| keyed(11, k ^ (1 << 40)));
    let p = goodness_of_fit(&table, &uniform(SIDE * SIDE));
    assert!(p >= ALPHA, "p = {p:e}");
}

/// Consecutive seeds with the same key are independent.
#[test]
fn consecutive_seeds_are_uncorrelated() {
    let table = joint(|s| keyed(s, 5), |s| keyed(s + 1, 5));
    let p = goodness_of_fit(&table, &uniform(SIDE * SIDE));
    assert!(p >= ALPHA, "p = {p:e}");
}

/// Swapping seed and key gives an independent stream: the two halves of
/// the state are not filled alike.
#[test]
fn seed_and_key_swapped_are_uncorrelated() {
    let table = joint(|n| keyed(n, n + 3), |n| keyed(n + 3, n));
    let p = goodness_of_fit(&table, &uniform(SIDE * SIDE));
    assert!(p >= ALPHA, "p = {p:e}");
}

/// Each stream's outputs are uniform: the first eight outputs of keys
/// 0..2¹⁵, and of seeds 0..2¹⁵ with key 0, over 256 cells of 8 bits.
#[test]
fn keyed_outputs_are_uniform() {
    let streams: [fn(u64) -> rand_xoshiro::Xoshiro256PlusPlus; 2] =
        [|n| keyed(3, n), |n| keyed(n, 0)];
    for stream in streams {
        let mut table = vec![0u64; 256];
        for n in 0..PAIRS {
            let mut rng = stream(n);
            for _ in 0..POSITIONS {
                table[(rng.next_u64() >> 56) as usize] += 1;
            }
        }
        let p = goodness_of_fit(&table, &uniform(256));
        assert!(p >= ALPHA, "p = {p:e}");
    }
}

/// The power of the neighbour tables, computed: if one pair in 100 had
/// equal outputs (a partial collision of streams), the diagonal cells
/// would hold (1 − ε)/256 + ε/16 and the others (1 − ε)/256, a
/// noncentrality of λ = n·Σ(q − p)²/p = 15·n·ε² = 393 at n = 2¹⁸ and
/// ε = 0.01, detected with power above 0.999 at α = 1e-6. A weak seeding
/// that correlates the top bits of neighbours (the failure these tests
/// guard against) is detected too: a broken map that fills the state from
/// `key` alone, `seed` unused, fails `consecutive_seeds_are_uncorrelated`.
#[test]
fn stated_power_holds() {
    let n = (PAIRS as usize * POSITIONS) as f64;
    let epsilon: f64 = 0.01;
    let cells = (SIDE * SIDE) as f64;
    let p = 1.0 / cells;
    let diagonal = (1.0 - epsilon) * p + epsilon / SIDE as f64;
    let off = (1.0 - epsilon) * p;
    let lambda = n
        * (SIDE as f64 * (diagonal - p).powi(2) / p
            + (cells - SIDE as f64) * (off - p).powi(2) / p);
    assert!((lambda - 15.0 * n * epsilon * epsilon).abs() < 1e-6 * lambda);
    let power = chi_square_power(SIDE * SIDE - 1, ALPHA, lambda);
    assert!(power > 0.999, "power {power}");
}
