//! Replays every saved fuzz crash through its harness as an ordinary test.
//!
//! A crash found by `cargo fuzz` is copied, once fixed, into
//! `fuzz/regressions/<target>/`; this test decodes each file exactly as
//! libFuzzer's `fuzz_target!` does (`arbitrary_take_rest`) and runs the same
//! invariant checks.

#[path = "../fuzz/harness.rs"]
mod harness;

use std::path::Path;

use arbitrary::{Arbitrary, Unstructured};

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
/// logarithms, which cannot tell such sums from f64::MAX.
#[test]
fn reservoir_ops_regressions() {
    assert!(replay("reservoir_ops", harness::reservoir_ops::run) >= 1);
}

/// The same fault in `MultiReservoir`'s slot-wise merge.
#[test]
fn multi_reservoir_regressions() {
    assert!(replay("multi_reservoir", harness::multi_reservoir::run) >= 1);
}

/// The harnesses' exact reference sum agrees with simple cases.
#[test]
fn exact_sum_reference() {
    let mut s = harness::ExactSum::new();
    assert!(s.is_zero());
    for _ in 0..4 {
        s.add(f64::MAX);
    }
    assert!((s.ln() - (f64::MAX.ln() + 4f64.ln())).abs() < 1e-13);
    let mut t = harness::ExactSum::new();
    t.add(5e-324);
    t.add(5e-324);
    assert!((t.ln() - 1e-323f64.ln()).abs() < 1e-13);
    let mut u = harness::ExactSum::new();
    u.add(1.0);
    for _ in 0..1000 {
        u.add(1e-16);
    }
    // ln(m) + e·ln 2 cancels to 1e-13 from terms near 44: 1e-14 absolute.
    assert!((u.ln() - (1.0 + 1e-13f64).ln()).abs() < 1e-14);
    // The overflow threshold, f64::MAX plus half an ulp, decided exactly.
    let mut max = harness::ExactSum::new();
    max.add(f64::MAX);
    assert!(!max.rounds_to_infinity());
    let half_ulp = 2f64.powi(970);
    let mut below = max.clone();
    below.add(half_ulp / 2.0);
    assert!(!below.rounds_to_infinity());
    let mut at = max.clone();
    at.add(half_ulp);
    assert!(at.rounds_to_infinity());
    assert_eq!(f64::MAX + half_ulp, f64::INFINITY);
    assert_eq!(f64::MAX + half_ulp / 2.0, f64::MAX);
    harness::check_sum(2.0, 2f64.ln(), &{
        let mut v = harness::ExactSum::new();
        v.add(2.0);
        v
    });
}
