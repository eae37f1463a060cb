//! The two-pass path of `Reservoir::extend_with` for a short slice into an
//! empty reservoir: a coupling with a short reference, its random numbers,
//! exact ties, and the law of `extend` between pushes, whichever path it
//! takes.
//!
//! Statistical thresholds: each chi-square test fails at p < 1e-6
//! (`common::ALPHA`) and each `goodness_of_fit` call is two tests; this
//! file makes at most 48 calls, 96 tests, so a false alarm in a run has
//! probability below 1e-4. The proptest seed is fixed.

mod common;

use common::{ALPHA, Scripted, goodness_of_fit, open_closed, probabilities, seed_of};
use proptest::prelude::*;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use ris::{MultiReservoir, Reservoir};

/// Weights per block of the slice path.
const BLOCK: usize = 16;

/// Neumaier's compensated step, as the library adds a weight.
fn plus((hi, lo): (f64, f64), w: f64) -> (f64, f64) {
    let t = hi + w;
    let (big, small) = if hi > w { (hi, w) } else { (w, hi) };
    (t, lo + ((big - t) + small))
}

/// A block's sum in the library's order (eight lanes, then a tree), or
/// NaN when a weight is invalid.
fn block_sum(block: &[f64]) -> f64 {
    if block.iter().any(|w| !(0.0..f64::INFINITY).contains(w)) {
        return f64::NAN;
    }
    let mut lanes = [0.0; 8];
    for chunk in block.chunks_exact(8) {
        for j in 0..8 {
            lanes[j] += chunk[j];
        }
    }
    ((lanes[0] + lanes[1]) + (lanes[2] + lanes[3]))
        + ((lanes[4] + lanes[5]) + (lanes[6] + lanes[7]))
}

/// The reference: the slice's running sums (whole valid blocks at once,
/// anything else weight by weight), `u` from the first word, and the
/// first positive weight whose running sum reaches `u·Σ` exactly; inside
/// a whole block, `start + partial`, with the rest to the block's last
/// positive weight. A slice shorter than a block whose weights are all
/// valid selects by its plain running sums `fl(s + w)` and their plain
/// total instead (the compensated sum is still the one kept).
fn reference(weights: &[f64], word: u64) -> (Option<usize>, f64) {
    let valid = |w: f64| (0.0..f64::INFINITY).contains(&w);
    let plain = weights.len() < BLOCK && weights.iter().all(|&w| valid(w));
    let running = |(hi, lo): (f64, f64)| if plain { hi } else { hi + lo };
    // Every running sum, with the index of the weight it ends at.
    let mut sum = (0.0, 0.0);
    let mut ends: Vec<(usize, f64, Option<f64>)> = Vec::new();
    let whole = weights.len() / BLOCK * BLOCK;
    for (b, block) in weights[..whole].chunks_exact(BLOCK).enumerate() {
        let total = block_sum(block);
        if total.is_finite() {
            let start = sum.0 + sum.1;
            sum = plus(sum, total);
            ends.push((b * BLOCK, sum.0 + sum.1, Some(start)));
        } else {
            for (j, &w) in block.iter().enumerate() {
                if valid(w) {
                    sum = plus(sum, w);
                    ends.push((b * BLOCK + j, sum.0 + sum.1, None));
                }
            }
        }
    }
    for (j, &w) in weights[whole..].iter().enumerate() {
        if valid(w) {
            sum = plus(sum, w);
            ends.push((whole + j, running(sum), None));
        }
    }
    let total = sum.0 + sum.1;
    if total == 0.0 {
        return (None, total);
    }
    let u = open_closed(word);
    let by = running(sum);
    let reaches = |q: f64| !common::exact_product_exceeds(by, u, q);
    for (first, end, block) in ends {
        match block {
            None if weights[first] > 0.0 && reaches(end) => return (Some(first), total),
            Some(start) if reaches(end) => {
                let mut partial = 0.0;
                let mut last = first;
                for (j, &w) in weights[first..first + BLOCK].iter().enumerate() {
                    if w > 0.0 {
                        partial += w;
                        last = first + j;
                        if reaches(start + partial) {
                            return (Some(last), total);
                        }
                    }
                }
                return (Some(last), total);
            }
            _ => {}
        }
    }
    unreachable!("u·Σ ≤ Σ")
}

/// Slices of 2 to 512 weights: the generated vectors, cycled, with
/// invalid weights poisoned in.
fn slice() -> impl Strategy<Value = Vec<f64>> {
    slice_of(512)
}

/// Slices of 2 to `longest` weights, as [`slice`].
fn slice_of(longest: usize) -> impl Strategy<Value = Vec<f64>> {
    (common::weights(64), 2usize..=longest, any::<u64>()).prop_map(|(w, len, poison)| {
        let mut v: Vec<f64> = w.iter().cycle().take(len).copied().collect();
        for (k, bad) in [f64::NAN, -1.0, f64::INFINITY].into_iter().enumerate() {
            if (poison >> (8 * k)) & 1 == 1 {
                let at = ((poison >> (8 * k + 1)) as usize) % v.len();
                v[at] = bad;
            }
        }
        v
    })
}

proptest! {
    #![proptest_config(common::config(256))]

    /// Coupling: on a fresh reservoir, `extend_with` over 2 to 512 weights
    /// whose sum stays below 2⁹⁶⁰ selects exactly the reference's index for
    /// any scripted word, draws one word, and reports the reference's sum; the first push after it
    /// that reaches the sum draws the fresh threshold's word.
    #[test]
    fn extend_is_the_two_pass_reference(weights in slice(), words in proptest::collection::vec(any::<u64>(), 3)) {
        let (expected, total) = reference(&weights, words[0]);
        // Past 2⁹⁶⁰ the slice's sum would need rescaling, and the jump rule
        // takes the slice instead (tested in tests/equivalence.rs).
        prop_assume!(total <= 2f64.powi(960));
        let mut rng = Scripted::new(words.clone());
        let mut r = Reservoir::new();
        let mut built = 0;
        let taken = r.extend_with(&weights, |i| { built += 1; i }, &mut rng);
        prop_assert_eq!(r.sample().copied(), expected);
        prop_assert_eq!(taken, expected.is_some());
        prop_assert_eq!(built, usize::from(expected.is_some()));
        prop_assert_eq!(r.weight_sum(), total);
        prop_assert_eq!(rng.drawn(), usize::from(total > 0.0));
        let invalid = weights.iter().filter(|w| !(0.0..f64::INFINITY).contains(*w)).count();
        prop_assert_eq!((r.candidates(), r.invalid()), (weights.len() as u64, invalid as u64));
        if total > 0.0 {
            // A weight equal to Σ: the jump rule's fresh threshold, drawn
            // now, accepts it when 2Σ·u > Σ, u from the next word.
            let before = rng.drawn();
            let accepted = r.push(usize::MAX, total, &mut rng);
            let u = open_closed(words[before % words.len()]);
            prop_assert_eq!(accepted, common::exact_product_exceeds(r.weight_sum(), u, total));
            // One word for the deferred threshold, one more on acceptance.
            prop_assert_eq!(rng.drawn(), before + 1 + usize::from(accepted));
        }
    }
}

/// The multi-draw slice path against `reference`: slot i of a fresh
/// `MultiReservoir<_, K>` selects the reference's index for word i, each
/// index chosen is built once, and the counts and sum are the reference's.
fn assert_multi_slice<const K: usize>(weights: &[f64], words: &[u64]) -> Result<(), TestCaseError> {
    let total = reference(weights, words[0]).1;
    prop_assume!(total <= 2f64.powi(960));
    let mut rng = Scripted::new(words.to_vec());
    let mut r = MultiReservoir::<usize, K>::new();
    let mut built = Vec::new();
    let taken = r.extend_with(
        weights,
        |i| {
            built.push(i);
            i
        },
        &mut rng,
    );
    prop_assert_eq!(taken, total > 0.0);
    prop_assert_eq!(r.weight_sum(), total);
    let invalid = weights
        .iter()
        .filter(|w| !(0.0..f64::INFINITY).contains(*w))
        .count();
    prop_assert_eq!(
        (r.candidates(), r.invalid()),
        (weights.len() as u64, invalid as u64)
    );
    if total == 0.0 {
        prop_assert_eq!(r.samples().count(), 0);
        prop_assert!(built.is_empty());
        return Ok(());
    }
    let expected: Vec<usize> = words[..K]
        .iter()
        .map(|&word| reference(weights, word).0.expect("Σ > 0"))
        .collect();
    prop_assert_eq!(r.samples().copied().collect::<Vec<_>>(), expected.clone());
    let mut distinct = expected.clone();
    distinct.sort_unstable();
    distinct.dedup();
    built.sort_unstable();
    prop_assert_eq!(built, distinct);
    prop_assert!(rng.drawn() >= K);
    Ok(())
}

proptest! {
    #![proptest_config(common::config(256))]

    /// Coupling: on a fresh `MultiReservoir<_, K>` (K = 4 and 16),
    /// `extend_with` over 2 to 4096 weights gives slot i the reference's
    /// index for the i-th scripted word, so that every slot has the
    /// single-draw law and the slots are independent.
    #[test]
    fn multi_extend_is_the_two_pass_reference(weights in slice_of(4096), words in proptest::collection::vec(any::<u64>(), 24)) {
        assert_multi_slice::<4>(&weights, &words)?;
        assert_multi_slice::<16>(&weights, &words)?;
    }
}

/// Every slice length from 2 to 512 weights (the two-pass limit; the
/// one-slot path keeps its sums in a buffer for 64 weights or one for
/// 512), into a fresh reservoir: `extend_with` selects the reference's
/// index for
/// words at the bottom, middle and top of the uniforms' range, and
/// reports its sum, so that no length reaches a path whose buffer it
/// overflows. Weights of 0 to 4, a fifth of them 0: every sum is exact.
#[test]
fn every_length_selects_the_reference() {
    for len in 2..=512 {
        let weights: Vec<f64> = (0..len).map(|i| ((i * 7 + 3) % 5) as f64).collect();
        for word in [0, u64::MAX / 3, u64::MAX] {
            let (expected, total) = reference(&weights, word);
            let mut rng = Scripted::new(vec![word; 3]);
            let mut r = Reservoir::new();
            r.extend_with(&weights, |i| i, &mut rng);
            assert_eq!(r.sample().copied(), expected, "{len} weights, word {word}");
            assert_eq!(r.weight_sum(), total, "{len} weights");
        }
    }
}

/// Every slice length from 2 to 1 040 weights into a fresh
/// `MultiReservoir<_, K>` for K = 2, 8, 16 and 40 (each side of the counts
/// over kept running sums: at least a block and a weight per slot, at
/// most 256 weights per slot and 64, 512 or 1 024 weights per buffer):
/// slot i selects the reference's index for its own
/// word, spread over the uniforms' range, and each index chosen is built
/// once. Weights of 0 to 4, a fifth of them 0: every sum is exact.
#[test]
fn every_length_selects_the_reference_in_every_slot() {
    fn words(k: usize, len: usize) -> Vec<u64> {
        (0..k as u64)
            .map(|i| (u64::MAX / 16).wrapping_mul(i * 5 + len as u64 % 7) | i)
            .collect()
    }
    for len in 2..=1040 {
        let weights: Vec<f64> = (0..len).map(|i| ((i * 7 + 3) % 5) as f64).collect();
        assert_multi_slice::<2>(&weights, &words(2, len)).unwrap();
        assert_multi_slice::<8>(&weights, &words(8, len)).unwrap();
        assert_multi_slice::<16>(&weights, &words(16, len)).unwrap();
        assert_multi_slice::<40>(&weights, &words(40, len)).unwrap();
    }
}

/// The largest key of the counts' 16-bit sort: 64 slots over 1 024
/// weights, all of them 0 but the last, which every slot takes (index
/// 1 023 above slot 63 is 2¹⁶ − 1, the unused keys' value); it is built
/// once, and the sum is the last weight.
#[test]
fn the_last_of_1024_weights_in_all_64_slots() {
    let mut weights = vec![0.0; 1024];
    weights[1023] = 3.0;
    let words: Vec<u64> = (0..64).map(|i| (i as u64) << 58 | 12345).collect();
    assert_multi_slice::<64>(&weights, &words).unwrap();
    let mut r = MultiReservoir::<usize, 64>::new();
    let mut built = 0;
    r.extend_with(
        &weights,
        |i| {
            built += 1;
            i
        },
        &mut Scripted::new(words),
    );
    assert!(r.samples().all(|&i| i == 1023));
    assert_eq!((built, r.weight_sum()), (1, 3.0));
}

/// Coupling at the boundaries: slot i of a fresh `MultiReservoir<_, K>`
/// (K = 4 and 16) gets the reference's index for scripted words whose
/// uniforms are the grid point at or below each running sum's share
/// `q/Σ` of three slices, one grid step (2⁻⁵³) below it and one and two
/// above, and the smallest and largest uniforms: so a uniform off by a
/// step or two (as `j − 1` for `j + 1` would make it) selects a
/// neighbouring index here. No statistics.
#[test]
fn multi_extend_couples_at_the_boundaries() {
    let step = 1u64 << 11;
    // Ten weights that one by one are lost against 1, so that the plain
    // running sums (1, …, 1, 2) and the compensated ones (up to 2 + 6e-16)
    // part: u = 1/2 selects weight 0 by the former, a tiny one by the
    // latter.
    let mut lost = vec![1.0];
    lost.extend([6e-17; 10]);
    lost.push(1.0);
    for weights in [
        vec![1.0, 2.0, 1.0, 4.0],
        vec![0.5; 24],
        vec![3.0, 0.0, 1.0, 4.0, 8.0, 0.0, 16.0, 32.0],
        lost,
    ] {
        let total: f64 = weights.iter().sum();
        let mut words = vec![0, u64::MAX, u64::MAX - step];
        let mut running = 0.0;
        for &w in &weights[..weights.len() - 1] {
            running += w;
            let at = common::word_for(running / total);
            words.extend([at - step, at, at + step, at + 2 * step]);
        }
        for chunk in words.chunks(4) {
            let mut chunk = chunk.to_vec();
            chunk.resize(4, words[0]);
            assert_multi_slice::<4>(&weights, &chunk).unwrap();
        }
        for chunk in words.chunks(16) {
            let mut chunk = chunk.to_vec();
            chunk.resize(16, words[1]);
            assert_multi_slice::<16>(&weights, &chunk).unwrap();
        }
    }
}

proptest! {
    #![proptest_config(common::config(48))]

    /// Law: pushes (with rejections), then `extend` over a short slice into
    /// that reservoir, then more pushes, select index i with frequency
    /// w_i/Σw over the whole stream, as one pass would.
    #[test]
    fn extend_between_pushes_has_the_law_of_one_pass(
        weights in common::weights(64),
        cuts in (any::<prop::sample::Index>(), any::<prop::sample::Index>()),
    ) {
        let stream: Vec<f64> = weights.iter().cycle().take(3 * weights.len()).copied().collect();
        let (mut a, mut b) = (cuts.0.index(stream.len() + 1), cuts.1.index(stream.len() + 1));
        if a > b {
            core::mem::swap(&mut a, &mut b);
        }
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed_of(&stream) ^ 9);
        let mut counts = vec![0u64; stream.len()];
        for _ in 0..20_000 {
            let mut r = Reservoir::new();
            for (i, &w) in stream[..a].iter().enumerate() {
                r.push(i, w, &mut rng);
            }
            r.extend_with(&stream[a..b], |j| a + j, &mut rng);
            for (i, &w) in stream[b..].iter().enumerate() {
                r.push(b + i, w, &mut rng);
            }
            if let Some(&i) = r.sample() {
                prop_assert!(stream[i] > 0.0);
                counts[i] += 1;
            }
        }
        if counts.iter().sum::<u64>() > 0 {
            let p = goodness_of_fit(&counts, &probabilities(&stream));
            prop_assert!(p >= ALPHA, "p = {:e} for {:?} cut at {}, {}", p, stream, a, b);
        }
    }
}

/// Exact ties: `u·Σ` equal to a running sum belongs to the weight that
/// ends there, both inside a block and at a block's end, however the
/// rounded compare would lean.
#[test]
fn ties_go_to_the_weight_that_reaches_them() {
    // u = 1/2 exactly: the word k with (k >> 11) + 1 = 2⁵².
    let half = ((1u64 << 52) - 1) << 11;
    assert_eq!(open_closed(half), 0.5);
    for (weights, expected) in [
        (vec![1.0, 1.0], 0),
        (vec![1.0, 3.0], 1),
        (vec![3.0, 1.0], 0),
        (vec![1.0; 32], 15),
        (vec![1.0; 40], 19),
    ] {
        assert_eq!(reference(&weights, half).0, Some(expected), "{weights:?}");
        let mut r = Reservoir::new();
        r.extend_with(&weights, |i| i, &mut Scripted::new(vec![half]));
        assert_eq!(r.sample(), Some(&expected), "{weights:?}");
    }
}
