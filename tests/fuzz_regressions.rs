//! Replays every saved fuzz crash through its harness as an ordinary test.
//!
//! A crash found by `cargo fuzz` is copied, once fixed, into
//! `fuzz/regressions/<target>/`; this test decodes each file exactly as
//! libFuzzer's `fuzz_target!` does (`arbitrary_take_rest`) and runs the same
//! invariant checks. The tests after the replays feed the harnesses inputs
//! that each of their checks fails on when the library breaks that
//! property.

#[path = "../fuzz/harness.rs"]
mod harness;

use std::path::Path;

use arbitrary::{Arbitrary, Unstructured};
use harness::Op::{self, Extend, ExtendWith, Merge, Push, PushWith, TryPush};
use harness::{ExactSum, cdf_baselines, multi_reservoir, reservoir_ops, reuse_combine};
use ris::reuse::{Finished, ReuseWeights};

/// Runs `run` on every input saved for `target`; returns how many ran.
fn replay<I: for<'a> Arbitrary<'a>>(target: &str, run: impl Fn(I)) -> usize {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fuzz/regressions")
        .join(target);
    let mut count = 0;
    for entry in std::fs::read_dir(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
        let path = entry.unwrap().path();
        let bytes = std::fs::read(&path).unwrap();
        let input = I::arbitrary_take_rest(Unstructured::new(&bytes))
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        run(input);
        count += 1;
    }
    count
}

/// Σw of a subnormal reservoir merged with an empty one: u·Σw rounded to 0
/// and the empty side's (absent) sample replaced the selection. And a fault
/// of the harness itself (`sum-near-max`): a sum 1.5 ulp above f64::MAX,
/// rightly reported as +∞, was flagged because the check compared
/// logarithms, which cannot tell such sums from f64::MAX. (Re-encoded when
/// `Op` gained `Extend` and `ExtendWith`: same operations.)
#[test]
fn reservoir_ops_regressions() {
    assert!(replay("reservoir_ops", harness::reservoir_ops::run) >= 1);
}

/// The same fault in `MultiReservoir`'s slot-wise merge.
#[test]
fn multi_reservoir_regressions() {
    assert!(replay("multi_reservoir", harness::multi_reservoir::run) >= 1);
}

/// The inputs on which the fuzzer failed `Reuse::combine` broken on
/// purpose, each found within 3 s from an empty corpus: the pairwise
/// canonical's own share M_c/ΣM dropped (`pairwise-canonical-share`), the
/// constant weighting's W divided by ΣM − M_c + 1 instead of ΣM
/// (`constant-divisor`), the confidence total capped before the MIS
/// weights (`capped-total`), and this domain's target read at input 0
/// instead of the canonical (`canonical-at-zero`). They seed the fuzzer
/// in `.ci/run`.
#[test]
fn reuse_combine_regressions() {
    assert!(replay("reuse_combine", harness::reuse_combine::run) >= 4);
}

/// Runs `ops` through both reservoir harnesses.
fn both(ops: &[Op]) {
    for seed in 0..4 {
        reservoir_ops::run(reservoir_ops::Input {
            seed,
            ops: ops.to_vec(),
        });
        multi_reservoir::run(multi_reservoir::Input {
            seed,
            ops: ops.to_vec(),
        });
    }
}

fn bits(w: f64) -> u64 {
    w.to_bits()
}

/// Fails when `try_push` returns `Ok` for an invalid weight (here NaN),
/// or changes anything when it returns `Err`.
#[test]
fn try_push_takes_only_valid_weights() {
    both(&[
        TryPush(bits(f64::NAN)),
        TryPush(bits(-1.0)),
        TryPush(bits(f64::INFINITY)),
        TryPush(bits(-0.0)),
        TryPush(bits(2.0)),
        TryPush(bits(f64::NAN)),
        TryPush(bits(f64::NEG_INFINITY)),
    ]);
}

/// Fails when an invalid weight, +∞ in particular, can be selected:
/// `w > 0` alone passes +∞.
#[test]
fn selected_weights_are_finite() {
    both(&[
        Push(bits(f64::INFINITY)),
        PushWith(bits(f64::INFINITY)),
        Push(bits(1.0)),
        Push(bits(f64::INFINITY)),
        Extend {
            weights: vec![bits(f64::INFINITY)],
            blocks: 2,
        },
    ]);
}

/// Fails on a plain running sum: 1 then addends of exactly half an ulp,
/// each of which a plain sum rounds away (ties to even), so after nine of
/// them it is 9u = 4.5 ulps short; the compensated sum is exact.
#[test]
fn weight_sum_is_compensated() {
    let half_ulp = bits(f64::EPSILON / 2.0);
    let mut ops = vec![Push(bits(1.0))];
    for _ in 0..4 {
        ops.extend([PushWith(half_ulp), Push(half_ulp), TryPush(half_ulp)]);
    }
    ops.push(Merge(vec![half_ulp; 12]));
    both(&ops);
}

/// Fails when Σw saturates at f64::MAX instead of reading +∞ (a sum an ulp
/// above it, within 1e-16 in ln), or overflows a sum that rounds to
/// f64::MAX; the exact threshold, f64::MAX plus half an ulp, rounds to +∞.
#[test]
fn overflow_is_decided_both_ways() {
    let max = bits(f64::MAX);
    both(&[Push(max), Push(bits(2f64.powi(969)))]);
    both(&[Push(max), Push(bits(2f64.powi(970)))]);
    both(&[Push(max), Push(bits(2f64.powi(971)))]);
    both(&[Merge(vec![max]), Merge(vec![bits(2f64.powi(971))])]);
    both(&[Push(bits(f64::MAX / 2.0)), Push(bits(f64::MAX / 2.0))]);
}

/// Whole blocks through `extend`: a first block must be pushed weight by
/// weight (it crosses the empty reservoir's bound), later ones of small
/// weights are skipped, yet validated, and blocks with NaN, +∞ or huge
/// weights go weight by weight. Fails when a crossing block is skipped (no
/// sample despite a positive sum), or a skipped one is miscounted.
#[test]
fn extend_crosses_and_skips_blocks() {
    let ones = vec![bits(1.0); 16];
    let negative = vec![bits(1.0), bits(-1.0), bits(-0.0), bits(5e-324)];
    let mixed = vec![
        bits(1e-300),
        bits(f64::NAN),
        bits(f64::MAX),
        bits(-1.0),
        bits(0.0),
        bits(5e-324),
        bits(f64::INFINITY),
        bits(-0.0),
    ];
    let big = Push(bits(1e300));
    let extends: [fn(Vec<u64>, u8) -> Op; 2] = [
        |weights, blocks| Extend { weights, blocks },
        |weights, blocks| ExtendWith { weights, blocks },
    ];
    for extend in extends {
        both(&[extend(ones.clone(), 0)]);
        both(&[extend(ones.clone(), 1), extend(ones.clone(), 0)]);
        both(&[big.clone(), extend(vec![bits(1.0)], 15), Push(bits(1.0))]);
        both(&[big.clone(), extend(negative.clone(), 3)]);
        both(&[big.clone(), extend(vec![bits(1.0), bits(f64::NAN)], 3)]);
        both(&[big.clone(), extend(vec![bits(f64::INFINITY), 0], 3)]);
        both(&[
            extend(mixed.clone(), 3),
            extend(vec![bits(f64::MAX / 8.0)], 3),
        ]);
        both(&[extend(vec![bits(1e-300)], 4), extend(mixed.clone(), 15)]);
    }
}

/// Fails when `probability(k)` of `Cdf` or `AliasTable` is off w_k/Σw by a
/// few ulps more than their plain sums explain.
#[test]
fn cdf_probabilities_are_exact_ratios() {
    for weights in [
        vec![1.0, 3.0],
        vec![0.1, 0.2, 0.7],
        vec![f64::MAX, f64::MAX, f64::MAX / 2.0],
        vec![5e-324; 8],
        vec![1.0, 0.0, f64::EPSILON, 1e-300, -0.0, 5e-324],
    ] {
        for u in [0, u64::MAX / 3, u64::MAX] {
            cdf_baselines::run(cdf_baselines::Input {
                weights: weights.iter().map(|&w| w.to_bits()).collect(),
                u,
                column: 1,
            });
        }
    }
}

/// The harnesses' exact reference sum agrees with simple cases.
#[test]
fn exact_sum_reference() {
    let mut s = ExactSum::new();
    assert!(s.is_zero());
    for _ in 0..4 {
        s.add(f64::MAX);
    }
    assert!((s.ln() - (f64::MAX.ln() + 4f64.ln())).abs() < 1e-13);
    assert_eq!(s.to_f64(), f64::INFINITY);
    let mut t = ExactSum::new();
    t.add(5e-324);
    t.add(5e-324);
    assert!((t.ln() - 1e-323f64.ln()).abs() < 1e-13);
    assert_eq!(t.to_f64(), 1e-323);
    assert_eq!(t.ratio(5e-324), 0.5);
    let mut u = ExactSum::new();
    u.add(1.0);
    for _ in 0..1000 {
        u.add(1e-16);
    }
    // ln(m) + e·ln 2 cancels to 1e-13 from terms near 44: 1e-14 absolute.
    assert!((u.ln() - (1.0 + 1e-13f64).ln()).abs() < 1e-14);
    // Rounded once: 1 + 1000·1e-16 to the nearest f64.
    assert_eq!(u.to_f64(), 1.0 + 1e-13);
    assert_eq!(u.abs_diff(&ExactSum::of(1.0)), {
        let mut d = ExactSum::new();
        (0..1000).for_each(|_| d.add(1e-16));
        d
    });
    assert_eq!(ExactSum::of(3.0).shr(1), ExactSum::of(1.5));
    assert_eq!(ExactSum::of(1e-323).shr(1), ExactSum::of(5e-324));
    assert_eq!(ExactSum::of(5e-324).shr(1), ExactSum::new());
    // Ties to even, in the normal range.
    let mut tie = ExactSum::of(1.0);
    tie.add(f64::EPSILON / 2.0);
    assert_eq!(tie.to_f64(), 1.0);
    tie.add(5e-324);
    assert_eq!(tie.to_f64(), 1.0 + f64::EPSILON);
    // Ratios: w/Σ for Σ = 3, huge and tiny.
    let three = ExactSum::of(3.0);
    assert_eq!(three.ratio(1.0), 1.0 / 3.0);
    assert_eq!(three.ratio(0.0), 0.0);
    assert_eq!(s.ratio(f64::MAX), 0.25);
    assert_eq!(s.ratio(5e-324), 0.0);
    assert_eq!(ExactSum::of(1.0).ratio(1e-310), 1e-310);
    // The overflow threshold, f64::MAX plus half an ulp, decided exactly.
    let mut max = ExactSum::new();
    max.add(f64::MAX);
    assert!(!max.rounds_to_infinity());
    assert_eq!(max.to_f64(), f64::MAX);
    let half_ulp = 2f64.powi(970);
    let mut below = max.clone();
    below.add(half_ulp / 2.0);
    assert!(!below.rounds_to_infinity());
    assert_eq!(below.to_f64(), f64::MAX);
    let mut at = max.clone();
    at.add(half_ulp);
    assert!(at.rounds_to_infinity());
    assert_eq!(at.to_f64(), f64::INFINITY);
    assert_eq!(at, ExactSum::overflow_threshold());
    assert_eq!(f64::MAX + half_ulp, f64::INFINITY);
    assert_eq!(f64::MAX + half_ulp / 2.0, f64::MAX);
    let mut two = harness::Reference::new();
    two.see(2.0);
    harness::check_sum(2.0, 2f64.ln(), &two);
    harness::check_sum(2.0 * (1.0 + 2.0 * f64::EPSILON), 2f64.ln(), &two);
}

/// `check_sum` rejects a sum 5 ulps off and an overflow read as f64::MAX.
#[test]
#[should_panic(expected = "exact")]
fn check_sum_rejects_five_ulps() {
    let mut two = harness::Reference::new();
    two.see(2.0);
    harness::check_sum(2.0 * (1.0 + 5.0 * f64::EPSILON), 2f64.ln(), &two);
}

#[test]
#[should_panic(expected = "rounds to +∞")]
fn check_sum_rejects_a_saturated_sum() {
    let mut r = harness::Reference::new();
    r.see(f64::MAX);
    r.see(2f64.powi(971));
    harness::check_sum(f64::MAX, r.sum.ln(), &r);
}

/// The `reuse_combine` harness on inputs at the extremes: W near f64::MAX
/// and subnormal, empty inputs with confidence, NaN, infinite, negative
/// and subnormal targets, an out-of-range canonical and a canonical of
/// confidence 0, under each weighting. The harness checks the documented
/// evaluation counts, the confidence under the cap, a valid W and a
/// selection of a positive target only.
#[test]
fn reuse_combine_extremes() {
    let targets = vec![
        f64::NAN.to_bits(),
        1.0f64.to_bits(),
        f64::INFINITY.to_bits(),
        (-2.0f64).to_bits(),
        5e-324f64.to_bits(),
        f64::MAX.to_bits(),
        0.0f64.to_bits(),
        3.5f64.to_bits(),
    ];
    let inputs = vec![
        (f64::MAX.to_bits(), 3, 1),
        (0.0f64.to_bits(), 7, 2),
        (5e-324f64.to_bits(), 1, 5),
        (2.5f64.to_bits(), 0, 7),
        (1e-300f64.to_bits(), u32::MAX, 3),
        (f64::NAN.to_bits(), 2, 1),
        (0.75f64.to_bits(), 4, 4),
    ];
    combine_each(&inputs, &targets, &[0, 1, 3, 9], &[(1, u32::MAX), (2, 5)]);
}

/// The `reuse_combine` harness on `inputs` and `targets` under each
/// weighting, for each canonical index and each (seed, cap).
fn combine_each(
    inputs: &[(u64, u32, u8)],
    targets: &[u64],
    canonicals: &[u8],
    runs: &[(u64, u32)],
) {
    for weights in 0..4 {
        for &canonical in canonicals {
            for &(seed, cap) in runs {
                reuse_combine::run(reuse_combine::Input {
                    seed,
                    weights,
                    canonical,
                    cap,
                    inputs: inputs.to_vec(),
                    targets: targets.to_vec(),
                });
            }
        }
    }
}

/// The harness's plain combination agrees with the formulas written out
/// for two inputs: a neighbour n = (y₀, W = 0.5, M = 3) that cannot produce
/// y₁, and the canonical c = (y₁, W = 0.25, M = 1), with p̂_c = (2, 4) and
/// p̂_n = (1, 0) at (y₀, y₁). Pairwise: m_n(y₀) = ¾ · 3/(3 + 2) = 0.45,
/// m_c(y₁) = ¼ + ¾ · 4/4 = 1, Σw = 0.45·2·0.5 + 1·4·0.25 = 1.45. Balance:
/// m_n(y₀) = 3/(3 + 2) = 0.6, Σw = 1.6. Z: Σw = 3·2·0.5 + 1·4·0.25 = 4,
/// Z(y₀) = 4, Z(y₁) = 1. Constant: Σw = 4 over ΣM = 4. W = Σw / (p̂_c(y) ·
/// divisor) for each selection, and the constant weights sum to ¼ at y₁.
#[test]
fn plain_reuse_matches_the_formulas() {
    let inputs = [
        Finished::new(0u8, 0.5, 1.0, 3),
        Finished::new(1u8, 0.25, 4.0, 1),
    ];
    let target = |j: usize, y: &u8| [[1.0, 0.0], [2.0, 4.0]][j][usize::from(*y)];
    for (weights, w) in [
        (ReuseWeights::Pairwise, [1.45 / 2.0, 1.45 / 4.0]),
        (ReuseWeights::Balance, [1.6 / 2.0, 1.6 / 4.0]),
        (ReuseWeights::Z, [4.0 / (2.0 * 4.0), 4.0 / 4.0]),
        (
            ReuseWeights::Constant,
            [4.0 / (2.0 * 4.0), 4.0 / (4.0 * 4.0)],
        ),
    ] {
        let plain = reuse_combine::Plain {
            weights,
            inputs: &inputs,
            canonical: 1,
            target: &target,
        };
        plain.check_partition();
        for (s, expected) in w.into_iter().enumerate() {
            let got = plain.log_w(s).unwrap().exp();
            assert!(
                (got - expected).abs() <= 1e-14,
                "{weights:?}, W({s}) = {got}, not {expected}"
            );
        }
    }
    let constant = reuse_combine::Plain {
        weights: ReuseWeights::Constant,
        inputs: &inputs,
        canonical: 1,
        target: &target,
    };
    assert!((constant.log_mis(1, &1).exp() - 0.25).abs() <= 1e-15);
    let pairwise = reuse_combine::Plain {
        weights: ReuseWeights::Pairwise,
        ..constant
    };
    assert!((pairwise.log_mis(0, &0).exp() - 0.45).abs() <= 1e-15);
    assert!((pairwise.log_mis(1, &0).exp() - 0.55).abs() <= 1e-15);
}

/// `Reuse::combine` against the plain combination where the bugs of a
/// capped total and a fixed canonical hide: the canonical first, in the
/// middle and last; a binding cap (ΣM = 1 001 008 against a cap of 50) and
/// none; confidences from 1 to 10⁶; targets that differ per domain, one
/// domain blind at some samples; under each weighting and 16 seeds (the
/// selection is random). Fails when ΣM is capped before the weights, or
/// the target of input 0 is read for this domain's.
#[test]
fn reuse_combine_matches_the_plain_combination() {
    let inputs = vec![
        (0.5f64.to_bits(), 1, 0),
        (2.0f64.to_bits(), 1000, 1),
        (0.125f64.to_bits(), 1_000_000, 2),
        (1e-3f64.to_bits(), 7, 3),
    ];
    // targets[(7·domain + y) % 11]: every domain sees other values.
    let targets: Vec<u64> = [3.0, 0.5, 0.0, 8.0, 1.0, 2.5, 0.25, 6.0, 0.0, 1.5, 4.0]
        .iter()
        .map(|t: &f64| t.to_bits())
        .collect();
    let runs: Vec<(u64, u32)> = (0..16)
        .flat_map(|seed| [(seed, 50), (seed, u32::MAX)])
        .collect();
    combine_each(&inputs, &targets, &[0, 2, 3], &runs);
}
