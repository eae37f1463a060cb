//! One engine behind the three reservoirs: `DynMultiReservoir` (K at run
//! time) is `MultiReservoir` (K at compile time), and `Reservoir` is
//! `MultiReservoir<T, 1>`. For the same K, seed and calls, the same
//! samples, weight sums, counts, probabilities and W, bit for bit, by
//! `push`, `extend` (both its paths) and `merge`. So every law test of
//! `MultiReservoir` (`tests/multi_law.rs`) holds for the runtime K, and
//! every law test of `Reservoir` (`tests/equivalence.rs`) for K = 1.

use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use ris::{DynMultiReservoir, MultiReservoir, Reservoir};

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

/// `Reservoir`, `MultiReservoir<_, 1>` and `DynMultiReservoir::new(1)`
/// draw the same numbers for the same stream: pushes (zeros, a NaN, a
/// heavy late weight), a short extend into an empty part (the two-pass
/// path), a long one (the streaming path, whole blocks skipped), merges
/// (one into a non-empty side, one of an empty side) and `f32` weights,
/// over 50 seeds. They are one engine, so they agree bit for bit, and the
/// random stream is left at the same place.
#[test]
fn reservoir_is_the_one_draw_case() {
    let w = weights(900);
    let samples: Vec<usize> = (0..w.len()).collect();
    for seed in 0..50 {
        let mut a = Xoshiro256PlusPlus::seed_from_u64(seed);
        let (mut b, mut c) = (a.clone(), a.clone());
        let mut single = Reservoir::new();
        let mut fixed = MultiReservoir::<usize, 1>::new();
        let mut dynamic = DynMultiReservoir::new(1);
        for (i, &weight) in w.iter().enumerate().take(60) {
            let taken = single.push(i, weight, &mut a);
            assert_eq!(
                taken,
                fixed.push(i, weight, &mut b),
                "seed {seed}, push {i}"
            );
            assert_eq!(
                taken,
                dynamic.push(i, weight, &mut c),
                "seed {seed}, push {i}"
            );
        }
        let mut parts = (Reservoir::new(), MultiReservoir::<usize, 1>::new());
        let mut dynamic_part = DynMultiReservoir::new(1);
        assert_eq!(
            parts.0.extend(&samples[60..100], &w[60..100], &mut a),
            parts.1.extend(&samples[60..100], &w[60..100], &mut b)
        );
        dynamic_part.extend(&samples[60..100], &w[60..100], &mut c);
        let rest: Vec<f32> = w[100..].iter().map(|&x| x as f32).collect();
        assert_eq!(
            parts.0.extend(&samples[100..], &rest, &mut a),
            parts.1.extend(&samples[100..], &rest, &mut b)
        );
        dynamic_part.extend(&samples[100..], &rest, &mut c);
        single.merge(parts.0, &mut a);
        fixed.merge(parts.1, &mut b);
        dynamic.merge(dynamic_part, &mut c);
        single.merge(Reservoir::new(), &mut a);
        fixed.merge(MultiReservoir::new(), &mut b);
        dynamic.merge(DynMultiReservoir::new(1), &mut c);
        for i in 0..20 {
            let taken = single.push(i, 3.0f32, &mut a);
            assert_eq!(taken, fixed.push(i, 3.0f32, &mut b), "seed {seed}");
            assert_eq!(taken, dynamic.push(i, 3.0f32, &mut c), "seed {seed}");
        }

        let name = format!("seed {seed}");
        let sample = single.sample().copied();
        assert!(sample.is_some(), "{name}");
        assert_eq!(fixed.samples().next().copied(), sample, "{name}");
        assert_eq!(dynamic.samples().next().copied(), sample, "{name}");
        let sum = single.weight_sum().to_bits();
        assert_eq!(fixed.weight_sum().to_bits(), sum, "{name}");
        assert_eq!(dynamic.weight_sum().to_bits(), sum, "{name}");
        let counts = (single.candidates(), single.invalid());
        assert_eq!((fixed.candidates(), fixed.invalid()), counts, "{name}");
        assert_eq!((dynamic.candidates(), dynamic.invalid()), counts, "{name}");
        let p = single.sample_probability().to_bits();
        assert_eq!(fixed.sample_probability(0).to_bits(), p, "{name}");
        assert_eq!(dynamic.sample_probability(0).to_bits(), p, "{name}");
        let cw = single.contribution_weight(2.5).to_bits();
        assert_eq!(fixed.contribution_weight(2.5).to_bits(), cw, "{name}");
        assert_eq!(dynamic.contribution_weight(2.5).to_bits(), cw, "{name}");
        let next = a.clone().next_u64();
        assert_eq!(b.next_u64(), next, "{name}: the same random numbers drawn");
        assert_eq!(c.next_u64(), next, "{name}: the same random numbers drawn");
    }
}
