//! Numerical robustness at the extremes: overflow, subnormals, dynamic
//! range, long streams, uniform resolution and invalid input.
//!
//! Each section also runs the naive implementation the README compares
//! against, and asserts how it fails, so the README's table is measured.
//!
//! Statistical thresholds: every chi-square test fails at p < 1e-6
//! (`common::ALPHA`), and each `goodness_of_fit` call is two tests (the
//! pooled chi-square and the exact tail test of the rare cells). This file
//! makes 54 calls (7 × 7 in `assert_every_sampler_fits`, one for the scan
//! of subnormals, three for drift and one for the 10⁸ run that `.ci/run`
//! adds), 108 tests, so a false alarm in a run has probability below
//! 1.1e-4. The mutants it must reject (the naive samplers, the shifted
//! sampler) can instead be missed: each such miss probability is stated
//! where it is asserted. Seeds are fixed.

mod common;

use common::{ALPHA, Scripted, counts, goodness_of_fit, probabilities};
use rand::distr::Distribution;
use rand::{Rng, RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use ris::cdf::{self, AliasTable, Cdf};
use ris::problems::book::Book;
use ris::{
    Candidate, Estimator, MultiReservoir, Problem, Resampler, Reservoir, Ris, WeightError,
    Workspace,
};

const TRIALS: usize = 20_000;

fn rng(seed: u64) -> Xoshiro256PlusPlus {
    Xoshiro256PlusPlus::seed_from_u64(seed)
}

fn reservoir_of(weights: &[f64], rng: &mut Xoshiro256PlusPlus) -> Reservoir<usize> {
    let mut r = Reservoir::new();
    for (i, &w) in weights.iter().enumerate() {
        r.push(i, w, rng);
    }
    r
}

/// Every resampler's frequencies on `weights` fit `w_i / Σw`, and zero
/// weights are never selected; merges of two halves too.
fn assert_every_sampler_fits(weights: &[f64], seed: u64) {
    let law = probabilities(weights);
    let n = weights.len();
    let mut rng = rng(seed);
    let check = |name: &str, c: Vec<u64>| {
        for (i, &k) in c.iter().enumerate() {
            assert!(
                weights[i] > 0.0 || k == 0,
                "{name} selected zero weight {i}"
            );
        }
        let p = goodness_of_fit(&c, &law);
        assert!(
            p >= ALPHA,
            "{name}: p = {p:e}, counts {c:?} for {weights:?}"
        );
    };
    check(
        "Reservoir",
        counts(n, TRIALS, |_| reservoir_of(weights, &mut rng).into_sample()),
    );
    check(
        "merged halves",
        counts(n, TRIALS, |_| {
            let (a, b) = weights.split_at(n / 2);
            let mut left = reservoir_of(a, &mut rng);
            let mut right = Reservoir::new();
            for (i, &w) in b.iter().enumerate() {
                right.push(a.len() + i, w, &mut rng);
            }
            left.merge(right, &mut rng);
            left.into_sample()
        }),
    );
    let mut slot = vec![vec![0u64; n]; 2];
    for _ in 0..TRIALS {
        let mut r = MultiReservoir::<usize, 2>::new();
        for (i, &w) in weights.iter().enumerate() {
            r.push(i, w, &mut rng);
        }
        for (k, &i) in r.samples().enumerate() {
            slot[k][i] += 1;
        }
    }
    check("MultiReservoir slot 0", slot[0].clone());
    check("MultiReservoir slot 1", slot[1].clone());
    check(
        "cdf::scan",
        counts(n, TRIALS, |_| cdf::scan(weights, rng.random())),
    );
    let table = Cdf::new(weights).unwrap();
    check("Cdf", counts(n, TRIALS, |_| Some(table.sample(&mut rng))));
    let table = AliasTable::new(weights).unwrap();
    check(
        "AliasTable",
        counts(n, TRIALS, |_| Some(table.sample(&mut rng))),
    );
}

/// The naive jump rule: a plain running sum and a rounded threshold S/u.
fn naive_reservoir(weights: &[f64], rng: &mut impl Rng) -> Option<usize> {
    let (mut sum, mut threshold, mut selected) = (0.0, 0.0, None);
    for (i, &w) in weights.iter().enumerate() {
        sum += w;
        if sum > threshold {
            selected = Some(i);
            threshold = sum / (1.0 - rng.random::<f64>());
        }
    }
    selected
}

// 1. Overflow.

/// Weights near f64::MAX keep the law: [MAX, MAX, MAX/2] gives 0.4/0.4/0.2
/// in every resampler, where the naive reservoir's threshold overflows and
/// it keeps the first candidate.
#[test]
fn weights_near_max_keep_the_law() {
    let weights = [f64::MAX, f64::MAX, f64::MAX / 2.0];
    assert_every_sampler_fits(&weights, 1);
    let mut rng = rng(2);
    let naive = counts(3, TRIALS, |_| naive_reservoir(&weights, &mut rng));
    // Its threshold MAX/(1 − u) is +inf unless u = 0 (probability 2⁻⁵³),
    // and inf > inf is false: index 0 in every trial.
    assert_eq!(naive[0], TRIALS as u64, "naive: {naive:?}");
}

/// The weight sum never overflows internally: four weights of MAX give
/// W = 1 for g = MAX, `weight_sum()` is +inf only because the true sum
/// exceeds MAX, and `log_weight_sum()` is exact. The naive sum is inf.
#[test]
fn sums_past_max_stay_exact() {
    let mut rng = rng(3);
    let mut r = Reservoir::new();
    let mut m = MultiReservoir::<usize, 3>::new();
    for i in 0..4 {
        r.push(i, f64::MAX, &mut rng);
        m.push(i, f64::MAX, &mut rng);
    }
    let log = f64::MAX.ln() + 4f64.ln();
    for (w, sum, ln, p) in [
        (
            r.contribution_weight(f64::MAX),
            r.weight_sum(),
            r.log_weight_sum(),
            r.sample_probability(),
        ),
        (
            m.contribution_weight(f64::MAX),
            m.weight_sum(),
            m.log_weight_sum(),
            m.sample_probability(1),
        ),
    ] {
        assert!((w - 1.0).abs() < 1e-15, "W = {w}");
        assert_eq!(sum, f64::INFINITY);
        assert!((ln - log).abs() < 1e-12);
        assert_eq!(p, 0.25);
    }
    let naive_sum: f64 = [f64::MAX; 4].iter().sum();
    assert_eq!(naive_sum, f64::INFINITY, "naive Σw");
    assert!((naive_sum / (4.0 * f64::MAX)).is_nan(), "naive W = inf/inf");
    // M·g overflowing: Σw = 1e300 over M = 10⁴ candidates and g = 1e306
    // give W = 1e-10, where the naive Σw / (M·g) is 0.
    let mut r = Reservoir::new();
    r.push(0, 1e300, &mut rng);
    for i in 1..10_000 {
        r.push(i, 0.0, &mut rng);
    }
    let m = r.candidates() as f64;
    let w = r.contribution_weight(1e306);
    assert!((w / (1e300 / 1e306 / m) - 1.0).abs() < 1e-14, "{w}");
    assert_eq!(1e300 / (m * 1e306), 0.0, "naive: M·g overflows");
    // A sum below MAX is reported as it is.
    let mut r = Reservoir::new();
    r.push(0, f64::MAX / 2.0, &mut rng);
    r.push(1, f64::MAX / 4.0, &mut rng);
    assert_eq!(r.weight_sum(), 0.75 * f64::MAX);
    // Merging two reservoirs of 2·MAX each: Σw = 4·MAX, exactly.
    let (mut a, mut b) = (Reservoir::new(), Reservoir::new());
    for i in 0..2 {
        a.push(i, f64::MAX, &mut rng);
        b.push(i + 2, f64::MAX, &mut rng);
    }
    a.merge(b, &mut rng);
    assert!((a.log_weight_sum() - log).abs() < 1e-12);
    assert!((a.contribution_weight(f64::MAX) - 1.0).abs() < 1e-15);
    // Sums far past MAX: 10⁶ weights of MAX.
    let mut r = Reservoir::new();
    for i in 0..1_000_000 {
        r.push(i, f64::MAX, &mut rng);
    }
    assert!((r.log_weight_sum() - (f64::MAX.ln() + 1e6f64.ln())).abs() < 1e-9);
    assert!((r.contribution_weight(f64::MAX) - 1.0).abs() < 1e-12);
}

// 2. Subnormals.

/// Subnormal weights select correctly against zeros and each other, and W
/// with a subnormal target is right: 8 × 5e-324 with g = 5e-324 gives 1.
#[test]
fn subnormal_weights_select_correctly() {
    assert_every_sampler_fits(&[5e-324, 0.0, 1e-310, 0.0, 5e-324, 3e-323], 4);
    assert_every_sampler_fits(&[5e-324; 8], 5);
    let mut rng = rng(6);
    let mut r = Reservoir::new();
    let mut m = MultiReservoir::<usize, 2>::new();
    for i in 0..8 {
        r.push(i, 5e-324, &mut rng);
        m.push(i, 5e-324, &mut rng);
    }
    assert_eq!(r.contribution_weight(5e-324), 1.0);
    assert_eq!(m.contribution_weight(5e-324), 1.0);
    assert_eq!(r.sample_probability(), 0.125);
    // Three candidates of 5e-324 and one of 1e-310, g = 5e-324.
    let mut r = Reservoir::new();
    for i in 0..3 {
        r.push(i, 5e-324, &mut rng);
    }
    r.push(3, 1e-310, &mut rng);
    let exact = (3.0 * 5e-324 + 1e-310) / 5e-324 / 4.0;
    assert!((r.contribution_weight(5e-324) / exact - 1.0).abs() < 1e-15);
}

/// In the subnormal range u·Σw rounds to whole units of 5e-324. On
/// [0, 5e-324, 5e-324] the book's scan then finds no running sum above
/// u·Σw for u ≥ 3/4 and falls back to index 0, of weight 0, a quarter of
/// the time; ours scales the weights first and keeps the law (½, ½).
#[test]
fn subnormal_scan_keeps_full_precision() {
    fn book_scan(weights: &[f64], u: f64) -> usize {
        let total: f64 = weights.iter().sum();
        let mut running = 0.0;
        for (i, &w) in weights.iter().enumerate() {
            running += w;
            if running > u * total {
                return i;
            }
        }
        0
    }
    let weights = [0.0, 5e-324, 5e-324];
    let mut rng = rng(7);
    let naive = counts(3, TRIALS, |_| Some(book_scan(&weights, rng.random())));
    // A quarter of 20 000 is 5000 (sd 61): the zero weight is picked.
    assert!(
        (naive[0] as f64 - 5000.0).abs() < 6.0 * 61.3,
        "naive: {naive:?}"
    );
    let ours = counts(3, TRIALS, |_| cdf::scan(&weights, rng.random()));
    assert_eq!(ours[0], 0);
    assert!(
        goodness_of_fit(&ours, &[0.0, 0.5, 0.5]) >= ALPHA,
        "{ours:?}"
    );
}

/// rand 0.10's `WeightedIndex` picks the zero weight of [5e-324, 0] about
/// half the time; every resampler here never does.
#[test]
fn smallest_subnormal_against_zero() {
    let weights = [5e-324, 0.0];
    let mut rng = rng(8);
    let rand_index = rand::distr::weighted::WeightedIndex::new(weights).unwrap();
    let zero_picks = (0..TRIALS)
        .filter(|_| rand_index.sample(&mut rng) == 1)
        .count();
    // About half: within 6 sd (√(20 000/4) ≈ 70.7) of 10 000, a false
    // alarm of 2e-9 if the rate is ½; and, as a value-stability check of
    // the README's figure, exactly 10 044 with this seed and rand 0.10.
    assert!(
        (zero_picks as f64 - 10_000.0).abs() < 6.0 * 70.8,
        "rand picked the zero weight {zero_picks} times"
    );
    assert_eq!(zero_picks, 10_044);
    for _ in 0..TRIALS {
        assert_eq!(reservoir_of(&weights, &mut rng).into_sample(), Some(0));
        assert_eq!(cdf::scan(&weights, rng.random()), Some(0));
    }
    let (table, alias) = (
        Cdf::new(&weights).unwrap(),
        AliasTable::new(&weights).unwrap(),
    );
    for _ in 0..TRIALS {
        assert_eq!(table.sample(&mut rng), 0);
        assert_eq!(alias.sample(&mut rng), 0);
    }
}

// 3. Dynamic range.

/// 1e-300 and 1e300 in one stream, in either order and interleaved, give
/// the exact law: the dominant weights fit by chi-square, and the tiny
/// ones, of probability below 1e-599, are never selected (P(any) < 1e-594).
#[test]
fn dynamic_range_keeps_the_law() {
    for (seed, weights) in [
        (9, vec![1e-300, 1e300]),
        (10, vec![1e300, 1e-300]),
        (
            11,
            vec![1e-300, 1e300, 1e-300, 2e300, 1e-300, 1e-300, 3e300],
        ),
        (12, vec![3e300, 1e-300, 1e-300, 1e300, 1e-300]),
    ] {
        assert_every_sampler_fits(&weights, seed);
        let mut rng = rng(seed);
        let c = counts(weights.len(), TRIALS, |_| {
            reservoir_of(&weights, &mut rng).into_sample()
        });
        for (i, &w) in weights.iter().enumerate() {
            if w < 1.0 {
                assert_eq!(c[i], 0, "tiny weight {i} selected");
            }
        }
    }
}

// 4. Long streams and lost weight.

/// One weight of 1 then 10⁷ of 1e-16 sums to 1 + 1e-9 within 1e-12
/// relative; the naive f64 sum stays at 1.
#[test]
fn compensated_sum_keeps_small_weights() {
    let mut rng = rng(13);
    let mut r = Reservoir::new();
    let mut m = MultiReservoir::<u32, 4>::new();
    let mut naive = 0.0f64;
    for i in 0..=10_000_000u32 {
        let w = if i == 0 { 1.0 } else { 1e-16 };
        r.push(i, w, &mut rng);
        m.push(i, w, &mut rng);
        naive += w;
    }
    let exact = 1.0 + 1e-9;
    assert!(
        (r.weight_sum() - exact).abs() < 1e-12 * exact,
        "{}",
        r.weight_sum()
    );
    assert!(
        (m.weight_sum() - exact).abs() < 1e-12 * exact,
        "{}",
        m.weight_sum()
    );
    assert_eq!(naive, 1.0);
}

/// The weight of candidate `i` of a drift stream of `len`: unequal
/// (a period-7 pattern times a ramp from 1 to 2) and huge, 2⁹⁶¹/len times
/// factors in [1, 4), so that the running sum passes 2⁹⁶⁰, where the
/// reservoirs rescale their sums and thresholds, after the first decile.
fn drift_weight(i: usize, len: usize) -> f64 {
    2f64.powi(961) / len as f64 * (1.0 + (i % 7) as f64 / 7.0) * (1.0 + i as f64 / len as f64)
}

/// The exact law of the selected position's decile on a drift stream:
/// each decile's weight over the total, summed after scaling by 2⁻⁹⁰⁰.
fn drift_law(len: usize) -> Vec<f64> {
    let mut sums = vec![0.0; 10];
    for i in 0..len {
        sums[i * 10 / len] += drift_weight(i, len) * 2f64.powi(-900);
    }
    probabilities(&sums)
}

/// How a sampler is fed a drift stream.
#[derive(Clone, Copy, Debug)]
enum Feed {
    Push,
    Extend,
    /// The 16 slots of a `MultiReservoir`, each one selection.
    Multi,
    /// A deliberately broken sampler: the 16 slots, each replaced with
    /// probability 1/40 by a uniform index of the last decile, a shift of
    /// that decile by 2.5·(1 − p₁₀) ≈ 2.2 points.
    Shifted,
}

/// Selected deciles of `streams` drift streams of `len` candidates, fed
/// by `feed`, one random stream each (so independent of the thread count).
fn drift_deciles(len: usize, streams: usize, feed: Feed, seed: u64) -> Vec<u64> {
    let weight = |i: usize| drift_weight(i, len);
    let picks: Vec<Vec<usize>> = ris::batch::per_stream(seed, streams, |_, mut rng| match feed {
        Feed::Push => {
            let mut r = Reservoir::new();
            for i in 0..len {
                r.push(i, weight(i), &mut rng);
            }
            vec![r.into_sample().unwrap()]
        }
        Feed::Extend => {
            // In pieces of 1007, so that blocks of 16 straddle calls.
            let mut r = Reservoir::new();
            let mut piece = Vec::with_capacity(1007);
            for start in (0..len).step_by(1007) {
                piece.clear();
                piece.extend((start..len.min(start + 1007)).map(weight));
                r.extend_with(&piece, |j| start + j, &mut rng);
            }
            vec![r.into_sample().unwrap()]
        }
        Feed::Multi => {
            let mut r = MultiReservoir::<usize, 16>::new();
            for i in 0..len {
                r.push(i, weight(i), &mut rng);
            }
            r.samples().copied().collect()
        }
        Feed::Shifted => {
            let mut r = MultiReservoir::<usize, 16>::new();
            for i in 0..len {
                r.push(i, weight(i), &mut rng);
            }
            let last = len - len / 10..len;
            let mut picks: Vec<usize> = r.samples().copied().collect();
            for pick in &mut picks {
                if rng.random_range(0..40) == 0 {
                    *pick = rng.random_range(last.clone());
                }
            }
            picks
        }
    });
    let mut counts = vec![0; 10];
    for i in picks.into_iter().flatten() {
        counts[i * 10 / len] += 1;
    }
    counts
}

/// The smallest power, over the deciles, of the 9-df chi-square at α with
/// `selections` selections against a shift of one decile by 2 points (the
/// others scaled to keep the sum 1).
fn power_against_a_two_point_shift(law: &[f64], selections: usize) -> f64 {
    (0..law.len())
        .map(|d| {
            let scale = (1.0 - law[d] - 0.02) / (1.0 - law[d]);
            let lambda: f64 = law
                .iter()
                .enumerate()
                .map(|(e, &p)| {
                    let shifted = if e == d { p + 0.02 } else { p * scale };
                    (shifted - p).powi(2) / p
                })
                .sum::<f64>()
                * selections as f64;
            common::chi_square_power(law.len() - 1, ALPHA, lambda)
        })
        .fold(1.0, f64::min)
}

/// The acceptance rule does not drift over long streams of unequal, huge
/// weights whose sum is rescaled past 2⁹⁶⁰: the selected position's decile
/// has the exact law of the weights (chi-square, 9 df) through `push` and
/// `extend` (20 000 streams of 2¹⁷) and the 16 slots of a `MultiReservoir`
/// (1250 streams of 2²⁰, 20 000 selections). With 20 000 selections the
/// test sees a 2-point shift of any decile with power ≥ 0.98 (computed
/// below), and it rejects a sampler whose last decile is 2.2 points too
/// likely (power above 0.98, computed below).
#[test]
fn no_drift_over_long_streams() {
    for (len, streams, feed, seed) in [
        (1 << 17, 20_000, Feed::Push, 14),
        (1 << 17, 20_000, Feed::Extend, 15),
        (1 << 20, 1250, Feed::Multi, 16),
    ] {
        let law = drift_law(len);
        let scaled = |i| drift_weight(i, len) * 2f64.powi(-900);
        let first: f64 = (0..len / 10).map(scaled).sum();
        let total: f64 = (0..len).map(scaled).sum();
        // The sum passes 2⁹⁶⁰ after the first decile, before the end.
        assert!(
            first < 2f64.powi(60) && total > 2f64.powi(61),
            "{first} {total}"
        );
        let counts = drift_deciles(len, streams, feed, seed);
        let selections: u64 = counts.iter().sum();
        assert_eq!(selections, 20_000);
        let power = power_against_a_two_point_shift(&law, 20_000);
        assert!(power > 0.98, "power {power}");
        let p = goodness_of_fit(&counts, &law);
        assert!(
            p >= ALPHA,
            "{feed:?}: p = {p:e}: {counts:?} against {law:?}"
        );
    }
    let len = 1 << 17;
    let law = drift_law(len);
    // The mutant's law is 0.975·p + 0.025·e₁₀: noncentrality
    // n · 0.025² · (1/p₁₀ − 1) ≈ 84, so it is missed with probability
    // 1 − power < 0.02.
    let lambda = 20_000.0 * 0.025f64.powi(2) * (1.0 / law[9] - 1.0);
    let power = common::chi_square_power(9, ALPHA, lambda);
    assert!(power > 0.98, "power {power}, λ = {lambda}");
    let counts = drift_deciles(len, 1250, Feed::Shifted, 17);
    let p = goodness_of_fit(&counts, &law);
    assert!(
        p < ALPHA,
        "the shifted sampler passed: p = {p:e}: {counts:?}"
    );
}

/// The same over 10⁸ candidates: 1250 streams through the 16 slots of a
/// `MultiReservoir`, 20 000 selections, the same power. `.ci/run` runs it
/// (`cargo test --release --test extremes -- --ignored`).
#[test]
#[ignore = "1.25·10¹¹ pushes; .ci/run runs it with --ignored"]
fn no_drift_over_a_hundred_million_candidates() {
    let len = 100_000_000;
    let counts = drift_deciles(len, 1250, Feed::Multi, 18);
    let p = goodness_of_fit(&counts, &drift_law(len));
    assert!(p >= ALPHA, "p = {p:e}: {counts:?}");
}

// 5. Uniform resolution.

/// An acceptance probability of 2⁻⁴⁰ is honoured exactly: after a weight
/// of 1 accepted with the uniform k·2⁻⁵³, a weight of 2⁻⁴⁰ is accepted iff
/// (1 + 2⁻⁴⁰)·k > 2⁵³, that is for the top 2¹³ of the 2⁵³ values of k:
/// probability 2⁻⁴⁰. With 23-bit uniforms (RTXDI), it is 0 or 2⁻²³.
#[test]
fn acceptance_probability_of_two_to_the_minus_forty() {
    let word = |k: u64| (k - 1) << 11;
    let top = 1u64 << 53;
    // The least k with k·(2⁴⁰ + 1) > 2⁹³, from the exact condition: the
    // library must accept exactly for k at or above it (acceptance is
    // monotone in u), and there are 2¹³ such k of the 2⁵³.
    let boundary = ((1u128 << 93) / ((1u128 << 40) + 1) + 1) as u64;
    assert_eq!(top - boundary + 1, 1 << 13);
    for k in (boundary - 3..=boundary + 3).chain([top - 1, top, 1, top / 2]) {
        let mut r = Reservoir::new();
        let mut script = Scripted::new(vec![word(k), 0]);
        r.push(0, 1.0, &mut script);
        let accepted = r.push(1, 2f64.powi(-40), &mut script);
        // Exact: k·(2⁴⁰ + 1) > 2⁹³.
        let exact = u128::from(k) * ((1u128 << 40) + 1) > 1u128 << 93;
        assert_eq!(accepted, exact, "k = {k}");
        assert_eq!(accepted, k >= boundary, "k = {k}");
    }
    // A 23-bit uniform u = j·2⁻²³, j < 2²³, never reaches 1/(1 + 2⁻⁴⁰).
    let largest_23_bit = 1.0 - 2f64.powi(-23);
    assert!((1.0 + 2f64.powi(-40)) * largest_23_bit < 1.0);
}

// 6. Invalid input everywhere.

/// Each of NaN, ±inf and a negative weight, at the start, middle or end of
/// a stream, counts as weight 0 in `push`, `push_with` and `merge`, is an
/// error in `try_push`, `Cdf::new` and `AliasTable::new`, and weight 0 in
/// `scan`; no accessor is ever NaN.
#[test]
fn invalid_weights_anywhere() {
    let bad = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -1.0, -5e-324];
    let mut rng = rng(16);
    for &b in &bad {
        for at in 0..3 {
            let mut weights = vec![1.0, 2.0];
            weights.insert(at, b);
            let mut r = Reservoir::new();
            let mut lazy = Reservoir::new();
            let mut m = MultiReservoir::<usize, 2>::new();
            for (i, &w) in weights.iter().enumerate() {
                r.push(i, w, &mut rng);
                lazy.push_with(|| i, w, &mut rng);
                m.push(i, w, &mut rng);
            }
            for (invalid, candidates, sample, sum) in [
                (
                    r.invalid(),
                    r.candidates(),
                    r.sample().copied(),
                    r.weight_sum(),
                ),
                (
                    lazy.invalid(),
                    lazy.candidates(),
                    lazy.sample().copied(),
                    lazy.weight_sum(),
                ),
                (
                    m.invalid(),
                    m.candidates(),
                    m.samples().next().copied(),
                    m.weight_sum(),
                ),
            ] {
                assert_eq!((invalid, candidates, sum), (1, 3, 3.0), "{b} at {at}");
                assert_ne!(sample, Some(at), "{b} at {at} was selected");
            }
            // A reservoir that has seen an invalid weight merges cleanly.
            let mut other = Reservoir::new();
            other.push(9, 4.0, &mut rng);
            other.merge(r, &mut rng);
            assert_eq!(
                (other.invalid(), other.candidates(), other.weight_sum()),
                (1, 4, 7.0)
            );
            assert!(!other.sample_probability().is_nan());
            // try_push refuses it and changes nothing.
            let before = other.clone();
            assert!(other.try_push(10, b, &mut rng).is_err());
            assert_eq!(other, before);
            // The tables refuse it with the matching error.
            let expected = WeightError::check(b).unwrap_err();
            assert_eq!(Cdf::new(&weights).unwrap_err(), expected);
            assert_eq!(AliasTable::new(&weights).unwrap_err(), expected);
            // The scan skips it.
            for _ in 0..100 {
                assert_ne!(cdf::scan(&weights, rng.random()), Some(at));
            }
        }
    }
}

/// No accessor returns NaN, whatever the target passed in.
#[test]
fn accessors_are_never_nan() {
    let mut rng = rng(17);
    let mut reservoirs = vec![Reservoir::new()];
    for stream in [
        vec![0.0],
        vec![f64::NAN],
        vec![5e-324],
        vec![f64::MAX; 3],
        vec![1.0, f64::INFINITY],
    ] {
        let mut r = Reservoir::new();
        for (i, w) in stream.into_iter().enumerate() {
            r.push(i, w, &mut rng);
        }
        reservoirs.push(r);
    }
    for r in &reservoirs {
        for g in [f64::NAN, f64::INFINITY, -1.0, 0.0, 5e-324, 1.0, f64::MAX] {
            assert!(!r.contribution_weight(g).is_nan(), "{r:?} g = {g}");
        }
        assert!(!r.weight_sum().is_nan() && !r.log_weight_sum().is_nan());
        assert!(!r.sample_probability().is_nan());
    }
}

/// A problem whose target and integrand come from a table of candidates.
struct Scripted4 {
    target: [f64; 4],
    integrand: [f64; 4],
}

impl Problem for Scripted4 {
    type Sample = usize;
    fn draw<R: Rng + ?Sized>(&self, rng: &mut R) -> Candidate<usize> {
        Candidate {
            sample: (rng.next_u64() % 4) as usize,
            pdf: 0.25,
        }
    }
    fn target(&self, i: &usize) -> f64 {
        self.target[*i]
    }
    fn integrand(&self, i: &usize) -> f64 {
        self.integrand[*i]
    }
}

/// An all-zero target gives no sample and an estimate of exactly 0; a
/// target of NaN or below 0 counts as an invalid weight in the summary; the
/// integrand of a selected sample, negative here, is used as it is.
#[test]
fn estimator_input_extremes() {
    let zero = Scripted4 {
        target: [0.0; 4],
        integrand: [1.0; 4],
    };
    for resampler in [Resampler::Reservoir, Resampler::CdfScan] {
        for k in [1, 3] {
            let ris = Ris::new(8, k).unwrap().with_resampler(resampler);
            let s = ris.run(&zero, 100, 1).unwrap();
            assert_eq!((s.mean, s.variance, s.invalid), (0.0, Some(0.0), 0));
        }
    }
    let bad = Scripted4 {
        target: [f64::NAN, -1.0, 1.0, 1.0],
        integrand: [-2.0, -2.0, -2.0, -2.0],
    };
    let s = Ris::new(8, 1).unwrap().run(&bad, 1000, 2).unwrap();
    // About half the 8000 candidates have a bad target (sd √2000 ≈ 45).
    assert!((s.invalid as f64 - 4000.0).abs() < 300.0, "{}", s.invalid);
    // f = −2 where g = 1: each estimate is −2 · (Σw/M)/g, negative.
    assert!(s.mean < 0.0 && s.mean.is_finite());
}

// 7. Estimator extremes.

/// M = 1 and K = 1; K larger than M (draws repeat, which is fine); N = 1
/// (variance undefined, not NaN); and M = 10⁷ in one estimate.
#[test]
fn estimator_shape_extremes() {
    let book = Book::new();
    let one = Ris::new(1, 1).unwrap().run(&book, 200_000, 3).unwrap();
    assert!(one.deviation(Book::EXACT).unwrap() < 4.0);
    for resampler in [Resampler::Reservoir, Resampler::CdfScan] {
        let more_draws = Ris::new(2, 10).unwrap().with_resampler(resampler);
        let s = more_draws.run(&book, 200_000, 4).unwrap();
        assert!(
            s.deviation(Book::EXACT).unwrap() < 4.0,
            "{resampler:?}: {s:?}"
        );
    }
    let single = Ris::new(8, 2).unwrap().run(&book, 1, 5).unwrap();
    assert_eq!((single.variance, single.std_error), (None, None));
    assert!(single.mean.is_finite());
    let big = Ris::new(10_000_000, 1).unwrap();
    let e = big.estimate(&book, &mut Workspace::new(), &mut rng(6));
    assert!(e.value > 0.0 && e.value < 8.0);
}
