//! Selection driven by the caller's uniforms (`Reservoir::push_with_uniform`,
//! `Reservoir::merge_with_uniform`): the law of `push` when the uniforms
//! are uniform, alone, mixed with `push`, `extend` and merges, and under a
//! low-discrepancy sequence; and the exact rule `u · Σw ≤ w` on weights and
//! uniforms where every product is exact.
//!
//! Statistical thresholds: every test fails at p < 1e-6 (`common::ALPHA`);
//! each `goodness_of_fit` call is two tests (the pooled chi-square and the
//! exact tail test of rare cells). Five law checks make 10 tests, so the
//! Bonferroni bound on a false alarm in a run is 1e-5. At `TRIALS` a
//! total-variation distance of 0.04 from the law is detected with power
//! above 0.99 at up to 64 cells (`tests/equivalence.rs`,
//! `stated_power_holds`, at the same number of trials). The seeds are
//! fixed, so a run is deterministic.

mod common;

use common::{ALPHA, goodness_of_fit, probabilities};
use rand::Rng;
use ris::Reservoir;
use ris::stream::keyed;

const TRIALS: u64 = 20_000;

/// Twelve weights: a ramp with a zero, a NaN (weight 0, never selected),
/// a heavy late one and a tiny one.
const WEIGHTS: [f64; 12] = [
    1.0,
    2.0,
    0.0,
    3.0,
    f64::NAN,
    1.5,
    0.25,
    8.0,
    1e-9,
    2.0,
    0.5,
    4.0,
];

/// The law of the valid weights, NaN as 0.
fn law() -> Vec<f64> {
    probabilities(&WEIGHTS.map(|w| if w.is_nan() { 0.0 } else { w }))
}

/// A 53-bit uniform in [0, 1) from a stream.
fn uniform(rng: &mut impl Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
}

/// Selection counts per index over `TRIALS` reservoirs built by `build`
/// from trial `t`'s keyed stream.
fn counts(build: impl Fn(u64) -> Reservoir<usize>) -> Vec<u64> {
    common::counts(WEIGHTS.len(), TRIALS as usize, |t| {
        build(t as u64).into_sample()
    })
}

fn assert_law(name: &str, counts: &[u64]) {
    let p = goodness_of_fit(counts, &law());
    assert!(p >= ALPHA, "{name}: p = {p:e}, counts {counts:?}");
}

/// One caller uniform per candidate gives the law `w_i / Σw`.
#[test]
fn uniforms_alone_give_the_law() {
    let counts = counts(|t| {
        let mut rng = keyed(1, t);
        let mut reservoir = Reservoir::new();
        for (i, &w) in WEIGHTS.iter().enumerate() {
            reservoir.push_with_uniform(i, w, uniform(&mut rng));
        }
        reservoir
    });
    assert_law("push_with_uniform", &counts);
    // The zero and the NaN are never selected.
    assert_eq!((counts[2], counts[4]), (0, 0));
}

/// Caller uniforms between `push` and `extend` on one reservoir: the jump
/// rule resumes afresh after each, and the law is unchanged.
#[test]
fn uniforms_mixed_with_push_and_extend_give_the_law() {
    let indices: Vec<usize> = (0..WEIGHTS.len()).collect();
    let counts = counts(|t| {
        let mut rng = keyed(2, t);
        let mut reservoir = Reservoir::new();
        let by_rng =
            |reservoir: &mut Reservoir<usize>, rng: &mut _, range: core::ops::Range<usize>| {
                for i in range {
                    reservoir.push(i, WEIGHTS[i], rng);
                }
            };
        let by_uniform =
            |reservoir: &mut Reservoir<usize>, rng: &mut _, range: core::ops::Range<usize>| {
                for i in range {
                    reservoir.push_with_uniform(i, WEIGHTS[i], uniform(rng));
                }
            };
        by_rng(&mut reservoir, &mut rng, 0..3);
        by_uniform(&mut reservoir, &mut rng, 3..6);
        reservoir.extend(&indices[6..9], &WEIGHTS[6..9], &mut rng);
        by_uniform(&mut reservoir, &mut rng, 9..10);
        by_rng(&mut reservoir, &mut rng, 10..12);
        reservoir
    });
    assert_law("mixed", &counts);
}

/// A merge decided by the caller's uniform has the law of one pass; so
/// does a merge by the reservoir's own numbers after caller-driven parts.
#[test]
fn merges_by_uniform_give_the_law() {
    let part = |range: core::ops::Range<usize>, rng: &mut rand_xoshiro::Xoshiro256PlusPlus| {
        let mut reservoir = Reservoir::new();
        for i in range {
            let u = uniform(rng);
            reservoir.push_with_uniform(i, WEIGHTS[i], u);
        }
        reservoir
    };
    let by_uniform = counts(|t| {
        let mut rng = keyed(3, t);
        let (mut left, right) = (part(0..5, &mut rng), part(5..12, &mut rng));
        left.merge_with_uniform(right, uniform(&mut rng));
        left
    });
    assert_law("merge_with_uniform", &by_uniform);
    let by_own = counts(|t| {
        let mut rng = keyed(4, t);
        let (mut left, right) = (part(0..7, &mut rng), part(7..12, &mut rng));
        left.merge(right, &mut rng);
        left
    });
    assert_law("merge after uniforms", &by_own);
}

/// A low-discrepancy sequence in place of random uniforms: candidate i of
/// trial t takes `frac(t·α_i + ½)` for `α_i` the fractional part of the
/// square root of the i-th prime (a Kronecker sequence, equidistributed in
/// the 12-cube because the `α_i` are independent over the rationals). The
/// counts fit the law; a quasi-random sequence makes them, if anything,
/// closer than a random one.
#[test]
fn low_discrepancy_uniforms_give_the_law() {
    const PRIMES: [f64; 12] = [2., 3., 5., 7., 11., 13., 17., 19., 23., 29., 31., 37.];
    let counts = counts(|t| {
        let mut reservoir = Reservoir::new();
        for (i, &w) in WEIGHTS.iter().enumerate() {
            let alpha = PRIMES[i].sqrt().fract();
            let u = (t as f64 * alpha + 0.5).fract();
            reservoir.push_with_uniform(i, w, u);
        }
        reservoir
    });
    assert_law("Kronecker", &counts);
}

/// The rule is `u · Σw ≤ w` exactly: on integer weights and dyadic
/// uniforms every product and sum is exact in f64, so a plain loop is the
/// reference, ties included.
#[test]
fn rule_is_u_times_sum_at_most_weight() {
    let mut rng = keyed(5, 0);
    for _ in 0..2_000 {
        let weights: Vec<f64> = (0..8).map(|_| (rng.next_u64() % 5) as f64).collect();
        // Uniforms on a grid of 1/16, so that u·S = w ties happen.
        let uniforms: Vec<f64> = (0..8)
            .map(|_| (rng.next_u64() % 16) as f64 / 16.0)
            .collect();
        let mut reservoir = Reservoir::new();
        let (mut sum, mut expected) = (0.0, None);
        for (i, (&w, &u)) in weights.iter().zip(&uniforms).enumerate() {
            sum += w;
            let taken = reservoir.push_with_uniform(i, w, u);
            let reference = w > 0.0 && u * sum <= w;
            assert_eq!(taken, reference, "{weights:?} {uniforms:?} at {i}");
            if reference {
                expected = Some(i);
            }
        }
        assert_eq!(reservoir.sample().copied(), expected);
        assert_eq!(reservoir.weight_sum(), sum);
    }
}

/// Weights near `f64::MAX` rescale the sum, and the rule still holds: the
/// second of two equal huge weights is taken exactly when u ≤ 1/2.
#[test]
fn huge_weights_keep_the_rule() {
    for (u, taken) in [(0.5, true), (0.500_000_000_000_000_1, false), (0.0, true)] {
        let mut reservoir = Reservoir::new();
        assert!(reservoir.push_with_uniform(0, f64::MAX, 0.999));
        assert_eq!(
            reservoir.push_with_uniform(1, f64::MAX, u),
            taken,
            "u = {u}"
        );
        assert_eq!(reservoir.weight_sum(), f64::INFINITY);
        assert!((reservoir.log_weight_sum() - (f64::MAX.ln() + 2f64.ln())).abs() < 1e-12);
    }
}

/// A uniform outside [0, 1) is refused loudly.
#[test]
#[should_panic(expected = "a uniform in [0, 1)")]
fn uniform_one_panics() {
    Reservoir::new().push_with_uniform(0, 1.0, 1.0);
}

/// NaN is not a uniform.
#[test]
#[should_panic(expected = "a uniform in [0, 1)")]
fn uniform_nan_panics() {
    Reservoir::new().merge_with_uniform(Reservoir::<u8>::new(), f64::NAN);
}

/// An empty side is never taken, even at u = 0, and an empty own side
/// always gives way.
#[test]
fn empty_sides_of_a_merge() {
    let mut full = Reservoir::new();
    full.push_with_uniform(7, 2.0, 0.0);
    full.merge_with_uniform(Reservoir::new(), 0.0);
    assert_eq!(full.sample(), Some(&7));
    let mut empty = Reservoir::new();
    empty.push_with_uniform(1, 0.0, 0.0);
    empty.merge_with_uniform(full, 0.999);
    assert_eq!(empty.sample(), Some(&7));
    assert_eq!((empty.candidates(), empty.weight_sum()), (2, 2.0));
}
