//! Reuse of finished reservoirs: the selection law of each MIS weighting
//! against its formula, written out here a second time, and the
//! unbiasedness of the three unbiased weightings over domains whose
//! targets differ in support (and the constant weighting's bias, predicted
//! exactly).
//!
//! False alarms: 4 selection-law calls of [`goodness_of_fit`] (two tests
//! each, p < [`ALPHA`] = 1e-6) and 4 z-bounds at 4.5σ (two-sided
//! 6.8e-6 each): about 3e-5 for the file.

mod common;

use common::{ALPHA, goodness_of_fit, probabilities};
use rand::{Rng, RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use ris::Reservoir;
use ris::reuse::{Finished, Reuse, ReuseWeights};

/// Eight sample values, five domains. Domain 0 is this one (canonical);
/// domain 1 cannot produce 0 and 1, domain 2 cannot produce 6 and 7,
/// domain 3 is positive only where domain 0 is zero or small, so that the
/// supports differ in every way the weightings must handle; domain 4,
/// flat, brings an empty input of positive confidence below.
const TARGETS: [[f64; 8]; 5] = [
    [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 0.0],
    [0.0, 0.0, 1.0, 1.0, 2.0, 2.0, 3.0, 3.0],
    [4.0, 3.0, 2.0, 1.0, 1.0, 2.0, 0.0, 0.0],
    [0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 9.0],
    [1.0; 8],
];

fn target(domain: usize, y: &u32) -> f64 {
    TARGETS[domain][*y as usize]
}

/// The integrand in domain 0: zero where its target is.
fn integrand(y: u32) -> f64 {
    target(0, &y) * (1.0 + f64::from(y % 3))
}

/// RIS in `domain` over `m` uniform candidates, finished.
fn fresh<R: Rng>(domain: usize, m: usize, rng: &mut R) -> Finished<u32> {
    let mut r = Reservoir::new();
    for _ in 0..m {
        let y = rng.random_range(0..8u32);
        r.push(y, target(domain, &y) * 8.0, rng);
    }
    let g = r.sample().map_or(0.0, |y| target(domain, y));
    Finished::from_reservoir(r, g).unwrap()
}

/// The MIS weight of input i at y, from the formulas of `ReuseWeights`,
/// with confidences `m` and canonical 0 (the factor M_i for constant and
/// Z, whose normalisation comes with W).
fn mis(weights: ReuseWeights, m: &[u32], i: usize, y: u32) -> f64 {
    let m: Vec<f64> = m.iter().map(|&c| f64::from(c)).collect();
    let total: f64 = m.iter().sum();
    let p = |j: usize| target(j, &y);
    match weights {
        ReuseWeights::Constant | ReuseWeights::Z => m[i],
        ReuseWeights::Balance => {
            let den: f64 = (0..m.len()).map(|j| m[j] * p(j)).sum();
            m[i] * p(i) / den
        }
        ReuseWeights::Pairwise if i == 0 => {
            let rest = total - m[0];
            m[0] / total
                + (1..m.len())
                    .filter(|&n| m[0] * p(0) + rest * p(n) > 0.0)
                    .map(|n| m[n] / total * m[0] * p(0) / (m[0] * p(0) + rest * p(n)))
                    .sum::<f64>()
        }
        ReuseWeights::Pairwise => {
            let rest = total - m[0];
            let den = rest * p(i) + m[0] * p(0);
            if den > 0.0 {
                m[i] / total * rest * p(i) / den
            } else {
                0.0
            }
        }
        _ => unreachable!("a new weighting needs its formula here"),
    }
}

/// Each weighting selects input i with probability `w_i / Σw`,
/// `w_i = m_i(y_i) · p̂(y_i) · W_i` by the formulas above, and returns
/// `W = Σw / (D · p̂(y))` with D = ΣM (constant), Z (1/Z) or 1, to 1e-12.
#[test]
fn each_weighting_selects_by_its_formula() {
    let inputs = [
        Finished::new(2u32, 0.7, 4).unwrap(),
        Finished::new(0u32, 1.3, 2).unwrap(),
        Finished::new(5u32, 0.2, 8).unwrap(),
        Finished::new(7u32, 0.9, 3).unwrap(),
        Finished::new(3u32, 0.0, 5).unwrap(),
    ];
    let m: Vec<u32> = inputs.iter().map(Finished::confidence).collect();
    let trials = 20_000;
    for (seed, weights) in ReuseWeights::ALL.into_iter().enumerate() {
        let w: Vec<f64> = (0..inputs.len())
            .map(|i| match inputs[i].sample() {
                Some(&y) => {
                    mis(weights, &m, i, y) * target(0, &y) * inputs[i].contribution_weight()
                }
                None => 0.0,
            })
            .collect();
        let sum: f64 = w.iter().sum();
        let mut reuse = Reuse::new(weights);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed as u64);
        let mut counts = vec![0u64; inputs.len()];
        for _ in 0..trials {
            let c = reuse.combine(&inputs, 0, target, &mut rng).unwrap();
            let i = c.selected.unwrap();
            counts[i] += 1;
            let y = *inputs[i].sample().unwrap();
            let divisor = match weights {
                ReuseWeights::Constant => m.iter().map(|&c| f64::from(c)).sum(),
                ReuseWeights::Z => (0..5)
                    .filter(|&j| target(j, &y) > 0.0)
                    .map(|j| f64::from(m[j]))
                    .sum::<f64>(),
                _ => 1.0,
            };
            let expected = sum / (divisor * target(0, &y));
            let got = c.reservoir.contribution_weight();
            assert!(
                (got / expected - 1.0).abs() < 1e-12,
                "{weights:?}: {got} vs {expected}"
            );
            assert!((c.sample_probability / (w[i] / sum) - 1.0).abs() < 1e-12);
        }
        let p = goodness_of_fit(&counts, &probabilities(&w));
        assert!(p > ALPHA, "{weights:?}: {counts:?} against {w:?}, p = {p}");
    }
}

/// `E[f(Y) · W]` over independent runs, each four fresh RIS reservoirs
/// (M = 4, 2, 8, 3; one temporal-like input capped from 8 to 3) combined
/// into domain 0, equals `Σ_y f(y)` for the z, balance and pairwise
/// weightings, within 4.5 standard errors (false alarm 6.8e-6 per
/// bound). The constant weighting's mean instead equals the predicted
/// `Σ_y f(y) · Σ_{i: p̂_i(y) > 0} M_i / ΣM` within 4.5σ, and its bias is
/// at least 9σ, so that a 4.5σ test sees it with probability above
/// 1 − Φ(−4.5) ≈ 0.999997: the test's power against the bias it claims.
#[test]
fn unbiased_weightings_converge_to_the_integral() {
    let truth: f64 = (0..8).map(integrand).sum();
    let confidences = [4usize, 2, 8, 8];
    let runs = 60_000;
    for (seed, weights) in ReuseWeights::ALL.into_iter().enumerate() {
        let mut reuse = Reuse::new(weights);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(100 + seed as u64);
        let (mut sum, mut squares) = (0.0, 0.0);
        for _ in 0..runs {
            let mut inputs: Vec<Finished<u32>> =
                (0..4).map(|d| fresh(d, confidences[d], &mut rng)).collect();
            inputs[3] = inputs[3].capped(3);
            let c = reuse.combine(&inputs, 0, target, &mut rng).unwrap();
            let f = c
                .reservoir
                .sample()
                .map_or(0.0, |&y| integrand(y) * c.reservoir.contribution_weight());
            sum += f;
            squares += f * f;
        }
        let n = runs as f64;
        let mean = sum / n;
        let se = ((squares / n - mean * mean) / (n - 1.0)).sqrt();
        let expected = if weights.is_unbiased() {
            truth
        } else {
            let m = [4.0, 2.0, 8.0, 3.0];
            let total: f64 = m.iter().sum();
            (0..8u32)
                .map(|y| {
                    let covered: f64 = (0..4).filter(|&j| target(j, &y) > 0.0).map(|j| m[j]).sum();
                    integrand(y) * covered / total
                })
                .sum()
        };
        let z = (mean - expected) / se;
        assert!(
            z.abs() <= 4.5,
            "{weights:?}: {mean} ± {se} against {expected}, z = {z}"
        );
        if !weights.is_unbiased() {
            let bias = (truth - expected) / se;
            assert!(bias >= 9.0, "the constant weighting's bias is {bias}σ only");
        }
    }
}
