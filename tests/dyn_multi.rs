//! `DynMultiReservoir` (K at run time) is `MultiReservoir` (K at compile
//! time): for the same K, seed and calls, the same samples, weight sums,
//! counts, probabilities and W, bit for bit, by `push`, `extend` (both its
//! paths) and `merge`. So every law test of `MultiReservoir`
//! (`tests/multi_law.rs`) holds for it.

use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use ris::{DynMultiReservoir, MultiReservoir};

/// Weights with zeros, a NaN, a heavy late one and a long tail, so that
/// crossings take several slots at once and `extend` skips whole blocks.
fn weights(len: usize) -> Vec<f64> {
    (0..len)
        .map(|i| match i % 37 {
            5 => 0.0,
            11 => f64::NAN,
            29 => 40.0,
            _ => 1.0 + (i % 7) as f64 / 3.0,
        })
        .collect()
}

/// Runs the same calls on both types and compares everything they report.
fn same<const K: usize>(seed: u64) {
    let w = weights(700);
    let samples: Vec<usize> = (0..w.len()).collect();
    let mut a = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut b = a.clone();
    let mut fixed = MultiReservoir::<usize, K>::new();
    let mut dynamic = DynMultiReservoir::new(K);
    // push, then extend (a short slice into an empty part takes the
    // two-pass path; a long one streams), then a merge.
    for (i, &weight) in w.iter().enumerate().take(40) {
        assert_eq!(
            fixed.push(i, weight, &mut a),
            dynamic.push(i, weight, &mut b)
        );
    }
    assert_eq!(
        fixed.extend(&samples[40..400], &w[40..400], &mut a),
        dynamic.extend(&samples[40..400], &w[40..400], &mut b)
    );
    let mut fixed_part = MultiReservoir::<usize, K>::new();
    let mut dynamic_part = DynMultiReservoir::new(K);
    fixed_part.extend(&samples[400..430], &w[400..430], &mut a);
    dynamic_part.extend(&samples[400..430], &w[400..430], &mut b);
    fixed_part.extend(&samples[430..], &w[430..], &mut a);
    dynamic_part.extend(&samples[430..], &w[430..], &mut b);
    fixed.merge(fixed_part, &mut a);
    dynamic.merge(dynamic_part, &mut b);

    let name = format!("K = {K}, seed {seed}");
    assert_eq!(dynamic.draws(), K);
    assert_eq!(
        fixed.samples().collect::<Vec<_>>(),
        dynamic.samples().collect::<Vec<_>>(),
        "{name}"
    );
    assert_eq!(fixed.weight_sum().to_bits(), dynamic.weight_sum().to_bits());
    assert_eq!(fixed.candidates(), dynamic.candidates());
    assert_eq!(fixed.invalid(), dynamic.invalid());
    for slot in 0..K {
        assert_eq!(
            fixed.sample_probability(slot).to_bits(),
            dynamic.sample_probability(slot).to_bits()
        );
    }
    assert_eq!(
        fixed.contribution_weight(2.5).to_bits(),
        dynamic.contribution_weight(2.5).to_bits()
    );
    assert_eq!(
        fixed.into_samples().map(Vec::from),
        dynamic.into_samples(),
        "{name}"
    );
}

/// At K = 1, 2, 4, 10, 16 and 70 (past the 64 of the direct and scan
/// paths), over several seeds.
#[test]
fn runtime_k_is_compile_time_k() {
    for seed in 0..20 {
        same::<1>(seed);
        same::<2>(seed);
        same::<4>(seed);
        same::<10>(seed);
        same::<16>(seed);
        same::<70>(seed);
    }
}
