//! The reservoir is the CDF method in law.
//!
//! Every property below runs on weight vectors from `common::weights`:
//! lengths 1 to 64, magnitudes from 1e-300 to 1e301 mixed in one vector,
//! zeros interleaved, subnormals, exact ties, one dominant weight, and
//! increasing and decreasing runs.
//!
//! Statistical thresholds: each chi-square test fails at p < 1e-6
//! (`common::ALPHA`), and every call of `goodness_of_fit` or `two_sample`
//! is two tests (the pooled chi-square and the exact tail test of the rare
//! cells). This file runs at most 64 cases × 8 calls (goodness of fit),
//! 64 × 1 (two-sample), 48 × 1 (merge), 48 × 10 (multi merge: 4 slots and
//! 6 pairs), 48 × 10 (independence: 4 slots and 6 pairs) and 48 × 3 (slice API) calls, 1728 calls or
//! 3456 tests in all, so the Bonferroni bound on any false alarm in a run
//! is 3456 × 1e-6 ≈ 3.5e-3. The proptest seed is fixed, so a run is
//! deterministic. The broken samplers at the end must fail the same
//! checks; `stated_power_holds` computes the power claimed at `TRIALS`.

mod common;

use common::{ALPHA, Scripted, goodness_of_fit, open_closed, probabilities, seed_of, two_sample};
use proptest::prelude::*;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use ris::cdf::{self, AliasTable, Cdf};
use ris::{MultiReservoir, Reservoir};

/// Trials per case: with at most 64 cells, expected counts of cells with
/// probability ≥ 2.5e-4 reach 5. A total-variation distance δ between the
/// true and the tested law gives a noncentrality of at least 4·TRIALS·δ²
/// (by Cauchy–Schwarz, Σ d²/p ≥ (Σ|d|)² = 4δ²), so at α = 1e-6 a δ of 0.04
/// (λ ≥ 128) is detected with power above 0.99 at up to 64 cells, while a
/// δ of 0.02 (λ ≥ 32) is detected with power of only 0.35 at 10 cells and
/// 0.02 at 64 (`stated_power_holds` computes both).
const TRIALS: usize = 20_000;

fn rng_for(weights: &[f64], salt: u64) -> Xoshiro256PlusPlus {
    Xoshiro256PlusPlus::seed_from_u64(seed_of(weights) ^ salt)
}

/// Selection counts per index over `TRIALS` runs of `select`; panics if a
/// zero-weight index is ever selected, and checks that no positive weight
/// means no selection.
fn frequencies(weights: &[f64], mut select: impl FnMut() -> Option<usize>) -> Vec<u64> {
    let any_positive = weights.iter().any(|&w| w > 0.0);
    let mut counts = vec![0; weights.len()];
    for _ in 0..TRIALS {
        match select() {
            Some(i) => {
                assert!(
                    weights[i] > 0.0,
                    "selected index {i} of weight {}",
                    weights[i]
                );
                counts[i] += 1;
            }
            None => assert!(!any_positive, "no selection despite a positive weight"),
        }
    }
    counts
}

fn reservoir_select(weights: &[f64], rng: &mut Xoshiro256PlusPlus) -> Option<usize> {
    let mut r = Reservoir::new();
    for (i, &w) in weights.iter().enumerate() {
        r.push(i, w, rng);
    }
    r.into_sample()
}

fn assert_fits(name: &str, counts: &[u64], weights: &[f64]) {
    if counts.iter().sum::<u64>() == 0 {
        return;
    }
    let p = goodness_of_fit(counts, &probabilities(weights));
    assert!(
        p >= ALPHA,
        "{name}: chi-square p = {p:e} for weights {weights:?}, counts {counts:?}"
    );
}

proptest! {
    #![proptest_config(common::config(64))]

    /// Goodness of fit: `Reservoir`, `cdf::scan`, `Cdf`, `AliasTable` and
    /// every slot of a `MultiReservoir` select index i with frequency
    /// w_i/Σw, never select a zero weight, and select nothing when no
    /// weight is positive.
    #[test]
    fn every_sampler_has_the_law_of_the_weights(weights in common::weights(64)) {
        let mut rng = rng_for(&weights, 1);
        let counts = frequencies(&weights, || reservoir_select(&weights, &mut rng));
        assert_fits("Reservoir", &counts, &weights);

        let counts = frequencies(&weights, || cdf::scan(&weights, rand::RngExt::random(&mut rng)));
        assert_fits("cdf::scan", &counts, &weights);

        if weights.iter().any(|&w| w > 0.0) {
            let table = Cdf::new(&weights).unwrap();
            let counts = frequencies(&weights, || Some(table.sample(&mut rng)));
            assert_fits("Cdf", &counts, &weights);
            let table = AliasTable::new(&weights).unwrap();
            let counts = frequencies(&weights, || Some(table.sample(&mut rng)));
            assert_fits("AliasTable", &counts, &weights);
        } else {
            prop_assert!(Cdf::new(&weights).is_err());
            prop_assert!(AliasTable::new(&weights).is_err());
        }

        let mut slots = vec![vec![0u64; weights.len()]; 4];
        for _ in 0..TRIALS {
            let mut r = MultiReservoir::<usize, 4>::new();
            for (i, &w) in weights.iter().enumerate() {
                r.push(i, w, &mut rng);
            }
            let samples: Vec<usize> = r.samples().copied().collect();
            prop_assert!(samples.is_empty() || samples.len() == 4);
            for (k, &i) in samples.iter().enumerate() {
                prop_assert!(weights[i] > 0.0);
                slots[k][i] += 1;
            }
        }
        for (k, counts) in slots.iter().enumerate() {
            assert_fits(&format!("MultiReservoir slot {k}"), counts, &weights);
        }
    }

    /// Two-sample: the selection frequencies of `Reservoir` and of
    /// `cdf::scan` come from one law.
    #[test]
    fn reservoir_and_scan_agree(weights in common::weights(64)) {
        let mut rng = rng_for(&weights, 2);
        let a = frequencies(&weights, || reservoir_select(&weights, &mut rng));
        let b = frequencies(&weights, || cdf::scan(&weights, rand::RngExt::random(&mut rng)));
        if a.iter().sum::<u64>() > 0 {
            let p = two_sample(&a, &b, &probabilities(&weights));
            prop_assert!(p >= ALPHA, "p = {p:e}: {a:?} vs {b:?}");
        }
    }

    /// Coupling: for any weights (invalid ones included) and any scripted
    /// uniforms, `Reservoir` selects exactly the index that the jump rule
    /// "accept at the first running sum > S/u" selects, in exact arithmetic
    /// on the compensated running sums, drawing one word per acceptance.
    #[test]
    fn reservoir_is_the_jump_rule(
        weights in proptest::collection::vec(
            prop_oneof![
                8 => common::weights(1).prop_map(|v| v[0]),
                1 => Just(f64::NAN),
                1 => Just(-1.0),
                1 => Just(f64::INFINITY),
                1 => Just(-0.0),
            ],
            1..=64,
        ),
        words in proptest::collection::vec(any::<u64>(), 1..64),
    ) {
        // The reference: the rule as the docs state it, with Neumaier's
        // compensated running sum and an exact s·u > S in integers.
        let mut script = words.iter().cycle();
        let (mut hi, mut lo, mut accepted, mut u) = (0.0f64, 0.0f64, 0.0, 1.0);
        let (mut selected, mut drawn) = (None, 0);
        for (i, &w) in weights.iter().enumerate() {
            if !(0.0..f64::INFINITY).contains(&w) {
                continue;
            }
            let t = hi + w;
            lo += if hi >= w { (hi - t) + w } else { (w - t) + hi };
            hi = t;
            if common::exact_product_exceeds(hi + lo, u, accepted) {
                selected = Some(i);
                accepted = hi + lo;
                u = open_closed(*script.next().unwrap());
                drawn += 1;
            }
        }
        let sum = hi + lo;
        let mut rng = Scripted::new(words.clone());
        let mut r = Reservoir::new();
        for (i, &w) in weights.iter().enumerate() {
            r.push(i, w, &mut rng);
        }
        prop_assert_eq!(r.sample().copied(), selected);
        prop_assert_eq!(rng.drawn(), drawn);
        prop_assert_eq!(r.weight_sum(), sum);
    }

    /// Telescoping: Chao's product (w_i/S_i) · Π_{j>i} (1 − w_j/S_j),
    /// computed in logarithms so that it does not underflow, equals the
    /// probability that `Reservoir::sample_probability` and
    /// `MultiReservoir::sample_probability` report for the selected sample,
    /// to 1e-9 relative wherever that probability is a normal number.
    #[test]
    fn chao_product_is_the_reported_probability(weights in common::weights(64), seed in any::<u64>()) {
        // Running sums of the exactly scaled weights, in f64: each carries
        // at most 64ε relative error.
        let law = probabilities(&weights);
        let sums: Vec<f64> = law
            .iter()
            .scan(0.0, |s, &p| {
                *s += p;
                Some(*s)
            })
            .collect();
        let telescoped = |i: usize| {
            let mut log = law[i].ln() - sums[i].ln();
            for j in i + 1..law.len() {
                // 1 − w_j/S_j directly while w_j/S_j ≤ 1/2, where it is well
                // conditioned; otherwise as S_{j−1}/S_j, its exact equal.
                log += if law[j] <= sums[j - 1] {
                    (-law[j] / sums[j]).ln_1p()
                } else {
                    sums[j - 1].ln() - sums[j].ln()
                };
            }
            log
        };
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let mut single = Reservoir::new();
        let mut multi = MultiReservoir::<usize, 3>::new();
        for (i, &w) in weights.iter().enumerate() {
            single.push(i, w, &mut rng);
            multi.push(i, w, &mut rng);
        }
        let reported = multi
            .samples()
            .enumerate()
            .map(|(k, &i)| (i, multi.sample_probability(k)))
            .chain(single.sample().map(|&i| (i, single.sample_probability())));
        for (i, p) in reported {
            let log = telescoped(i);
            // At most 2·64 + 3 logarithms of values below 745 in magnitude,
            // each with absolute error ≤ 745·2⁻⁵², add 2.2e-11; the running
            // sums add ≤ 64ε relative per factor; the library's w/Σw is
            // within a few ulps. 1e-9 bounds all three.
            if log > -700.0 {
                prop_assert!((p / log.exp() - 1.0).abs() < 1e-9, "i = {}: {} vs {}", i, p, log.exp());
            } else {
                prop_assert!(p < 1e-300, "i = {}: {} vs e^{}", i, p, log);
            }
        }
    }
}

/// A stream of `len` candidates cut at `cuts` into consecutive parts, the
/// last of which is the tail pushed after the merges, and a merge plan: the
/// pairs (a, b) of pool positions to merge, b into a, until one reservoir
/// is left. Both come from SplitMix on `seed`, so any tree of merges of
/// uneven parts is generated, not only a left fold.
fn merge_plan(
    len: usize,
    cuts: &[prop::sample::Index],
    seed: u64,
) -> (Vec<core::ops::Range<usize>>, Vec<(usize, usize)>) {
    let mut bounds: Vec<usize> = cuts.iter().map(|c| c.index(len + 1)).collect();
    bounds.push(0);
    bounds.push(len);
    bounds.sort_unstable();
    let parts: Vec<_> = bounds.windows(2).map(|b| b[0]..b[1]).collect();
    let mut state = seed;
    let mut next = |n: usize| {
        state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let z = (state ^ (state >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        ((z ^ (z >> 27)) >> 11) as usize % n
    };
    let mut plan = Vec::new();
    let mut pool = parts.len() - 1;
    while pool > 1 {
        let a = next(pool);
        let b = (a + 1 + next(pool - 1)) % pool;
        plan.push((a, b));
        pool -= 1;
    }
    (parts, plan)
}

/// Runs `plan` on `pool`: merges position b into position a, then removes
/// b (by `swap_remove`, as `merge_plan` counts positions).
fn run_plan<T>(
    mut pool: Vec<T>,
    plan: &[(usize, usize)],
    mut merge: impl FnMut(&mut T, T),
) -> Option<T> {
    for &(a, b) in plan {
        let other = pool.swap_remove(b);
        // swap_remove moved the last element to b; a may have been it.
        let a = if a == pool.len() { b } else { a };
        merge(&mut pool[a], other);
    }
    assert!(pool.len() <= 1);
    pool.pop()
}

/// The stream of the merge tests: the generated weights with an invalid
/// weight after every `invalid_every`-th candidate (none for 0); invalid
/// entries carry the index `usize::MAX`.
fn poisoned(weights: &[f64], invalid_every: usize) -> Vec<(usize, f64)> {
    let mut stream = Vec::new();
    for (i, &w) in weights.iter().enumerate() {
        stream.push((i, w));
        if invalid_every > 0 && i % invalid_every == 0 {
            stream.push((usize::MAX, [f64::NAN, -1.0, f64::INFINITY][i % 3]));
        }
    }
    stream
}

/// Joint counts of slot pairs (a, b) of K-sample draws: cell `i·n + j`
/// counts draws with slot a = i and slot b = j.
const PAIRS: [(usize, usize); 6] = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)];

/// Checks that each of 4 slots has the law of the weights and each pair of
/// slots the product law, over draws from `draw` (`None` when no weight is
/// positive); returns the smallest p-value and where it was found.
fn slot_and_pair_law(
    weights: &[f64],
    mut draw: impl FnMut() -> Option<[usize; 4]>,
) -> (f64, String) {
    let n = weights.len();
    let mut single = vec![vec![0u64; n]; 4];
    let mut joint = vec![vec![0u64; n * n]; PAIRS.len()];
    for _ in 0..TRIALS {
        let Some(s) = draw() else {
            assert!(
                weights.iter().all(|&w| w == 0.0),
                "no draw despite a positive weight"
            );
            continue;
        };
        for (k, &i) in s.iter().enumerate() {
            assert!(
                weights[i] > 0.0,
                "slot {k} selected index {i} of weight {}",
                weights[i]
            );
            single[k][i] += 1;
        }
        for (p, &(a, b)) in PAIRS.iter().enumerate() {
            joint[p][s[a] * n + s[b]] += 1;
        }
    }
    let law = probabilities(weights);
    let product: Vec<f64> = (0..n * n).map(|c| law[c / n] * law[c % n]).collect();
    let mut worst = (1.0, String::from("nothing tested"));
    for (k, counts) in single.iter().enumerate() {
        if counts.iter().sum::<u64>() > 0 {
            let p = goodness_of_fit(counts, &law);
            if p < worst.0 {
                worst = (p, format!("slot {k}: {counts:?}"));
            }
        }
    }
    for (pair, counts) in PAIRS.iter().zip(&joint) {
        if counts.iter().sum::<u64>() > 0 {
            let p = goodness_of_fit(counts, &product);
            if p < worst.0 {
                worst = (p, format!("slots {pair:?}"));
            }
        }
    }
    worst
}

/// Merged `MultiReservoir<_, 4>` parts of a poisoned stream, merged by
/// `plan`, then the tail pushed.
fn multi_merged(
    stream: &[(usize, f64)],
    parts: &[core::ops::Range<usize>],
    plan: &[(usize, usize)],
    rng: &mut Xoshiro256PlusPlus,
) -> MultiReservoir<usize, 4> {
    let (tail, heads) = parts.split_last().expect("at least one part");
    let pool: Vec<MultiReservoir<usize, 4>> = heads
        .iter()
        .map(|range| {
            let mut m = MultiReservoir::new();
            for &(i, w) in &stream[range.clone()] {
                m.push(i, w, rng);
            }
            m
        })
        .collect();
    let mut merged = run_plan(pool, plan, |a, b| a.merge(b, rng)).unwrap_or_default();
    for &(i, w) in &stream[tail.clone()] {
        merged.push(i, w, rng);
    }
    merged
}

proptest! {
    #![proptest_config(common::config(48))]

    /// Merge: a stream (with invalid weights mixed in) split at arbitrary
    /// cut points into 2–8 parts, one reservoir per part (with its
    /// rejections), merged along an arbitrary tree, with the last part
    /// pushed after the merges, has the law of one pass over the whole
    /// stream; `candidates()` and `invalid()` add exactly, and
    /// `weight_sum()` agrees to 1e-12 relative.
    #[test]
    fn merged_parts_have_the_law_of_one_pass(
        weights in common::weights(64),
        cuts in proptest::collection::vec(any::<prop::sample::Index>(), 1..=7),
        plan_seed in any::<u64>(),
        invalid_every in 0usize..5,
    ) {
        let stream = poisoned(&weights, invalid_every);
        let (parts, plan) = merge_plan(stream.len(), &cuts, plan_seed);
        let (tail, heads) = parts.split_last().unwrap();
        let mut rng = rng_for(&weights, 3);
        let one_pass = {
            let mut r = Reservoir::new();
            for &(i, w) in &stream {
                r.push(i, w, &mut rng);
            }
            r
        };
        let invalid = stream.iter().filter(|&&(i, _)| i == usize::MAX).count() as u64;
        let mut counts = vec![0u64; weights.len()];
        for trial in 0..TRIALS {
            let pool: Vec<Reservoir<usize>> = heads
                .iter()
                .map(|range| {
                    let mut part = Reservoir::new();
                    for &(i, w) in &stream[range.clone()] {
                        part.push(i, w, &mut rng);
                    }
                    part
                })
                .collect();
            let mut merged = run_plan(pool, &plan, |a, b| a.merge(b, &mut rng)).unwrap_or_default();
            for &(i, w) in &stream[tail.clone()] {
                merged.push(i, w, &mut rng);
            }
            if trial == 0 {
                prop_assert_eq!(merged.candidates(), stream.len() as u64);
                prop_assert_eq!(merged.candidates(), one_pass.candidates());
                prop_assert_eq!(merged.invalid(), invalid);
                prop_assert_eq!(merged.invalid(), one_pass.invalid());
                let (a, b) = (merged.weight_sum(), one_pass.weight_sum());
                prop_assert!((a - b).abs() <= 1e-12 * b, "{} vs {}", a, b);
            }
            match merged.into_sample() {
                Some(i) => {
                    prop_assert!(i != usize::MAX && weights[i] > 0.0);
                    counts[i] += 1;
                }
                None => prop_assert!(weights.iter().all(|&w| w == 0.0)),
            }
        }
        assert_fits("merged Reservoir", &counts, &weights);
    }

    /// Multi merge: the same split, tree of merges and tail pushed after
    /// them, on a `MultiReservoir<_, 4>`: every slot has the law of the
    /// weights and every pair of slots the product law (the slots stay
    /// independent through the merges), and the counts add exactly.
    #[test]
    fn merged_multi_parts_have_the_law_of_one_pass(
        weights in common::weights(12),
        cuts in proptest::collection::vec(any::<prop::sample::Index>(), 1..=7),
        plan_seed in any::<u64>(),
        invalid_every in 0usize..5,
    ) {
        let stream = poisoned(&weights, invalid_every);
        let (parts, plan) = merge_plan(stream.len(), &cuts, plan_seed);
        let invalid = stream.iter().filter(|&&(i, _)| i == usize::MAX).count() as u64;
        let mut rng = rng_for(&weights, 7);
        let merged = multi_merged(&stream, &parts, &plan, &mut rng);
        prop_assert_eq!((merged.candidates(), merged.invalid()), (stream.len() as u64, invalid));
        let (p, at) = slot_and_pair_law(&weights, || {
            multi_merged(&stream, &parts, &plan, &mut rng).into_samples()
        });
        prop_assert!(p >= ALPHA, "p = {:e} at {} for weights {:?}", p, at, weights);
    }

    /// K draws are independent draws with replacement: every slot of a
    /// `MultiReservoir<_, 4>` has the law of the weights, and for every pair
    /// of slots (a, b) the joint frequency of (i, j) is w_i w_j / (Σw)².
    #[test]
    fn slots_are_independent(weights in common::weights(8)) {
        let mut rng = rng_for(&weights, 4);
        let (p, at) = slot_and_pair_law(&weights, || {
            let mut r = MultiReservoir::<usize, 4>::new();
            for (i, &w) in weights.iter().enumerate() {
                r.push(i, w, &mut rng);
            }
            r.into_samples()
        });
        prop_assert!(p >= ALPHA, "p = {:e} at {}", p, at);
    }

    /// The slice API: `Reservoir::extend` and every slot of
    /// `MultiReservoir::extend` select index i with frequency w_i/Σw over
    /// streams long enough to skip whole blocks (the generated weights, four
    /// times over, with invalid weights mixed in), never select a zero or
    /// invalid weight, and count exactly as one push per weight.
    #[test]
    fn extend_has_the_law_of_the_weights(weights in common::weights(64), poison in any::<u64>()) {
        let mut stream: Vec<f64> = weights.iter().cycle().take(4 * weights.len()).copied().collect();
        // Poison a few positions (chosen by `poison`) with invalid weights.
        let bad = [f64::NAN, -1.0, f64::INFINITY];
        for (k, &b) in bad.iter().enumerate() {
            if (poison >> (8 * k)) & 1 == 1 {
                let at = ((poison >> (8 * k + 1)) as usize) % stream.len();
                stream[at] = b;
            }
        }
        let clean: Vec<f64> = stream.iter().map(|&w| if (0.0..f64::INFINITY).contains(&w) { w } else { 0.0 }).collect();
        let invalid = stream.len() - stream.iter().filter(|w| (0.0..f64::INFINITY).contains(*w)).count();
        let indices: Vec<usize> = (0..stream.len()).collect();
        let mut rng = rng_for(&stream, 6);
        let mut single = vec![0u64; stream.len()];
        let mut slots = vec![vec![0u64; stream.len()]; 2];
        for trial in 0..TRIALS {
            let mut r = Reservoir::new();
            r.extend(&indices, &stream, &mut rng);
            let mut m = MultiReservoir::<usize, 2>::new();
            m.extend(&indices, &stream, &mut rng);
            if trial == 0 {
                prop_assert_eq!((r.candidates(), r.invalid()), (stream.len() as u64, invalid as u64));
                prop_assert_eq!((m.candidates(), m.invalid()), (stream.len() as u64, invalid as u64));
            }
            if let Some(&i) = r.sample() {
                prop_assert!(clean[i] > 0.0);
                single[i] += 1;
            }
            for (k, &i) in m.samples().enumerate() {
                prop_assert!(clean[i] > 0.0);
                slots[k][i] += 1;
            }
        }
        assert_fits("Reservoir::extend", &single, &clean);
        assert_fits("MultiReservoir::extend slot 0", &slots[0], &clean);
        assert_fits("MultiReservoir::extend slot 1", &slots[1], &clean);
    }

    /// Lazy construction: `push_with` builds its sample exactly once per
    /// acceptance and never for a rejected candidate, in `Reservoir` and
    /// `MultiReservoir`.
    #[test]
    fn push_with_builds_once_per_acceptance(weights in common::weights(64)) {
        let mut rng = rng_for(&weights, 5);
        let mut single = Reservoir::new();
        let mut multi = MultiReservoir::<usize, 3>::new();
        for (i, &w) in weights.iter().enumerate() {
            let mut built = 0;
            let accepted = single.push_with(|| { built += 1; i }, w, &mut rng);
            prop_assert_eq!(built, u32::from(accepted));
            let mut built = 0;
            let accepted = multi.push_with(|| { built += 1; i }, w, &mut rng);
            prop_assert_eq!(built, u32::from(accepted));
            if accepted {
                prop_assert!(multi.samples().any(|&s| s == i));
            }
        }
    }
}

#[test]
fn chi_square_helpers_match_tables() {
    // Upper 5% points of χ²: 3.841 (1 df), 18.307 (10 df), 124.342 (100 df).
    for (x, df) in [
        (3.841_458_820_694_124, 1),
        (18.307_038_053_275_146, 10),
        (124.342_113_404_148_23, 100),
    ] {
        let p = common::chi_square_p_value(x, df);
        assert!((p - 0.05).abs() < 1e-9, "df {df}: {p}");
    }
    assert!((common::ln_gamma(10.0) - 362_880f64.ln()).abs() < 1e-12);
    // A fair die seen 6000 times as [1000; 6] fits; [1300, 700, …] does not.
    let fair = [1.0 / 6.0; 6];
    assert!(goodness_of_fit(&[1000; 6], &fair) > 0.99);
    assert!(goodness_of_fit(&[1300, 700, 1000, 1000, 1000, 1000], &fair) < ALPHA);
    assert!(two_sample(&[1300, 700, 1000, 1000, 1000, 1000], &[1000; 6], &fair) < ALPHA);
}

/// The power stated at `TRIALS`, computed: at α = 1e-6, a total-variation
/// distance of 0.04 (noncentrality 4·TRIALS·0.04² = 128) is detected with
/// power above 0.99 at up to 64 cells, and one of 0.02 (λ = 32) only with
/// power 0.35 at 10 cells and 0.02 at 64.
#[test]
fn stated_power_holds() {
    let lambda = |tv: f64| 4.0 * TRIALS as f64 * tv * tv;
    for cells in [2, 10, 32, 64] {
        let power = common::chi_square_power(cells - 1, ALPHA, lambda(0.04));
        assert!(power > 0.99, "{cells} cells: {power}");
    }
    let at_10 = common::chi_square_power(9, ALPHA, lambda(0.02));
    let at_64 = common::chi_square_power(63, ALPHA, lambda(0.02));
    assert!((at_10 - 0.35).abs() < 0.01, "{at_10}");
    assert!((at_64 - 0.02).abs() < 0.005, "{at_64}");
    // The helpers against known values: λ = 0 gives power α, and the 1e-6
    // critical value of χ² with 1 df is 23.928 (the square of z = 4.8916).
    assert!((common::chi_square_power(9, ALPHA, 0.0) / ALPHA - 1.0).abs() < 1e-6);
    assert!((common::chi_square_critical(1, ALPHA) - 4.891_638_5f64.powi(2)).abs() < 1e-4);
}

/// The rare-cell test against exact binomial tails: P(Bin(20 000, 1e-6) ≥
/// 3) = 1.31e-6 and ≥ 4 is 6.56e-9; P(Bin(10, 1/2) ≥ 8) = 56/1024.
#[test]
fn binomial_tail_matches_exact_values() {
    let tail = common::binomial_upper_tail;
    assert!((tail(10, 0.5, 8) - 56.0 / 1024.0).abs() < 1e-13);
    assert_eq!(tail(10, 0.5, 0), 1.0);
    assert_eq!(tail(10, 0.0, 1), 0.0);
    // The values from a 40-digit sum of the binomial terms.
    for (k, exact) in [(3, 1.313_298_375_033_853e-6), (4, 6.558_936_677_818_613e-9)] {
        let t = tail(20_000, 1e-6, k);
        assert!((t / exact - 1.0).abs() < 1e-9, "k = {k}: {t} vs {exact}");
    }
    let small: f64 = (8..=10).map(|j| binomial_term(10, 0.5, j)).sum();
    assert!((small - 56.0 / 1024.0).abs() < 1e-15);
}

/// `P(Bin(n, q) = k)` by the product formula, for small k.
fn binomial_term(n: u64, q: f64, k: u64) -> f64 {
    let choose: f64 = (0..k).map(|j| (n - j) as f64 / (j + 1) as f64).product();
    choose * q.powi(k as i32) * (1.0 - q).powf((n - k) as f64)
}

/// Exact probabilities for any finite weights: subnormal ties, a subnormal
/// largest weight, and weights near f64::MAX, with no NaN.
#[test]
fn probabilities_are_exact_at_the_extremes() {
    assert_eq!(probabilities(&[5e-324; 8]), vec![0.125; 8]);
    assert_eq!(probabilities(&[1e-310, 0.0, 1e-310]), vec![0.5, 0.0, 0.5]);
    assert_eq!(
        probabilities(&[5e-324, 0.0, 1.5e-323]),
        vec![0.25, 0.0, 0.75]
    );
    assert_eq!(
        probabilities(&[f64::MAX, f64::MAX, f64::MAX / 2.0]),
        vec![0.4, 0.4, 0.2]
    );
    assert_eq!(probabilities(&[0.0, 0.0]), vec![0.0, 0.0]);
    let p = probabilities(&[1e300, 1e-300]);
    assert_eq!(p[0], 1.0);
    assert!(p[1] == 0.0 || p[1] < 1e-599f64.max(f64::MIN_POSITIVE));
}

/// Whether the checks of `every_sampler_has_the_law_of_the_weights`
/// (`frequencies`, then `assert_fits`) reject `select` on `weights`.
fn rejects(weights: &[f64], select: impl FnMut() -> Option<usize>) -> bool {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        let counts = frequencies(weights, select);
        assert_fits("mutant", &counts, weights);
    }))
    .is_err()
}

/// Broken samplers, run through the same checks as the library, must fail
/// them: each is a mutant that an earlier version of the checks let pass,
/// or that the checks must keep catching.
#[test]
fn broken_samplers_fail_the_checks() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(0xbad);

    // 1. A shared coin across the slots of a merge: four reservoirs over
    //    the halves of [1, 1, 1, 1], merged with one cloned random stream,
    //    so every slot takes the same side. Each slot alone is exact; the
    //    pairs are not. The same construction with independent coins is
    //    the control, and passes.
    let weights = [1.0, 2.0, 1.0, 3.0];
    let merged_slots = |rng: &mut Xoshiro256PlusPlus, shared: bool| {
        let mut left: Vec<Reservoir<usize>> = (0..4).map(|_| Reservoir::new()).collect();
        let mut right = left.clone();
        for k in 0..4 {
            for i in 0..2 {
                left[k].push(i, weights[i], rng);
                right[k].push(i + 2, weights[i + 2], rng);
            }
        }
        let coin = rng.clone();
        let mut out = [0; 4];
        for (k, (mut l, r)) in left.into_iter().zip(right).enumerate() {
            if shared {
                l.merge(r, &mut coin.clone());
            } else {
                l.merge(r, rng);
            }
            out[k] = l.into_sample().unwrap();
        }
        rand::Rng::next_u64(rng);
        Some(out)
    };
    let (p, _) = slot_and_pair_law(&weights, || merged_slots(&mut rng, false));
    assert!(p >= ALPHA, "control: p = {p:e}");
    let (p, at) = slot_and_pair_law(&weights, || merged_slots(&mut rng, true));
    assert!(p < ALPHA, "shared coin passed: p = {p:e} at {at}");

    // 2. A selection that ignores weights below 1% of the largest: ten
    //    weights of 1 and ten of 0.01 (each expected 19.8 times).
    let mut weights = vec![1.0; 10];
    weights.extend([0.01; 10]);
    let ignoring: Vec<f64> = weights
        .iter()
        .map(|&w| if w < 0.1 { 0.0 } else { w })
        .collect();
    assert!(!rejects(&weights, || reservoir_select(&weights, &mut rng)));
    assert!(rejects(&weights, || reservoir_select(&ignoring, &mut rng)));

    // 3. A floor on small probabilities, on one dominant weight: with
    //    probability 1e-3 any positive weight, uniformly. The tiny weights
    //    (probability 1e-12) are then selected about 13 times; the
    //    chi-square alone has one cell and cannot see it.
    let weights = [1e12, 1.0, 0.0, 1.0];
    let floored = |rng: &mut Xoshiro256PlusPlus| {
        if rand::RngExt::random::<f64>(rng) < 1e-3 {
            Some([0, 1, 3][rand::RngExt::random_range(rng, 0..3)])
        } else {
            reservoir_select(&weights, rng)
        }
    };
    let law = probabilities(&weights);
    assert!(common::pool(&law.iter().map(|p| p * TRIALS as f64).collect::<Vec<_>>()).len() < 2);
    assert!(rejects(&weights, || floored(&mut rng)));

    // 4. Chao's coin u·S < w on a plain f64 sum, on eight subnormal ties:
    //    u·S rounds to whole units of 5e-324, so the k-th tie is kept with
    //    probability about 1/(2k) instead of 1/k.
    let weights = [5e-324; 8];
    let naive = |rng: &mut Xoshiro256PlusPlus| {
        let (mut sum, mut selected) = (0.0, None);
        for (i, &w) in weights.iter().enumerate() {
            sum += w;
            if rand::RngExt::random::<f64>(rng) * sum < w {
                selected = Some(i);
            }
        }
        selected
    };
    assert!(!rejects(&weights, || reservoir_select(&weights, &mut rng)));
    assert!(rejects(&weights, || naive(&mut rng)));
}
