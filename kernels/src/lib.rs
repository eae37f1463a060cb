//! The measured kernels, shared by the library's criterion benches
//! (`benches/`, through a dev-dependency) and by `ris compare` (`cli/`), so
//! both time exactly the same code.
//!
//! Every kernel starts from the weights alone: a table-based baseline pays
//! for building its table on each call, since each candidate set is new.
//!
//! The package is not published.

#![forbid(unsafe_code)]
#![warn(missing_docs, missing_debug_implementations)]

use std::hint::black_box;

use rand::distr::Distribution;
use rand::distr::weighted::WeightedIndex;
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use ris::cdf::{self, AliasTable, Cdf};
use ris::problems::book::Book;
use ris::{Estimator, MultiReservoir, Problem, Resampler, Reservoir, Ris, Workspace};

/// The candidate counts of the resampling comparison.
pub const SIZES: [usize; 7] = [1, 8, 32, 128, 1024, 10_000, 1_000_000];

/// The (M, K) pairs of the end-to-end comparison: the candidate counts
/// renderers use (8 to 100) and a large one, each with K = 1, 4, 10 and 16.
pub const END_TO_END: [(usize, usize); 16] = [
    (8, 1),
    (8, 4),
    (8, 10),
    (8, 16),
    (32, 1),
    (32, 4),
    (32, 10),
    (32, 16),
    (100, 1),
    (100, 4),
    (100, 10),
    (100, 16),
    (10_000, 1),
    (10_000, 4),
    (10_000, 10),
    (10_000, 16),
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

/// One prefix-sum table, `Cdf::new`, and one draw from it.
pub fn cdf_table(w: &[f64], rng: &mut Xoshiro256PlusPlus) -> usize {
    Cdf::new(w).map(|t| t.sample(rng)).unwrap_or(0)
}

/// One alias table, `AliasTable::new`, and one draw from it.
pub fn alias_table(w: &[f64], rng: &mut Xoshiro256PlusPlus) -> usize {
    AliasTable::new(w).map(|t| t.sample(rng)).unwrap_or(0)
}

/// What a Rust user would pick instead: rand's `WeightedIndex`.
pub fn rand_weighted_index(w: &[f64], rng: &mut Xoshiro256PlusPlus) -> usize {
    WeightedIndex::new(w).map(|d| d.sample(rng)).unwrap_or(0)
}

/// The naive coin, Chao's rule as RTXDI writes it: one uniform per
/// candidate, a plain f64 running sum, accept when `u·S < w`.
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

/// pbrt-v4's rule (`util/sampling.h`, `WeightedReservoirSampler::Add`):
/// `weightSum += weight; p = weight / weightSum; if (u < p) keep`, one
/// uniform per candidate and a plain f64 running sum. A zero weight before
/// any positive one gives p = NaN, and `u < NaN` keeps nothing.
pub fn pbrt_coin(w: &[f64], rng: &mut Xoshiro256PlusPlus) -> usize {
    let (mut sum, mut selected) = (0.0, 0);
    for (i, &x) in w.iter().enumerate() {
        sum += x;
        let p = x / sum;
        if rng.random::<f64>() < p {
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

/// The library's `Reservoir`, one `push` per weight.
pub fn reservoir_push(w: &[f64], rng: &mut Xoshiro256PlusPlus) -> usize {
    let mut r = Reservoir::new();
    for (i, &x) in w.iter().enumerate() {
        r.push(i, x, rng);
    }
    r.into_sample().unwrap_or(0)
}

/// The library's `Reservoir`, all the weights in one `extend_with`.
pub fn reservoir_extend(w: &[f64], rng: &mut Xoshiro256PlusPlus) -> usize {
    let mut r = Reservoir::new();
    r.extend_with(w, |i| i, rng);
    r.into_sample().unwrap_or(0)
}

fn multi_push<const K: usize>(w: &[f64], rng: &mut Xoshiro256PlusPlus) -> usize {
    let mut r = MultiReservoir::<u32, K>::new();
    for (i, &x) in w.iter().enumerate() {
        r.push(i as u32, x, rng);
    }
    r.samples().map(|&i| i as usize).sum()
}

fn multi_extend<const K: usize>(w: &[f64], rng: &mut Xoshiro256PlusPlus) -> usize {
    let mut r = MultiReservoir::<u32, K>::new();
    r.extend_with(w, |i| i as u32, rng);
    r.samples().map(|&i| i as usize).sum()
}

/// The book's way to take K draws: K independent `cdf::scan`s, each
/// summing and rescanning the weights.
fn scans<const K: usize>(w: &[f64], rng: &mut Xoshiro256PlusPlus) -> usize {
    (0..K).filter_map(|_| cdf::scan(w, rng.random())).sum()
}

/// K draws from one prefix-sum table: `Cdf::new`, then K binary searches.
pub fn cdf_table_draws<const K: usize>(
    w: &[f64],
    rng: &mut Xoshiro256PlusPlus,
) -> Option<[usize; K]> {
    let table = Cdf::new(w).ok()?;
    Some(std::array::from_fn(|_| table.sample(rng)))
}

thread_local! {
    /// The prefix sums of `prefix_search_draws`, kept between calls as a
    /// renderer keeps a scratch buffer.
    static PREFIX: std::cell::RefCell<Vec<f64>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// K draws from prefix sums written into a reused buffer (no allocation
/// once it has grown), then K binary searches for the first prefix sum
/// above `u·Σw`: the CDF way without `Cdf::new`'s allocation. A zero
/// weight repeats the prefix sum before it, so it is never the first
/// above; a target rounded up to Σw takes the last positive weight.
pub fn prefix_search_draws<const K: usize>(
    w: &[f64],
    rng: &mut Xoshiro256PlusPlus,
) -> Option<[usize; K]> {
    PREFIX.with_borrow_mut(|prefix| {
        prefix.clear();
        let mut running = 0.0;
        prefix.extend(w.iter().map(|&x| {
            running += if (0.0..f64::INFINITY).contains(&x) {
                x
            } else {
                0.0
            };
            running
        }));
        if !(running > 0.0 && running < f64::INFINITY) {
            return None;
        }
        Some(std::array::from_fn(|_| {
            let target = rng.random::<f64>() * running;
            let i = prefix.partition_point(|&c| c <= target);
            if i < prefix.len() {
                i
            } else {
                w.iter()
                    .rposition(|&x| x > 0.0 && x < f64::INFINITY)
                    .expect("Σw is positive")
            }
        }))
    })
}

fn prefix_searches<const K: usize>(w: &[f64], rng: &mut Xoshiro256PlusPlus) -> usize {
    sum_draws(prefix_search_draws::<K>(w, rng))
}

/// K draws from one alias table: `AliasTable::new`, then K O(1) draws.
pub fn alias_table_draws<const K: usize>(
    w: &[f64],
    rng: &mut Xoshiro256PlusPlus,
) -> Option<[usize; K]> {
    let table = AliasTable::new(w).ok()?;
    Some(std::array::from_fn(|_| table.sample(rng)))
}

/// K draws by prefix sums merged with K sorted uniforms, O(M + K), no
/// allocation.
///
/// One pass sums the weights (finite and non-negative, as `Cdf::new`
/// requires). The sorted uniforms come from exponential spacings: with
/// E_1..E_{K+1} standard exponentials, u_(k) = (E_1 + … + E_k) / (E_1 + … +
/// E_{K+1}) are K sorted uniforms (Devroye 1986, V.2). A second pass runs
/// the prefix sum again and hands each target u_(k)·Σw to the first index
/// whose prefix sum exceeds it; the draws are then shuffled (Fisher–Yates)
/// so that every slot, not only the multiset, has the law w_i/Σw.
/// `None` when no weight is positive.
pub fn sorted_uniform_draws<const K: usize>(
    w: &[f64],
    rng: &mut Xoshiro256PlusPlus,
) -> Option<[usize; K]> {
    let total: f64 = w.iter().sum();
    if total.is_nan() || total <= 0.0 {
        return None;
    }
    // E = −ln(1 − u) with u ∈ [0, 1): finite, in [0, 37).
    let mut exponential = || -(1.0 - rng.random::<f64>()).ln();
    let mut spacings = [0.0; K];
    let mut running = 0.0;
    for s in &mut spacings {
        running += exponential();
        *s = running;
    }
    let spacings_total = running + exponential();
    let mut draws = merge_sorted(w, total, &spacings, spacings_total);
    for i in (1..K).rev() {
        draws.swap(i, rng.random_range(0..=i));
    }
    Some(draws)
}

/// The merge scan of [`sorted_uniform_draws`]: draw k is the first index
/// whose prefix sum exceeds `spacings[k] / spacings_total · total`, in
/// order. `spacings` must be non-decreasing and `total` the plain sum of
/// `w` in slice order.
///
/// A target that rounding pushes to `total` or above exceeds every prefix
/// sum; such draws take the last positive index, which the exact arithmetic
/// would have chosen (as `cdf::scan` does). A zero weight leaves the prefix
/// sum unchanged, so it never takes a draw, nor does any index out of range.
pub fn merge_sorted<const K: usize>(
    w: &[f64],
    total: f64,
    spacings: &[f64; K],
    spacings_total: f64,
) -> [usize; K] {
    let mut draws = [0; K];
    if K == 0 {
        return draws;
    }
    let scale = total / spacings_total;
    let mut k = 0;
    let mut running = 0.0;
    'scan: for (i, &x) in w.iter().enumerate() {
        running += x;
        while running > spacings[k] * scale {
            draws[k] = i;
            k += 1;
            if k == K {
                break 'scan;
            }
        }
    }
    if k < K {
        let last = w.iter().rposition(|&x| x > 0.0).unwrap_or(0);
        draws[k..].fill(last);
    }
    draws
}

fn sum_draws<const K: usize>(draws: Option<[usize; K]>) -> usize {
    draws.map_or(0, |d| d.iter().sum())
}

fn cdf_tables<const K: usize>(w: &[f64], rng: &mut Xoshiro256PlusPlus) -> usize {
    sum_draws(cdf_table_draws::<K>(w, rng))
}

fn alias_tables<const K: usize>(w: &[f64], rng: &mut Xoshiro256PlusPlus) -> usize {
    sum_draws(alias_table_draws::<K>(w, rng))
}

fn sorted_uniforms<const K: usize>(w: &[f64], rng: &mut Xoshiro256PlusPlus) -> usize {
    sum_draws(sorted_uniform_draws::<K>(w, rng))
}

/// Every resampling kernel: name, draws K, function. The first is the
/// limit (the floor: a bare sum of the weights).
pub const RESAMPLERS: [(&str, usize, Kernel); 27] = [
    ("bare-sum", 1, bare_sum),
    ("cdf-scan", 1, cdf_scan),
    ("cdf-table", 1, cdf_table),
    ("prefix-search", 1, prefix_searches::<1>),
    ("alias-table", 1, alias_table),
    ("sorted-uniforms", 1, sorted_uniforms::<1>),
    ("rand-weighted-index", 1, rand_weighted_index),
    ("chao-coin", 1, chao_coin),
    ("pbrt-coin", 1, pbrt_coin),
    ("plain-jump", 1, plain_jump),
    ("reservoir", 1, reservoir_push),
    ("reservoir-extend", 1, reservoir_extend),
    ("multi", 1, multi_push::<1>),
    ("cdf-scan", 4, scans::<4>),
    ("cdf-table", 4, cdf_tables::<4>),
    ("prefix-search", 4, prefix_searches::<4>),
    ("alias-table", 4, alias_tables::<4>),
    ("sorted-uniforms", 4, sorted_uniforms::<4>),
    ("multi", 4, multi_push::<4>),
    ("multi-extend", 4, multi_extend::<4>),
    ("cdf-scan", 16, scans::<16>),
    ("cdf-table", 16, cdf_tables::<16>),
    ("prefix-search", 16, prefix_searches::<16>),
    ("alias-table", 16, alias_tables::<16>),
    ("sorted-uniforms", 16, sorted_uniforms::<16>),
    ("multi", 16, multi_push::<16>),
    ("multi-extend", 16, multi_extend::<16>),
];

/// The CDF ways a user would pick to take K draws: K × `cdf::scan` (the
/// book's), one `Cdf` and K samples, prefix sums in a reused buffer and K
/// binary searches, one `AliasTable` and K samples, prefix
/// sums merged with K sorted uniforms, and rand's `WeightedIndex` (K = 1
/// only). At each (M, K) the fastest of these is the "best CDF way".
pub const CDF_WAYS: [&str; 6] = [
    "cdf-scan",
    "cdf-table",
    "prefix-search",
    "alias-table",
    "sorted-uniforms",
    "rand-weighted-index",
];

/// The weights of [`weights`] rounded to `f32`, as a renderer keeps them.
pub fn weights_f32(m: usize) -> Vec<f32> {
    weights(m).into_iter().map(|w| w as f32).collect()
}

/// A resampler over `f32` weights in memory.
pub type KernelF32 = fn(&[f32], &mut Xoshiro256PlusPlus) -> usize;

/// pbrt-v4's rule in pbrt's own precision (`Float` is `f32` by default):
/// an `f32` running sum, `p = weight / weightSum` in `f32`, and one `f32`
/// uniform per candidate.
pub fn pbrt_coin_f32(w: &[f32], rng: &mut Xoshiro256PlusPlus) -> usize {
    let (mut sum, mut selected) = (0.0f32, 0);
    for (i, &x) in w.iter().enumerate() {
        sum += x;
        let p = x / sum;
        if rng.random::<f32>() < p {
            selected = i;
        }
    }
    selected
}

/// The library's `Reservoir`, one `push` per `f32` weight.
pub fn reservoir_push_f32(w: &[f32], rng: &mut Xoshiro256PlusPlus) -> usize {
    let mut r = Reservoir::new();
    for (i, &x) in w.iter().enumerate() {
        r.push(i, x, rng);
    }
    r.into_sample().unwrap_or(0)
}

/// The library's `Reservoir`, all the `f32` weights in one `extend_with`.
pub fn reservoir_extend_f32(w: &[f32], rng: &mut Xoshiro256PlusPlus) -> usize {
    let mut r = Reservoir::new();
    r.extend_with(w, |i| i, rng);
    r.into_sample().unwrap_or(0)
}

/// The one-draw kernels on `f32` weights: name and function. The first,
/// pbrt's rule in `f32`, is their baseline.
pub const RESAMPLERS_F32: [(&str, KernelF32); 3] = [
    ("pbrt-coin-f32", pbrt_coin_f32),
    ("reservoir-f32", reservoir_push_f32),
    ("reservoir-extend-f32", reservoir_extend_f32),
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

#[cfg(test)]
mod tests {
    use super::*;

    type Draws<const K: usize> = fn(&[f64], &mut Xoshiro256PlusPlus) -> Option<[usize; K]>;

    fn draw_kernels<const K: usize>() -> [(&'static str, Draws<K>); 4] {
        [
            ("cdf-table", cdf_table_draws::<K>),
            ("prefix-search", prefix_search_draws::<K>),
            ("alias-table", alias_table_draws::<K>),
            ("sorted-uniforms", sorted_uniform_draws::<K>),
        ]
    }

    /// Weight vectors with zeros first, last, between, alone, and tiny.
    const VECTORS: [&[f64]; 6] = [
        &[1.0],
        &[0.0, 0.0, 2.0, 0.0],
        &[0.0, 1.0, 0.0, 0.0, 3.0, 0.0, 2.0, 0.0, 0.0],
        &[5e-324, 0.0, 5e-324],
        &[1.0, 1e-300, 1e300, 0.0],
        &[0.25; 7],
    ];

    fn only_positive<const K: usize>() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
        for w in VECTORS {
            for (name, kernel) in draw_kernels::<K>() {
                for _ in 0..2000 {
                    let draws = kernel(w, &mut rng).expect("a positive weight");
                    for i in draws {
                        assert!(i < w.len() && w[i] > 0.0, "{name} K={K} {w:?}: {i}");
                    }
                }
                assert_eq!(kernel(&[0.0, 0.0], &mut rng), None, "{name}");
                assert_eq!(kernel(&[], &mut rng), None, "{name}");
            }
        }
    }

    #[test]
    fn k_draw_baselines_return_only_positive_weights() {
        only_positive::<1>();
        only_positive::<4>();
        only_positive::<16>();
    }

    #[test]
    fn coins_return_only_positive_weights() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(8);
        for w in VECTORS
            .into_iter()
            .filter(|w| w.iter().sum::<f64>().is_normal())
        {
            for _ in 0..2000 {
                for (name, i) in [
                    ("chao", chao_coin(w, &mut rng)),
                    ("pbrt", pbrt_coin(w, &mut rng)),
                ] {
                    assert!(w[i] > 0.0, "{name} {w:?}: {i}");
                }
            }
        }
    }

    /// Targets at or past Σw by rounding (here u_(k) = 1 exactly, E_{K+1} =
    /// 0) take the last positive index, never a trailing zero weight.
    #[test]
    fn merge_guards_the_end_of_the_scan() {
        let w = [0.0, 1.0, 2.0, 0.0, 0.0];
        assert_eq!(
            merge_sorted(&w, 3.0, &[0.0, 1.0, 2.0, 2.0], 2.0),
            [1, 2, 2, 2]
        );
        assert_eq!(
            merge_sorted(&w, 3.0, &[0.0, 0.3, 0.34, 1.0], 1.0),
            [1, 1, 2, 2]
        );
        assert_eq!(merge_sorted(&w, 3.0, &[3.0; 3], 1.0), [2, 2, 2]);
    }

    /// Per-slot frequencies against w_i/Σw. Each of the K × 4 cells is a
    /// Binomial(N, p_i) count, held to 6 standard deviations: about 2e-9
    /// false alarms per cell (normal two-sided tail), and the seed is fixed,
    /// so the outcome is deterministic. Checking every slot, not the pooled
    /// counts, also checks the shuffle: unshuffled, slot 0 would hold the
    /// smallest order statistic and favour index 0.
    fn slot_frequencies<const K: usize>(
        kernel: impl Fn(&[f64], &mut Xoshiro256PlusPlus) -> Option<[usize; K]>,
        n: usize,
        seed: u64,
        name: &str,
    ) {
        let w = [1.0, 2.0, 3.0, 4.0];
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let mut counts = [[0usize; 4]; K];
        for _ in 0..n {
            for (slot, i) in kernel(&w, &mut rng).unwrap().into_iter().enumerate() {
                counts[slot][i] += 1;
            }
        }
        for (slot, row) in counts.iter().enumerate() {
            for (i, &c) in row.iter().enumerate() {
                let p = w[i] / 10.0;
                let (mean, sd) = (n as f64 * p, (n as f64 * p * (1.0 - p)).sqrt());
                assert!(
                    (c as f64 - mean).abs() < 6.0 * sd,
                    "{name} K={K} slot {slot} index {i}: {c} against {mean} ± {sd}"
                );
            }
        }
    }

    #[test]
    fn sorted_uniforms_have_the_law_in_every_slot() {
        slot_frequencies::<1>(sorted_uniform_draws::<1>, 200_000, 1, "sorted");
        slot_frequencies::<4>(sorted_uniform_draws::<4>, 100_000, 2, "sorted");
        slot_frequencies::<16>(sorted_uniform_draws::<16>, 50_000, 3, "sorted");
    }

    /// The same 6-sd frequency bound for pbrt-v4's rule in `f32`, and
    /// for the library's `f32` kernels, on the same weights (exact in
    /// `f32`).
    #[test]
    fn f32_kernels_have_the_law() {
        for (seed, (name, kernel)) in (5..).zip(RESAMPLERS_F32) {
            let f32_kernel = |w: &[f64], rng: &mut Xoshiro256PlusPlus| {
                let w: Vec<f32> = w.iter().map(|&x| x as f32).collect();
                Some([kernel(&w, rng)])
            };
            slot_frequencies::<1>(f32_kernel, 200_000, seed, name);
        }
    }

    /// The same 6-sd frequency bound for pbrt-v4's rule (slot 0 only).
    #[test]
    fn pbrt_coin_has_the_law() {
        slot_frequencies::<1>(|w, rng| Some([pbrt_coin(w, rng)]), 200_000, 4, "pbrt");
    }
}
