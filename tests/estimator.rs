//! RIS on the book's integral: unbiased, importance sampling at M = 1,
//! variance falling with M to its limit, and support violations reported.
//!
//! `I = ∫₀² x² sin x dx`, source `p(x) = x/2`, target `g(x) = x sin x`, so
//! `f/g = x`. Every run uses a fixed seed, so the outcome is deterministic;
//! each bound's false-alarm rate is stated beside it.

mod common;

use common::simpson;
use rand::{Rng, RngExt};
use ris::problems::book::Book;
use ris::{Candidate, Estimator, ImportanceSampling, Problem, Resampler, Ris};

/// Importance sampling's per-sample variance for p(x) = x/2: the estimator
/// is f/p = 2x sin x, so Var = E_p[(2x sin x)²] − I² = 2∫₀² x³ sin²x dx − I²
/// = 2(2 − (5/4) sin 4 − (21/16) cos 4 − 3/16) − I² ≈ 1.13447.
const IS_VARIANCE: f64 = 1.134_472_6;

/// The M → ∞ limit of RIS's per-estimate variance. As M grows, Σw/M → G =
/// ∫₀² g = sin 2 − 2 cos 2 and Y's law tends to g/G, so the estimate
/// f(Y)/g(Y)·G = G·Y has variance G²·Var_g(Y) = G·∫₀² x³ sin x dx − I²,
/// with ∫₀² x³ sin x dx = 4 cos 2 + 6 sin 2; ≈ 0.50437.
const LIMIT_VARIANCE: f64 = 0.504_367_2;

#[test]
fn stated_constants_match_quadrature() {
    let i = simpson(|x| x * x * x.sin(), 0.0, 2.0, 10_000);
    assert!((i - Book::EXACT).abs() < 1e-12);
    let is = 2.0 * simpson(|x| x.powi(3) * x.sin().powi(2), 0.0, 2.0, 10_000) - i * i;
    assert!((is - IS_VARIANCE).abs() < 1e-6, "{is}");
    let g = simpson(|x| x * x.sin(), 0.0, 2.0, 10_000);
    assert!((g - (2f64.sin() - 2.0 * 2f64.cos())).abs() < 1e-12);
    let limit = g * simpson(|x| x.powi(3) * x.sin(), 0.0, 2.0, 10_000) - i * i;
    assert!((limit - LIMIT_VARIANCE).abs() < 1e-6, "{limit}");
}

/// Property 7: the RIS estimate is unbiased for M ∈ {1, 2, 8, 32, 100} and
/// K ∈ {1, 10}, by reservoir and by CDF scan: within 4 standard errors of
/// the exact value, with standard errors below 2e-3. A 4σ bound has a
/// false-alarm rate of 6.3e-5 per run; over the 20 runs, 1.3e-3.
#[test]
fn ris_is_unbiased_for_every_m_k_and_resampler() {
    let book = Book::new();
    for m in [1, 2, 8, 32, 100] {
        for k in [1, 10] {
            for resampler in [Resampler::Reservoir, Resampler::CdfScan] {
                let ris = Ris::new(m, k).unwrap().with_resampler(resampler);
                let s = ris
                    .run(&book, 400_000, 1000 + m as u64 * 10 + k as u64)
                    .unwrap();
                let sigma = s.std_error.unwrap();
                assert!(sigma < 2e-3, "M={m} K={k} {resampler:?}: σ = {sigma}");
                assert!(
                    s.deviation(Book::EXACT).unwrap() < 4.0,
                    "M={m} K={k} {resampler:?}: {} ± {sigma}",
                    s.mean
                );
                assert_eq!(s.invalid, 0);
            }
        }
    }
}

/// Property 8: with M = 1, RIS is importance sampling: its per-estimate
/// variance, and that of `ImportanceSampling`, are within 3% of 1.13447.
/// From 10⁶ estimates the sample variance has a relative standard error of
/// √((κ − 1)/N) ≈ 1.1e-3 (κ ≈ 2.3, the estimator's kurtosis, measured on
/// 2·10⁵ estimates), so 3% is over 25 standard errors: no false alarm to
/// speak of.
#[test]
fn one_candidate_is_importance_sampling() {
    let book = Book::new();
    for (name, variance) in [
        (
            "RIS M=1",
            Ris::new(1, 1)
                .unwrap()
                .run(&book, 1_000_000, 8)
                .unwrap()
                .variance,
        ),
        (
            "IS",
            ImportanceSampling
                .run(&book, 1_000_000, 8)
                .unwrap()
                .variance,
        ),
    ] {
        let v = variance.unwrap();
        assert!((v / IS_VARIANCE - 1.0).abs() < 0.03, "{name}: {v}");
    }
}

/// Property 9: the per-estimate variance decreases from M = 1 to M = 256
/// (on M = 1, 4, 16, 64, 256), and at M = 256 lies within 5% of the limit
/// 0.50437. With 10⁶ estimates per M, each sample variance has a relative
/// standard error of √((κ − 1)/N) ≤ 1.3e-3 (κ ≤ 2.7, measured for every M
/// on the grid); the smallest step, 64 → 256, is about 2.2% of the
/// variance, over 11 standard errors of the difference (false alarm below
/// 1e-28), and the 5% band is over 35 standard errors wide.
#[test]
fn variance_falls_with_m_toward_its_limit() {
    let book = Book::new();
    let mut previous = f64::INFINITY;
    for m in [1, 4, 16, 64, 256] {
        let v = Ris::new(m, 1)
            .unwrap()
            .run(&book, 1_000_000, 90 + m as u64)
            .unwrap()
            .variance
            .unwrap();
        assert!(v < previous, "M = {m}: {v} ≥ {previous}");
        previous = v;
    }
    assert!(
        (previous / LIMIT_VARIANCE - 1.0).abs() < 0.05,
        "M = 256: {previous}"
    );
}

/// The book's problem with a target that is 0 on [1, 2], where f is not.
struct Truncated;

impl Problem for Truncated {
    type Sample = f64;
    fn draw<R: Rng + ?Sized>(&self, rng: &mut R) -> Candidate<f64> {
        let x = 2.0 * (1.0 - rng.random::<f64>()).sqrt();
        Candidate {
            sample: x,
            pdf: x / 2.0,
        }
    }
    fn target(&self, x: &f64) -> f64 {
        if *x < 1.0 { x * x.sin() } else { 0.0 }
    }
    fn integrand(&self, x: &f64) -> f64 {
        x * x * x.sin()
    }
}

/// Property 10: where g = 0 but f ≠ 0, RIS is biased, and the estimator
/// says so: with support checking on, the summary counts the violations,
/// and the mean converges to ∫₀¹ x² sin x dx = cos 1 + 2 sin 1 − 2 ≈ 0.2232
/// instead of I. (4σ bound on the truncated integral: false alarm 6.3e-5.)
#[test]
fn support_violations_are_reported_and_bias_the_mean() {
    let ris = Ris::new(16, 1).unwrap();
    let unchecked = ris.run(&Truncated, 20_000, 5).unwrap();
    assert_eq!(unchecked.support_violations, 0);
    let s = ris.check_support(true).run(&Truncated, 20_000, 5).unwrap();
    // A candidate lands in [1, 2] with probability 3/4 under p(x) = x/2.
    assert!(s.support_violations > 200_000, "{}", s.support_violations);
    let truncated = 1f64.cos() + 2.0 * 1f64.sin() - 2.0;
    let sigma = s.std_error.unwrap();
    assert!(
        (s.mean - truncated).abs() < 4.0 * sigma,
        "{} vs {truncated}",
        s.mean
    );
    assert!(
        Book::EXACT - s.mean > 100.0 * sigma,
        "the bias is plain to see"
    );
    // Checking costs time but changes no random number: the same estimates.
    assert_eq!(s.mean.to_bits(), unchecked.mean.to_bits());
}
