//! `f32` weights: the reservoirs widen each to `f64` exactly and
//! accumulate in `f64`, so `f32` weights select exactly as the same values
//! given as `f64`, bit for bit (`Reservoir`, `MultiReservoir`,
//! `DynMultiReservoir`; `push`, `extend` on both its paths, caller
//! uniforms and merges), and every law and extremes test of the `f64` path
//! (`tests/equivalence.rs`, `tests/extremes.rs`, `tests/multi_law.rs`, the
//! 10⁸-candidate drift test) holds for them. The law is also checked
//! directly at the `f32` extremes: sums far past `f32::MAX`, and streams of
//! `f32` subnormals only.
//!
//! Statistical thresholds: every test fails at p < 1e-6 (`common::ALPHA`);
//! each `goodness_of_fit` call is two tests. Three law checks make 6
//! tests, a Bonferroni bound of 6e-6 on a false alarm in a run. At
//! `TRIALS` a total-variation distance of 0.04 is detected with power above
//! 0.99 at up to 64 cells (`tests/equivalence.rs`, `stated_power_holds`).

mod common;

use common::{ALPHA, goodness_of_fit, probabilities};
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use ris::{DynMultiReservoir, MultiReservoir, Reservoir};

const TRIALS: usize = 20_000;

/// `f32` weights of every kind: ordinary, zero, `-0.0`, subnormal,
/// `f32::MAX`, the smallest normal, and the invalid NaN, −1 and +inf.
fn weights(rng: &mut impl Rng, len: usize) -> Vec<f32> {
    (0..len)
        .map(|_| match rng.next_u32() % 12 {
            0 => 0.0,
            1 => -0.0,
            2 => f32::from_bits(1 + rng.next_u32() % 1000),
            3 => f32::MAX,
            4 => f32::MIN_POSITIVE,
            5 => f32::NAN,
            6 => -1.0,
            7 => f32::INFINITY,
            _ => (rng.next_u32() % 1000) as f32 / 7.0,
        })
        .collect()
}

/// The same calls with `f32` weights and with their `f64` values give the
/// same state: samples, sums, counts and probabilities, bit for bit.
#[test]
fn f32_weights_select_as_their_f64_values() {
    let mut source = Xoshiro256PlusPlus::seed_from_u64(32);
    for case in 0..300 {
        let len = 1 + (case * 7) % 700;
        let narrow = weights(&mut source, len);
        let wide: Vec<f64> = narrow.iter().map(|&w| f64::from(w)).collect();
        let samples: Vec<usize> = (0..len).collect();
        let half = len / 2;
        let (mut a, mut b) = (
            Xoshiro256PlusPlus::seed_from_u64(case as u64),
            Xoshiro256PlusPlus::seed_from_u64(case as u64),
        );

        // One draw: extend (two-pass into an empty reservoir), push, caller
        // uniforms, then a merge of a part built by extend.
        let mut r32 = Reservoir::new();
        let mut r64 = Reservoir::new();
        r32.extend(&samples[..half], &narrow[..half], &mut a);
        r64.extend(&samples[..half], &wide[..half], &mut b);
        for i in half..len {
            if i % 3 == 0 {
                let u = (i as f64 * 0.618_033_988_749_895).fract();
                r32.push_with_uniform(i, narrow[i], u);
                r64.push_with_uniform(i, wide[i], u);
            } else {
                r32.push(i, narrow[i], &mut a);
                r64.push(i, wide[i], &mut b);
            }
        }
        let (mut p32, mut p64) = (Reservoir::new(), Reservoir::new());
        p32.extend(&samples, &narrow, &mut a);
        p64.extend(&samples, &wide, &mut b);
        r32.merge(p32, &mut a);
        r64.merge(p64, &mut b);
        assert_eq!(r32.sample(), r64.sample(), "case {case}");
        assert_eq!(r32.weight_sum().to_bits(), r64.weight_sum().to_bits());
        assert_eq!(
            r32.log_weight_sum().to_bits(),
            r64.log_weight_sum().to_bits()
        );
        assert_eq!(
            (r32.candidates(), r32.invalid()),
            (r64.candidates(), r64.invalid())
        );
        assert_eq!(
            r32.sample_probability().to_bits(),
            r64.sample_probability().to_bits()
        );
        assert_eq!(
            r32.try_push(0, f32::NAN, &mut a),
            r64.try_push(0, f64::NAN, &mut b)
        );

        // K draws, compile-time and run-time K.
        let mut m32 = MultiReservoir::<usize, 4>::new();
        let mut m64 = MultiReservoir::<usize, 4>::new();
        m32.extend(&samples, &narrow, &mut a);
        m64.extend(&samples, &wide, &mut b);
        m32.push(len, 2.5f32, &mut a);
        m64.push(len, 2.5f64, &mut b);
        assert_eq!(m32.into_samples(), m64.into_samples(), "case {case}");
        let mut d32 = DynMultiReservoir::new(10);
        let mut d64 = DynMultiReservoir::new(10);
        for i in 0..len {
            d32.push(i, narrow[i], &mut a);
            d64.push(i, wide[i], &mut b);
        }
        assert_eq!(d32.weight_sum().to_bits(), d64.weight_sum().to_bits());
        assert_eq!(d32.into_samples(), d64.into_samples(), "case {case}");
    }
}

/// Selection counts of one reservoir per trial, by `extend` and by `push`.
fn counts(weights: &[f32], seed: u64) -> [Vec<u64>; 2] {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let samples: Vec<usize> = (0..weights.len()).collect();
    let by_extend = common::counts(weights.len(), TRIALS, |_| {
        let mut r = Reservoir::new();
        r.extend(&samples, weights, &mut rng);
        r.into_sample()
    });
    let by_push = common::counts(weights.len(), TRIALS, |_| {
        let mut r = Reservoir::new();
        for (i, &w) in weights.iter().enumerate() {
            r.push(i, w, &mut rng);
        }
        r.into_sample()
    });
    [by_extend, by_push]
}

/// Weights whose sum is 24 times `f32::MAX` (far past `f32`'s range, where
/// an `f32` running sum is +inf and every later coin `w/∞ = 0` fails) keep
/// the exact law.
#[test]
fn sums_past_f32_max_keep_the_law() {
    let weights: Vec<f32> = (0..24)
        .map(|i| if i % 3 == 0 { f32::MAX } else { f32::MAX / 2.0 })
        .collect();
    let law = probabilities(&weights.iter().map(|&w| f64::from(w)).collect::<Vec<_>>());
    for (name, counts) in ["extend", "push"].iter().zip(counts(&weights, 1)) {
        let p = goodness_of_fit(&counts, &law);
        assert!(p >= ALPHA, "{name}: p = {p:e}");
    }
}

/// A stream of `f32` subnormals only (multiples of the smallest, 2⁻¹⁴⁹)
/// keeps the law `w_i / Σw`, where `f32` arithmetic would round every
/// ratio to a few bits.
#[test]
fn f32_subnormals_keep_the_law() {
    let weights: Vec<f32> = (1..=12).map(|i| f32::from_bits(i * 3)).collect();
    let law = probabilities(&weights.iter().map(|&w| f64::from(w)).collect::<Vec<_>>());
    let [by_extend, _] = counts(&weights, 2);
    let p = goodness_of_fit(&by_extend, &law);
    assert!(p >= ALPHA, "p = {p:e}");
}
