//! The law of `MultiReservoir` (WRSWR-SKIP: one threshold for the K slots,
//! a truncated binomial slot count at each crossing, a partial Fisher–Yates
//! for which slots): the slots are K independent draws with replacement.
//!
//! Streams: shorter than K, of length K, and of 200 candidates with heavy
//! late ones (a weight equal to the running sum, so that about half the
//! slots turn over at one candidate, and one of an eighth of it, in the
//! range of the inversion), with a zero and an invalid weight mixed in; and
//! streams whose every candidate after the direct phase crosses with
//! several slots at once ([`crossing`]).
//!
//! Statistical thresholds: every chi-square test fails at p < 1e-6
//! (`common::ALPHA`), and each `goodness_of_fit` call is two tests (the
//! pooled chi-square and the exact tail test of the rare cells). Counted
//! per test below: slot counts 143 calls, slot and pair laws 39 + 294 on
//! every path, merges 17 + 24, the reference sampler's control 8; 525
//! calls or 1050 tests in all, so the Bonferroni bound on any false alarm
//! in a run is 1050 × 1e-6 = 1.05e-3. The
//! seeds are fixed, so a run is deterministic. The broken variants must
//! fail the same checks (their rejections are not false alarms).

mod common;

use common::{
    ALPHA, Counted, Scripted, chi_square_power, goodness_of_fit, ln_gamma, probabilities,
};
use rand::{Rng, RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use ris::{DynMultiReservoir, MultiReservoir};

/// Trials per law: at α = 1e-6, a total-variation distance of 0.04 between
/// the true and the tested law (noncentrality at least 4·TRIALS·0.04² =
/// 128) is detected with power above 0.99 at up to 64 cells
/// (`tests/equivalence.rs`, `stated_power_holds`).
const TRIALS: usize = 20_000;

/// An invalid weight's index: it must never be selected.
const INVALID: usize = usize::MAX;

/// What candidate `i` of weight `w` is pushed as: its index, or
/// [`INVALID`] for a NaN or negative weight.
fn label(i: usize, w: f64) -> usize {
    if w.is_nan() || w < 0.0 { INVALID } else { i }
}

fn rng(seed: u64) -> Xoshiro256PlusPlus {
    Xoshiro256PlusPlus::seed_from_u64(seed)
}

/// `P(Bin(n, q) = c)` for `c` in `0..=n`, by logarithms.
fn binomial_pmf(n: usize, q: f64) -> Vec<f64> {
    (0..=n)
        .map(|c| {
            if q == 0.0 || q == 1.0 {
                return f64::from(u8::from(c == if q == 0.0 { 0 } else { n }));
            }
            let (n, c) = (n as f64, c as f64);
            (ln_gamma(n + 1.0) - ln_gamma(c + 1.0) - ln_gamma(n - c + 1.0)
                + c * q.ln()
                + (n - c) * (-q).ln_1p())
            .exp()
        })
        .collect()
}

/// The weights as the law sees them: an invalid weight counts as 0.
fn clean(weights: &[f64]) -> Vec<f64> {
    weights
        .iter()
        .map(|&w| {
            if (0.0..f64::INFINITY).contains(&w) {
                w
            } else {
                0.0
            }
        })
        .collect()
}

/// Weights `1, 2, 3, 1, 2, …` of length `len`, with the candidate at
/// `len / 2` zero and an invalid weight after it when `len ≥ 4`.
fn short(len: usize) -> Vec<f64> {
    let mut w: Vec<f64> = (0..len).map(|i| 1.0 + (i % 3) as f64).collect();
    if len >= 4 {
        w[len / 2] = 0.0;
        w.insert(len / 2 + 1, f64::NAN);
    }
    w
}

/// 200 candidates of weight in [0.5, 1.5), but: at 100 the running sum (so
/// p = 1/2 there), at 150 an eighth of it, at 199 the running sum again; a
/// zero at 60 and an invalid weight at 61.
fn heavy_late() -> Vec<f64> {
    let mut w = Vec::new();
    let mut sum = 0.0;
    for i in 0..200 {
        let x = match i {
            100 | 199 => sum,
            150 => sum / 8.0,
            60 => 0.0,
            61 => -1.0,
            _ => 0.5 + ((i * 37) % 100) as f64 / 100.0,
        };
        w.push(x);
        if x > 0.0 {
            sum += x;
        }
    }
    w
}

/// The candidates tested on `heavy_late`.
const HEAVY_TESTED: [usize; 7] = [0, 1, 17, 100, 150, 198, 199];

/// One pass of a `MultiReservoir<_, K>` by `push`; the slots' indices.
fn by_push<const K: usize>(weights: &[f64], rng: &mut Xoshiro256PlusPlus) -> Vec<usize> {
    let mut r = MultiReservoir::<usize, K>::new();
    for (i, &w) in weights.iter().enumerate() {
        r.push(label(i, w), w, rng);
    }
    r.samples().copied().collect()
}

/// One pass by `extend` into an empty reservoir: the two-pass slice path.
fn by_extend<const K: usize>(weights: &[f64], rng: &mut Xoshiro256PlusPlus) -> Vec<usize> {
    let mut r = MultiReservoir::<usize, K>::new();
    let indices: Vec<usize> = (0..weights.len()).collect();
    r.extend(&indices, weights, rng);
    r.samples().copied().collect()
}

/// The first candidate by `push`, the rest by `extend` into a reservoir
/// that holds weight: the streaming path, whole blocks skipped against the
/// threshold.
fn by_push_then_extend<const K: usize>(
    weights: &[f64],
    rng: &mut Xoshiro256PlusPlus,
) -> Vec<usize> {
    let mut r = MultiReservoir::<usize, K>::new();
    r.push(0, weights[0], rng);
    let indices: Vec<usize> = (1..weights.len()).collect();
    r.extend(&indices, &weights[1..], rng);
    r.samples().copied().collect()
}

/// The first 100 candidates by `extend` (the slice path, whose threshold is
/// drawn at the first push after it), the rest by `push`, starting with
/// the heavy candidate 100 (a weight equal to the running sum), whose
/// crossing depends on that threshold being drawn from the slice's sum.
fn by_extend_then_push<const K: usize>(
    weights: &[f64],
    rng: &mut Xoshiro256PlusPlus,
) -> Vec<usize> {
    let cut = weights.len().min(100);
    let mut r = MultiReservoir::<usize, K>::new();
    let indices: Vec<usize> = (0..cut).collect();
    r.extend(&indices, &weights[..cut], rng);
    for (i, &w) in weights.iter().enumerate().skip(cut) {
        r.push(label(i, w), w, rng);
    }
    r.samples().copied().collect()
}

/// The smallest p-value of the slot-count tests: for each candidate j of
/// `tested`, the number of slots holding j over `TRIALS` draws of `draw`
/// against Binomial(K, w_j/Σw); one `goodness_of_fit` call per candidate.
/// Panics if a slot ever holds a zero or invalid weight.
fn count_law(
    weights: &[f64],
    k: usize,
    tested: &[usize],
    mut draw: impl FnMut() -> Vec<usize>,
) -> (f64, String) {
    let clean = clean(weights);
    let law = probabilities(&clean);
    let mut hist = vec![vec![0u64; k + 1]; tested.len()];
    for _ in 0..TRIALS {
        let slots = draw();
        assert_eq!(slots.len(), k, "every slot is filled");
        for &i in &slots {
            assert!(i != INVALID && clean[i] > 0.0, "slot holds {i}");
        }
        for (t, &j) in tested.iter().enumerate() {
            hist[t][slots.iter().filter(|&&i| i == j).count()] += 1;
        }
    }
    let mut worst = (1.0, String::from("nothing tested"));
    for (t, &j) in tested.iter().enumerate() {
        let p = goodness_of_fit(&hist[t], &binomial_pmf(k, law[j]));
        if p < worst.0 {
            worst = (p, format!("candidate {j}, K = {k}: {:?}", hist[t]));
        }
    }
    worst
}

/// Asserts `count_law` on a `MultiReservoir<_, K>` by push, and when
/// `extend` is set by extend alone, push then extend, and extend then push,
/// for the candidates `tested` of `weights`.
fn assert_counts<const K: usize>(weights: &[f64], tested: &[usize], extend: bool, seed: u64) {
    let mut rng = rng(seed);
    let (p, at) = count_law(weights, K, tested, || by_push::<K>(weights, &mut rng));
    assert!(p >= ALPHA, "push: p = {p:e} at {at}");
    if extend {
        let (p, at) = count_law(weights, K, tested, || by_extend::<K>(weights, &mut rng));
        assert!(p >= ALPHA, "extend: p = {p:e} at {at}");
        let (p, at) = count_law(weights, K, tested, || {
            by_push_then_extend::<K>(weights, &mut rng)
        });
        assert!(p >= ALPHA, "push then extend: p = {p:e} at {at}");
        let (p, at) = count_law(weights, K, tested, || {
            by_extend_then_push::<K>(weights, &mut rng)
        });
        assert!(p >= ALPHA, "extend then push: p = {p:e} at {at}");
    }
}

/// The number of slots holding candidate j is Binomial(K, w_j/Σw), for
/// K ∈ {4, 10, 16}, on streams shorter than K and of length K (every
/// candidate tested) and on `heavy_late` (by push and by extend), and for
/// K = 1 and K = 70 (past 64 slots: inversion up to `K p = 64`, coins in two
/// words of mask) on `heavy_late`. Calls: 2 + 5 + 8 (short; `short(K/2)`
/// has no zero or invalid weight below 4), 4 + 10 + 16 (length K, one
/// candidate of each being zero), 7 × 3 × 4 (heavy: push, extend, push
/// then extend, extend then push) and 7 × 2 (K = 1, 70): 143.
#[test]
fn slot_counts_are_binomial() {
    fn for_k<const K: usize>(seed: u64) {
        let half = short(K / 2);
        let tested: Vec<usize> = (0..half.len()).filter(|&i| !half[i].is_nan()).collect();
        assert_counts::<K>(&half, &tested, false, seed);
        let full: Vec<f64> = short(K).into_iter().filter(|w| !w.is_nan()).collect();
        assert_eq!(full.len(), K);
        let tested: Vec<usize> = (0..K).collect();
        assert_counts::<K>(&full, &tested, false, seed + 1);
        assert_counts::<K>(&heavy_late(), &HEAVY_TESTED, true, seed + 2);
    }
    for_k::<4>(10);
    for_k::<10>(20);
    for_k::<16>(30);
    assert_counts::<1>(&heavy_late(), &HEAVY_TESTED, false, 40);
    assert_counts::<70>(&heavy_late(), &HEAVY_TESTED, false, 50);
}

/// The group of each candidate among `groups` groups of about equal
/// probability under `law`: the group of candidate i is where the middle
/// of its share of the cumulative law falls, so that candidates stay in
/// index order and a heavy candidate has a group of its own.
fn groups_of(law: &[f64], groups: usize) -> Vec<usize> {
    let mut before = 0.0;
    law.iter()
        .map(|&p| {
            let middle = before + p / 2.0;
            before += p;
            ((middle * groups as f64) as usize).min(groups - 1)
        })
        .collect()
}

/// The smallest p-value of the laws of every slot (its index against
/// w_i/Σw) and of the pairs `pairs` (the joint groups of the two slots'
/// indices, 8 groups of about equal probability, against the product of
/// the group laws).
fn slot_and_pair_law(
    weights: &[f64],
    k: usize,
    pairs: &[(usize, usize)],
    mut draw: impl FnMut() -> Vec<usize>,
) -> (f64, String) {
    const GROUPS: usize = 8;
    let clean = clean(weights);
    let law = probabilities(&clean);
    let n = weights.len();
    let group = groups_of(&law, GROUPS);
    let mut groups = [0.0; GROUPS];
    for (i, &p) in law.iter().enumerate() {
        groups[group[i]] += p;
    }
    let product: Vec<f64> = (0..GROUPS * GROUPS)
        .map(|c| groups[c / GROUPS] * groups[c % GROUPS])
        .collect();
    let mut single = vec![vec![0u64; n]; k];
    let mut joint = vec![vec![0u64; GROUPS * GROUPS]; pairs.len()];
    for _ in 0..TRIALS {
        let slots = draw();
        for (s, &i) in slots.iter().enumerate() {
            assert!(i != INVALID && clean[i] > 0.0, "slot {s} holds {i}");
            single[s][i] += 1;
        }
        for (p, &(a, b)) in pairs.iter().enumerate() {
            joint[p][group[slots[a]] * GROUPS + group[slots[b]]] += 1;
        }
    }
    let mut worst = (1.0, String::from("nothing tested"));
    for (s, counts) in single.iter().enumerate() {
        let p = goodness_of_fit(counts, &law);
        if p < worst.0 {
            worst = (p, format!("slot {s}"));
        }
    }
    for (pair, counts) in pairs.iter().zip(&joint) {
        let p = goodness_of_fit(counts, &product);
        if p < worst.0 {
            worst = (p, format!("slots {pair:?}"));
        }
    }
    worst
}

/// The pairs of slots tested at K = 16: neighbours, first and last, and
/// across.
const PAIRS_16: [(usize, usize); 8] = [
    (0, 1),
    (1, 2),
    (7, 8),
    (14, 15),
    (0, 15),
    (3, 12),
    (5, 9),
    (2, 13),
];

/// The pairs of slots tested at K = 10.
const PAIRS_10: [(usize, usize); 5] = [(0, 1), (4, 5), (0, 9), (2, 7), (3, 8)];

/// Every slot has the law w_i/Σw and pairs of slots the product law
/// (slots independent), for K = 16 on `heavy_late` (16 slots, 8 pairs:
/// neighbours, first and last, and across) and K = 10 on a stream of
/// length 10 (10 slots, 5 pairs). Calls: 16 + 8 + 10 + 5 = 39.
#[test]
fn slots_have_the_law_and_are_independent() {
    let weights = heavy_late();
    let mut rng = rng(60);
    let (p, at) = slot_and_pair_law(&weights, 16, &PAIRS_16, || {
        by_push::<16>(&weights, &mut rng)
    });
    assert!(p >= ALPHA, "K = 16: p = {p:e} at {at}");
    let weights: Vec<f64> = short(10).into_iter().filter(|w| !w.is_nan()).collect();
    let (p, at) = slot_and_pair_law(&weights, 10, &PAIRS_10, || {
        by_push::<10>(&weights, &mut rng)
    });
    assert!(p >= ALPHA, "K = 10: p = {p:e} at {at}");
}

/// A stream whose candidates cross often with several slots at once: 2K
/// candidates of one weight (the direct phase), then `after` candidates
/// each of `c = 0.9/(K − 1)` times the running sum, so that each has
/// `p = c/(1 + c)` with `K p ≈ 0.9 < 1` (the inversion's range, where a
/// crossing of r ≥ 2 slots picks them by the partial Fisher–Yates) and
/// crosses with probability `1 − (1 − p)^K ≈ 0.6`, two or more slots in
/// about 40% of the crossings. The weights end near 10²⁹⁰, so that the
/// sum passes the 2⁹⁶⁰ at which the sums rescale: `extend` then takes the
/// streaming path (crossings, block skips) rather than the two-pass scan.
fn crossing(k: usize, after: usize) -> Vec<f64> {
    let c = 0.9 / (k - 1) as f64;
    let growth = (1.0 + c).powi(after as i32);
    let first = 1e290 / (2 * k) as f64 / growth;
    let mut weights = vec![first; 2 * k];
    let mut sum = first * (2 * k) as f64;
    for _ in 0..after {
        weights.push(c * sum);
        sum += c * sum;
    }
    weights
}

/// Every slot has the law w_i/Σw and pairs of slots the product law, for
/// K = 4 (all 6 pairs), 10 (5 pairs) and 16 (8 pairs) on [`crossing`],
/// by `push`, by `extend` alone and by push then extend: the paths that
/// choose the slots of a crossing by the partial Fisher–Yates, whose
/// subset must be uniform whatever the permutation before it. Each K on
/// two streams: a few crossings after the direct phase (4, 5 and 8), where
/// the permutation is still the identity that the first candidate set, and
/// many (60, 150 and 240). Calls: (4 + 6 + 10 + 5 + 16 + 8) × 3 × 2 = 294.
#[test]
fn crossing_slots_have_the_law_on_every_path() {
    fn for_k<const K: usize>(afters: [usize; 2], pairs: &[(usize, usize)], seed: u64) {
        for after in afters {
            let weights = crossing(K, after);
            let mut rng = rng(seed + after as u64);
            let at_case = format!("K = {K}, {after} after the direct phase");
            let (p, at) =
                slot_and_pair_law(&weights, K, pairs, || by_push::<K>(&weights, &mut rng));
            assert!(p >= ALPHA, "push, {at_case}: p = {p:e} at {at}");
            let (p, at) =
                slot_and_pair_law(&weights, K, pairs, || by_extend::<K>(&weights, &mut rng));
            assert!(p >= ALPHA, "extend, {at_case}: p = {p:e} at {at}");
            let (p, at) = slot_and_pair_law(&weights, K, pairs, || {
                by_push_then_extend::<K>(&weights, &mut rng)
            });
            assert!(p >= ALPHA, "push then extend, {at_case}: p = {p:e} at {at}");
        }
    }
    let all4 = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)];
    for_k::<4>([4, 60], &all4, 110);
    for_k::<10>([5, 150], &PAIRS_10, 1000);
    for_k::<16>([8, 240], &PAIRS_16, 2000);
}

/// `weights` cut at `cuts` into parts, one `MultiReservoir<_, K>` per part
/// (an empty one merged in too), built by `push` or, with `extend_parts`,
/// by one `extend` each (the two-pass scan, which draws no coins), merged
/// right to left into the first, and the rest of the stream from `tail` on
/// pushed after the merges.
fn merged<const K: usize>(
    weights: &[f64],
    cuts: &[usize],
    tail: usize,
    extend_parts: bool,
    rng: &mut Xoshiro256PlusPlus,
) -> Vec<usize> {
    let mut bounds = vec![0];
    bounds.extend_from_slice(cuts);
    bounds.push(tail);
    let mut parts: Vec<MultiReservoir<usize, K>> = bounds
        .windows(2)
        .map(|range| {
            let mut part = MultiReservoir::new();
            if extend_parts {
                let indices: Vec<usize> = (range[0]..range[1]).collect();
                part.extend(&indices, &weights[range[0]..range[1]], rng);
            } else {
                for (i, &w) in weights.iter().enumerate().take(range[1]).skip(range[0]) {
                    part.push(label(i, w), w, rng);
                }
            }
            part
        })
        .collect();
    parts.push(MultiReservoir::new());
    let mut merged = parts.pop().expect("an empty part");
    while let Some(mut part) = parts.pop() {
        part.merge(merged, rng);
        merged = part;
    }
    for (i, &w) in weights.iter().enumerate().skip(tail) {
        merged.push(label(i, w), w, rng);
    }
    merged.samples().copied().collect()
}

/// Merge, then keep pushing, has the law of one pass: `heavy_late` cut
/// into [0, 50), [50, 120), [120, 170) (heavy candidates at 100 and 150 in
/// the parts) and an empty part, merged, then 170..200 pushed (the heavy
/// last candidate after the merges): slot counts of the 7 tested
/// candidates, and the laws of slots 0, 1, 2 and of pairs (0, 1), (1, 2),
/// for K = 10 (12 calls); and
/// parts of 3 candidates, merged while the slots are still decided
/// directly, then the rest pushed, for K = 16 (5 calls). The candidate and
/// invalid counts add exactly. Calls: 17.
#[test]
fn merge_then_push_has_the_law_of_one_pass() {
    let weights = heavy_late();
    let mut rng = rng(70);
    let (p, at) = count_law(&weights, 10, &HEAVY_TESTED, || {
        merged::<10>(&weights, &[50, 120], 170, false, &mut rng)
    });
    assert!(p >= ALPHA, "K = 10: p = {p:e} at {at}");
    let (p, at) = slot_and_pair_law(&weights, 3, &[(0, 1), (1, 2)], || {
        let mut slots = merged::<10>(&weights, &[50, 120], 170, false, &mut rng);
        slots.truncate(3);
        slots
    });
    assert!(p >= ALPHA, "K = 10 slots: p = {p:e} at {at}");
    let (p, at) = count_law(&weights, 16, &[0, 2, 5, 100, 199], || {
        merged::<16>(&weights, &[3, 6], 9, false, &mut rng)
    });
    assert!(p >= ALPHA, "K = 16, early merge: p = {p:e} at {at}");

    // Exact counts through merges.
    let mut a = MultiReservoir::<usize, 4>::new();
    let mut b = MultiReservoir::<usize, 4>::new();
    for (i, &w) in weights.iter().enumerate() {
        let target = if i % 3 == 0 { &mut a } else { &mut b };
        target.push(i, w, &mut rng);
    }
    a.merge(b, &mut rng);
    assert_eq!((a.candidates(), a.invalid()), (200, 1));
    let total: f64 = clean(&weights).iter().sum();
    assert!((a.weight_sum() - total).abs() <= 1e-12 * total);
}

/// Merges alone have the law of one pass: `heavy_late` cut into
/// [0, 50), [50, 120), [120, 200) and an empty part, each part by one
/// `extend` (no coins before the merges), merged and nothing pushed
/// after, so that every slot is what the merges' coins left it: slot
/// counts of the 7 tested candidates and the laws of slots 0, 1, 2 and of
/// pairs (0, 1), (1, 2), for K = 4 and K = 16 (2 × 12 calls: 24). A merge
/// whose coins took every slot would leave it the empty part's nothing,
/// and the reservoir without samples.
#[test]
fn merges_alone_have_the_law_of_one_pass() {
    fn for_k<const K: usize>(seed: u64) {
        let weights = heavy_late();
        let cuts = [50, 120];
        let mut rng = rng(seed);
        let (p, at) = count_law(&weights, K, &HEAVY_TESTED, || {
            merged::<K>(&weights, &cuts, weights.len(), true, &mut rng)
        });
        assert!(p >= ALPHA, "K = {K}: p = {p:e} at {at}");
        let (p, at) = slot_and_pair_law(&weights, 3, &[(0, 1), (1, 2)], || {
            let mut slots = merged::<K>(&weights, &cuts, weights.len(), true, &mut rng);
            slots.truncate(3);
            slots
        });
        assert!(p >= ALPHA, "K = {K} slots: p = {p:e} at {at}");
    }
    for_k::<4>(140);
    for_k::<16>(150);
}

/// The truncated binomial of a crossing, `P(r = i | r ≥ 1)` for
/// Binomial(k, p), by its definition: the least `r` with `u` at most the
/// cumulative sum of `C(k, i) p^i (1 − p)^(k−i) / (1 − (1 − p)^k)`, and the
/// distance of `u` to the nearest cumulative sum.
fn reference_count(k: usize, p: f64, u: f64) -> (usize, f64) {
    let none = (1.0 - p).powi(k as i32);
    let mut choose = 1.0;
    let mut cumulative = 0.0;
    let mut nearest = f64::INFINITY;
    let mut r = k;
    for i in 1..=k {
        choose *= (k - i + 1) as f64 / i as f64;
        cumulative += choose * p.powi(i as i32) * (1.0 - p).powi((k - i) as i32) / (1.0 - none);
        nearest = nearest.min((u - cumulative).abs());
        if u <= cumulative && r == k {
            r = i;
        }
    }
    (r, nearest)
}

/// The inversion of the slot count by the ratio `P(i + 1)/P(i) =
/// factor(k, i)/(i + 1) · p/(1 − p)`, from `P(1)`, capped at k. The right
/// factor is `k − i`; StreamSampling.jl's is one less (its `(n − i)`
/// where `(n − i + 1)` belongs, in its own indexing).
fn ratio_count(k: usize, p: f64, u: f64, factor: fn(usize, usize) -> f64) -> usize {
    let q = 1.0 - p;
    let mut term = k as f64 * p * q.powi(k as i32 - 1) / (1.0 - q.powi(k as i32));
    let (mut r, mut cumulative) = (1, term);
    while u > cumulative && r < k {
        term *= factor(k, r) / (r + 1) as f64 * p / q;
        r += 1;
        cumulative += term;
    }
    r
}

fn right_factor(k: usize, i: usize) -> f64 {
    (k - i) as f64
}

fn stream_sampling_factor(k: usize, i: usize) -> f64 {
    (k - i) as f64 - 1.0
}

/// The slot count of one crossing of a `MultiReservoir<_, K>`, driven by
/// scripted words: slots filled with candidate 0 (weight 1, which fills
/// them without a random number), merged with a reservoir of candidate 1
/// (weight `b`), all words u64::MAX (so each slot keeps candidate 0, as
/// u = 1 has u·Σw > b, and the fresh threshold has V = 1: the largest of
/// uniforms all 1), then candidate 2 of weight `c` pushed with the words
/// `word, MAX, MAX, …`: it crosses (its running sum passes 1 + b), and the
/// first word of its push is the uniform of its slot count.
fn scripted_count<const K: usize>(b: f64, c: f64, word: u64) -> usize {
    let mut max = Scripted::new(vec![u64::MAX]);
    let mut a = MultiReservoir::<usize, K>::new();
    a.push(0, 1.0, &mut max);
    let mut other = MultiReservoir::<usize, K>::new();
    other.push(1, b, &mut max);
    a.merge(other, &mut max);
    assert!(a.samples().all(|&i| i == 0));
    let mut words = vec![u64::MAX; 4 * K + 64];
    words[0] = word;
    let mut script = Scripted::new(words);
    assert!(a.push(2, c, &mut script));
    assert!(a.samples().all(|&i| i == 0 || i == 2));
    a.samples().filter(|&&i| i == 2).count()
}

/// Coupling: the slot count of a crossing is the truncated-binomial
/// inversion of its uniform, the same `r` as the definition's for the same
/// uniform, for K ∈ {2, 3, 4, 10, 16, 64} and `K p < 1` (the inversion's
/// range; above it the slots are coins), and K = 100 with `p` up to 1/2,
/// at 200 uniforms each (those within 1e-9 of a boundary, where rounding
/// may decide, skipped). The ratio inversion with the right factor agrees
/// too, and StreamSampling.jl's factor disagrees for K ≥ 3. No statistics.
#[test]
fn slot_count_couples_with_the_definition() {
    fn for_k<const K: usize>(fractions: &[f64]) -> (usize, usize) {
        let b = 1.0 / 1024.0;
        let (mut compared, mut broken_differs) = (0, 0);
        for &f in fractions {
            // c chosen so that p = c / (1 + b + c) ≈ f / K.
            let target = f / K as f64;
            let scale = (1u64 << 30) as f64;
            let c = ((1.0 + b) * target / (1.0 - target) * scale).round() / scale;
            let p = c / (1.0 + b + c);
            for i in 0..200 {
                let u_wanted = (i as f64 + 0.5) / 200.0;
                let word = common::word_for(u_wanted);
                let u = common::open_closed(word);
                let (r, nearest) = reference_count(K, p, u);
                if nearest < 1e-9 {
                    continue;
                }
                let got = scripted_count::<K>(b, c, word);
                assert_eq!(got, r, "K = {K}, p = {p}, u = {u}");
                assert_eq!(
                    ratio_count(K, p, u, right_factor),
                    r,
                    "K = {K}, p = {p}, u = {u}"
                );
                broken_differs += usize::from(ratio_count(K, p, u, stream_sampling_factor) != r);
                compared += 1;
            }
        }
        (compared, broken_differs)
    }
    let small = [0.02, 0.2, 0.5, 0.9, 0.99];
    for (k, (compared, broken)) in [
        (2, for_k::<2>(&small)),
        (3, for_k::<3>(&small)),
        (4, for_k::<4>(&small)),
        (10, for_k::<10>(&small)),
        (16, for_k::<16>(&small)),
        (64, for_k::<64>(&small)),
        (100, for_k::<100>(&[0.5, 5.0, 20.0, 50.0])),
    ] {
        assert!(compared > 700, "K = {k}: {compared} compared");
        if k >= 3 {
            assert!(broken > 0, "K = {k}: the broken factor agreed everywhere");
        } else {
            assert_eq!(broken, 0, "K = 2 has no second ratio");
        }
    }
}

/// WRSWR-SKIP written out plainly (f64 sum, threshold `S·U^(−1/K)`, slot
/// count by `ratio_count` with `factor`, partial Fisher–Yates over
/// `0..K`), for running the slot-count checks on a broken factor.
fn reference_skip(
    weights: &[f64],
    k: usize,
    factor: fn(usize, usize) -> f64,
    rng: &mut Xoshiro256PlusPlus,
) -> Vec<usize> {
    let mut slots = vec![INVALID; k];
    let (mut sum, mut threshold) = (0.0, 0.0);
    for (i, &w) in weights.iter().enumerate() {
        if !(w > 0.0 && w < f64::INFINITY) {
            continue;
        }
        sum += w;
        if sum <= threshold {
            continue;
        }
        let p = w / sum;
        let r = if p >= 1.0 {
            k
        } else {
            ratio_count(k, p, common::open_closed(rng.next_u64()), factor)
        };
        let mut order: Vec<usize> = (0..k).collect();
        for t in 0..r {
            order.swap(t, rng.random_range(t..k));
            slots[order[t]] = i;
        }
        threshold = sum * common::open_closed(rng.next_u64()).powf(-1.0 / k as f64);
    }
    slots
}

/// The slot-count checks reject StreamSampling.jl's factor. The control
/// (the plain reference with the right factor) passes on `heavy_late` with
/// K = 16 (7 calls) and on `[1, 1]` (1 call): 8 calls. The broken factor
/// fails both. On `[1, 1]` the count of candidate 1 is exactly
/// Binomial(16, 1/2) (the second candidate fails to cross with
/// probability 2⁻¹⁶ = P(0)); with the broken factor each `P(r)` for r < K
/// is multiplied by `(K − r)/(K − 1)` and the rest of the mass goes to
/// r = K: a total-variation distance above 0.4, detected with power above
/// 1 − 1e-6 at a tenth of `TRIALS`.
#[test]
fn stream_sampling_factor_fails_the_slot_counts() {
    let mut rng = rng(80);
    let weights = heavy_late();
    let (p, at) = count_law(&weights, 16, &HEAVY_TESTED, || {
        reference_skip(&weights, 16, right_factor, &mut rng)
    });
    assert!(p >= ALPHA, "control: p = {p:e} at {at}");
    let (p, at) = count_law(&weights, 16, &HEAVY_TESTED, || {
        reference_skip(&weights, 16, stream_sampling_factor, &mut rng)
    });
    assert!(p < ALPHA, "broken factor passed: p = {p:e} at {at}");

    let pair = [1.0, 1.0];
    let (p, _) = count_law(&pair, 16, &[1], || {
        reference_skip(&pair, 16, right_factor, &mut rng)
    });
    assert!(p >= ALPHA, "control on [1, 1]: p = {p:e}");
    let (p, at) = count_law(&pair, 16, &[1], || {
        reference_skip(&pair, 16, stream_sampling_factor, &mut rng)
    });
    assert!(
        p < ALPHA,
        "broken factor passed on [1, 1]: p = {p:e} at {at}"
    );
    // The broken law of the count on [1, 1] against the right one: their
    // total-variation distance δ gives a noncentrality of at least
    // 4·n·δ² (Cauchy–Schwarz), detected with power above 1 − 1e-6 at
    // α = 1e-6 already at n = TRIALS/10.
    let right = binomial_pmf(16, 0.5);
    let mut broken: Vec<f64> = (0..16)
        .map(|r| {
            if r == 0 {
                right[0]
            } else {
                right[r] * (16 - r) as f64 / 15.0
            }
        })
        .collect();
    broken.push(1.0 - broken.iter().sum::<f64>());
    let distance: f64 = 0.5
        * right
            .iter()
            .zip(&broken)
            .map(|(p, q)| (p - q).abs())
            .sum::<f64>();
    assert!(distance > 0.4, "δ = {distance}");
    let lambda = 4.0 * (TRIALS / 10) as f64 * distance * distance;
    let power = chi_square_power(16, ALPHA, lambda);
    assert!(power > 1.0 - 1e-6, "λ = {lambda}: power {power}");
}

/// Exact counts: pushes, `try_push`, `extend` and merges with NaN,
/// negative, infinite and zero weights count every candidate and every
/// invalid one exactly, `try_push` leaves the reservoir unchanged on an
/// invalid weight, and no slot ever holds an invalid or zero weight (over
/// 2000 seeds, K = 16, every path: the first candidates, crossings, heavy
/// ones). No statistics.
#[test]
fn counts_are_exact_and_invalid_weights_are_never_selected() {
    let bad = [f64::NAN, -1.0, f64::INFINITY, f64::NEG_INFINITY, -0.0];
    let mut weights = heavy_late();
    for (j, &b) in bad.iter().enumerate() {
        weights.insert(7 + 31 * j, b);
    }
    let valid = |w: f64| (0.0..f64::INFINITY).contains(&w);
    let invalid = weights.iter().filter(|&&w| !valid(w)).count() as u64;
    let indices: Vec<usize> = (0..weights.len()).collect();
    for seed in 0..2000 {
        let mut rng = rng(90 + seed);
        let mut r = MultiReservoir::<usize, 16>::new();
        let mut tried = MultiReservoir::<usize, 16>::new();
        for (i, &w) in weights.iter().enumerate() {
            r.push(i, w, &mut rng);
            let before = tried.clone();
            match tried.try_push(i, w, &mut rng) {
                Ok(_) => assert!(valid(w)),
                Err(_) => {
                    assert!(!valid(w));
                    assert_eq!(tried, before);
                }
            }
        }
        assert_eq!(
            (r.candidates(), r.invalid()),
            (weights.len() as u64, invalid)
        );
        assert_eq!(
            (tried.candidates(), tried.invalid()),
            (weights.len() as u64 - invalid, 0)
        );
        let mut e = MultiReservoir::<usize, 16>::new();
        e.extend(&indices[..90], &weights[..90], &mut rng);
        let mut f = MultiReservoir::<usize, 16>::new();
        f.extend(&indices[90..], &weights[90..], &mut rng);
        e.merge(f, &mut rng);
        assert_eq!(
            (e.candidates(), e.invalid()),
            (weights.len() as u64, invalid)
        );
        for m in [&r, &tried, &e] {
            assert_eq!(m.samples().count(), 16);
            assert!(m.samples().all(|&i| weights[i] > 0.0 && valid(weights[i])));
            for slot in 0..16 {
                let p = m.sample_probability(slot);
                assert!(p > 0.0 && p <= 1.0, "{p}");
            }
        }
    }
}

/// Laziness past 64 slots and for many: `push_with` builds the sample
/// exactly once when some slot takes it and never otherwise, and the built
/// sample is then in some slot, for K = 16 and K = 70 over `heavy_late`
/// repeated. No statistics.
#[test]
fn push_with_builds_once_per_taken_candidate() {
    fn for_k<const K: usize>(seed: u64) {
        let mut rng = rng(seed);
        let weights: Vec<f64> = heavy_late().into_iter().cycle().take(1000).collect();
        let mut r = MultiReservoir::<usize, K>::new();
        for (i, &w) in weights.iter().enumerate() {
            let mut built = 0;
            let taken = r.push_with(
                || {
                    built += 1;
                    i
                },
                w,
                &mut rng,
            );
            assert_eq!(built, u32::from(taken));
            if taken {
                assert!(r.samples().any(|&s| s == i));
            }
        }
    }
    for_k::<16>(100);
    for_k::<70>(101);
}

/// Cost, in random words (no clock): many slots decide only their first
/// 128 candidates directly, at ⌈K/4⌉ words each, and then cross their
/// threshold, about `K ln(M/128)` slot replacements of a few words each.
/// A direct phase of 2K candidates would draw 2K·⌈K/4⌉ words, K²/2, before
/// any threshold: 506 074 words here with it, 43 213 without (seed 60).
#[test]
fn many_slots_decide_few_candidates_directly() {
    let k = 1_000;
    let weights: Vec<f64> = (0..20_000).map(|i| 1.0 + (i % 7) as f64).collect();
    for extend in [false, true] {
        let mut rng = Counted::new(rng(60));
        let mut r = DynMultiReservoir::new(k);
        if extend {
            r.extend_with(&weights, |i| i, &mut rng);
        } else {
            for (i, &w) in weights.iter().enumerate() {
                r.push(i, w, &mut rng);
            }
        }
        assert_eq!(r.samples().count(), k);
        let direct = 128 * k.div_ceil(4) as u64;
        assert!(
            rng.words() < direct + 60_000,
            "{} words, extend {extend}",
            rng.words()
        );
    }
}
