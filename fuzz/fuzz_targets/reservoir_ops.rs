//! Arbitrary push / push_with / try_push / merge sequences on `Reservoir`,
//! with raw f64 bit patterns as weights.

#![no_main]

use arbitrary::Arbitrary;
use libfuzzer_sys::fuzz_target;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use ris::{Reservoir, WeightError};

#[derive(Debug, Arbitrary)]
enum Op {
    Push(u64),
    PushWith(u64),
    TryPush(u64),
    /// Merge a fresh reservoir fed these weights.
    Merge(Vec<u64>),
}

/// A candidate: its position in the whole stream and its weight.
type Sample = (usize, f64);

fuzz_target!(|input: (u64, Vec<Op>)| {
    let (seed, ops) = input;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut reservoir: Reservoir<Sample> = Reservoir::new();
    let (mut candidates, mut invalid, mut next) = (0u64, 0u64, 0usize);
    let mut positive = Vec::new();
    let check = |r: &Reservoir<Sample>, candidates: u64, invalid: u64, positive: &[f64]| {
        assert_eq!(r.candidates(), candidates);
        assert_eq!(r.invalid(), invalid);
        assert!(!r.weight_sum().is_nan());
        assert!(!r.sample_probability().is_nan());
        assert!(!r.contribution_weight(1.0).is_nan());
        match r.sample() {
            Some(&(_, w)) => assert!(w > 0.0, "selected a weight of {w}"),
            None => assert!(positive.is_empty(), "no sample despite positive weights"),
        }
    };
    for op in ops {
        match op {
            Op::Push(bits) | Op::PushWith(bits) | Op::TryPush(bits) => {
                let w = f64::from_bits(bits);
                let valid = WeightError::check(w).is_ok();
                let sample = (next, w);
                match op {
                    Op::Push(_) => {
                        reservoir.push(sample, w, &mut rng);
                    }
                    Op::PushWith(_) => {
                        reservoir.push_with(|| sample, w, &mut rng);
                    }
                    _ => {
                        let before = reservoir.clone();
                        if reservoir.try_push(sample, w, &mut rng).is_err() {
                            assert_eq!(reservoir, before);
                            continue;
                        }
                    }
                }
                next += 1;
                candidates += 1;
                invalid += u64::from(!valid);
                if valid && w > 0.0 {
                    positive.push(w);
                }
            }
            Op::Merge(list) => {
                let mut other = Reservoir::new();
                for bits in list {
                    let w = f64::from_bits(bits);
                    other.push((next, w), w, &mut rng);
                    next += 1;
                    candidates += 1;
                    if WeightError::check(w).is_ok() {
                        if w > 0.0 {
                            positive.push(w);
                        }
                    } else {
                        invalid += 1;
                    }
                }
                reservoir.merge(other, &mut rng);
            }
        }
        check(&reservoir, candidates, invalid, &positive);
    }
});
