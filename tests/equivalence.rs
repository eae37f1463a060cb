//! The reservoir is the CDF method in law.
//!
//! Every property below runs on weight vectors from `common::weights`:
//! lengths 1 to 64, magnitudes from 1e-300 to 1e301 mixed in one vector,
//! zeros interleaved, subnormals, exact ties, one dominant weight, and
//! increasing and decreasing runs.
//!
//! Statistical thresholds: each chi-square test fails at p < 1e-6
//! (`common::ALPHA`). This file runs at most 64 cases × 8 tests (goodness of
//! fit), 64 × 1 (two-sample), 48 × 1 (merge), 48 × 6 (pairs) and 48 × 3
//! (slice API) tests, 1056 in all, so the Bonferroni bound on any false
//! alarm in a run is 1056 × 1e-6 ≈ 1e-3. The proptest seed is fixed, so a
//! run is deterministic.

mod common;

use common::{ALPHA, Scripted, goodness_of_fit, open_closed, probabilities, seed_of, two_sample};
use proptest::prelude::*;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use ris::cdf::{self, AliasTable, Cdf};
use ris::{MultiReservoir, Reservoir};

/// Trials per case: with at most 64 cells, expected counts of cells with
/// probability ≥ 2.5e-4 reach 5, and a total-variation distance of 0.02
/// is detected (χ² noncentrality ≥ 4 · 20 000 · 0.02² = 32) with power
/// far above one half at α = 1e-6.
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

    /// Telescoping: (w_i/S_i) · Π_{j>i} (1 − w_j/S_j) = w_i/S_M for the
    /// generated weights, in floating point (in logarithms, so that the
    /// product does not underflow).
    #[test]
    fn chao_product_telescopes(weights in common::weights(64)) {
        let sums: Vec<f64> = weights
            .iter()
            .scan(0.0, |s, &w| {
                *s += w;
                Some(*s)
            })
            .collect();
        let total = *sums.last().unwrap();
        for i in 0..weights.len() {
            if weights[i] == 0.0 {
                continue;
            }
            let mut log = weights[i].ln() - sums[i].ln();
            for j in i + 1..weights.len() {
                // 1 − w_j/S_j directly while w_j/S_j ≤ 1/2, where it is well
                // conditioned; otherwise as S_{j−1}/S_j, its exact equal.
                log += if weights[j] <= sums[j - 1] {
                    (-weights[j] / sums[j]).ln_1p()
                } else {
                    sums[j - 1].ln() - sums[j].ln()
                };
            }
            let expected = weights[i].ln() - total.ln();
            // At most 2·64 + 3 logarithms, each of a value below 745 in
            // magnitude, carry an absolute error of at most 745·2⁻⁵² + ε
            // each, 2.2e-11 in all; running sums add ≤ 64ε relative per
            // factor. 1e-10 bounds both.
            prop_assert!((log - expected).abs() < 1e-10, "i = {}: {} vs {}", i, log, expected);
        }
    }
}

proptest! {
    #![proptest_config(common::config(48))]

    /// Merge: a stream split at arbitrary cut points into 2–8 parts, one
    /// reservoir per part, merged in an arbitrary order, has the law of one
    /// pass over the whole stream; `candidates()` and `invalid()` add
    /// exactly, and `weight_sum()` agrees to 1e-12 relative.
    #[test]
    fn merged_parts_have_the_law_of_one_pass(
        weights in common::weights(64),
        cuts in proptest::collection::vec(any::<prop::sample::Index>(), 1..=7),
        order_seed in any::<u64>(),
        invalid_every in 0usize..5,
    ) {
        // The stream, with an invalid weight after every k-th candidate.
        let mut stream = Vec::new();
        for (i, &w) in weights.iter().enumerate() {
            stream.push((i, w));
            if invalid_every > 0 && i % invalid_every == 0 {
                stream.push((usize::MAX, [f64::NAN, -1.0, f64::INFINITY][i % 3]));
            }
        }
        let mut bounds: Vec<usize> = cuts.iter().map(|c| c.index(stream.len() + 1)).collect();
        bounds.push(0);
        bounds.push(stream.len());
        bounds.sort_unstable();
        let parts: Vec<&[(usize, f64)]> = bounds.windows(2).map(|b| &stream[b[0]..b[1]]).collect();
        // A fixed shuffle of the parts (Fisher–Yates on a SplitMix stream).
        let mut order: Vec<usize> = (0..parts.len()).collect();
        let mut state = order_seed;
        for i in (1..order.len()).rev() {
            state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let j = ((state ^ (state >> 31)).wrapping_mul(0xbf58_476d_1ce4_e5b9) >> 11) as usize % (i + 1);
            order.swap(i, j);
        }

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
            let mut merged = Reservoir::new();
            for &k in &order {
                let mut part = Reservoir::new();
                for &(i, w) in parts[k] {
                    part.push(i, w, &mut rng);
                }
                merged.merge(part, &mut rng);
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

    /// K draws are independent draws with replacement: for every pair of
    /// slots (a, b) of a `MultiReservoir<_, 4>`, the joint frequency of
    /// (i, j) is w_i w_j / (Σw)².
    #[test]
    fn slots_are_independent(weights in common::weights(8)) {
        let mut rng = rng_for(&weights, 4);
        let n = weights.len();
        let pairs = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)];
        let mut joint = vec![vec![0u64; n * n]; pairs.len()];
        for _ in 0..TRIALS {
            let mut r = MultiReservoir::<usize, 4>::new();
            for (i, &w) in weights.iter().enumerate() {
                r.push(i, w, &mut rng);
            }
            let s: Vec<usize> = r.samples().copied().collect();
            if s.is_empty() {
                continue;
            }
            for (p, &(a, b)) in pairs.iter().enumerate() {
                joint[p][s[a] * n + s[b]] += 1;
            }
        }
        let single = probabilities(&weights);
        let product: Vec<f64> = (0..n * n).map(|c| single[c / n] * single[c % n]).collect();
        for (p, counts) in joint.iter().enumerate() {
            if counts.iter().sum::<u64>() > 0 {
                let pv = goodness_of_fit(counts, &product);
                prop_assert!(pv >= ALPHA, "slots {:?}: p = {:e}", pairs[p], pv);
            }
        }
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
