//! RIS on the book's integral: unbiased, importance sampling at M = 1,
//! variance falling with M to its limit, and support violations reported;
//! and a vector integrand, three integrals at once.
//!
//! `I = ∫₀² x² sin x dx`, source `p(x) = x/2`, target `g(x) = x sin x`, so
//! `f/g = x`. Every run uses a fixed seed, so the outcome is deterministic;
//! each bound's false-alarm rate is stated beside it: over the file's
//! statistical bounds (20 + 2 + 5 + 1 + 15), below 1.5e-3.

mod common;

use common::simpson;
use rand::{Rng, RngExt};
use ris::mis::{MisWeights, Sources};
use ris::problems::book::{Book, Source};
use ris::stratified::{Primaries, PrimarySample};
use ris::{
    Candidate, Estimator, ImportanceSampling, MisRis, Problem, Resampler, Ris, StratifiedRis,
    Summary, Value,
};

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

/// The vector integrand `f(x) = (x² sin x, x, sin x)` on (0, 2], with the
/// book's target `g(x) = x sin x`, positive on (0, 2] (so every component's
/// support is covered), and candidates from `sources` (the first for
/// [`Problem`], all of them for [`Sources`]). Its integrals are
/// [`THREE`]. With `component: Some(c)` it is the scalar problem of
/// component c alone, with the same candidates from the same random
/// numbers.
struct Three {
    sources: Vec<Source>,
    component: Option<usize>,
}

/// `∫₀² f = (−2 cos 2 + 4 sin 2 − 2, 2, 1 − cos 2)`.
const THREE: [f64; 3] = [Book::EXACT, 2.0, 1.416_146_836_547_142_4];

impl Three {
    fn vector(sources: &[Source]) -> Three {
        Three {
            sources: sources.to_vec(),
            component: None,
        }
    }

    fn scalar(sources: &[Source], c: usize) -> Three {
        Three {
            sources: sources.to_vec(),
            component: Some(c),
        }
    }

    fn f(x: f64) -> [f64; 3] {
        [x * x * x.sin(), x, x.sin()]
    }

    fn candidate<R: Rng + ?Sized>(&self, source: usize, rng: &mut R) -> Candidate<f64> {
        // 1 − [0, 1) is (0, 1], where every source's x is in (0, 2].
        self.sources[source].candidate(1.0 - rng.random::<f64>())
    }
}

impl<V: Value> Problem<V> for Three {
    type Sample = f64;
    fn draw<R: Rng + ?Sized>(&self, rng: &mut R) -> Candidate<f64> {
        self.candidate(0, rng)
    }
    fn target(&self, x: &f64) -> f64 {
        x * x.sin()
    }
    fn integrand(&self, x: &f64) -> V {
        let f = Three::f(*x);
        V::from_components(|i| f[self.component.unwrap_or(i)])
    }
}

impl<V: Value> PrimarySample<V> for Three {
    fn draw_at<R: Rng + ?Sized>(&self, u: f64, _: &mut R) -> Candidate<f64> {
        self.sources[0].candidate(u)
    }
}

impl<V: Value> Sources<V> for Three {
    type Sample = f64;
    fn sources(&self) -> usize {
        self.sources.len()
    }
    fn draw_from<R: Rng + ?Sized>(&self, source: usize, rng: &mut R) -> f64 {
        self.candidate(source, rng).sample
    }
    fn pdf(&self, source: usize, x: &f64) -> f64 {
        self.sources[source].pdf(*x)
    }
    fn target(&self, x: &f64) -> f64 {
        x * x.sin()
    }
    fn integrand(&self, x: &f64) -> V {
        Problem::<V>::integrand(self, x)
    }
}

#[test]
fn three_integrals_match_quadrature() {
    for (c, exact) in THREE.iter().enumerate() {
        let i = simpson(|x| Three::f(x)[c], 0.0, 2.0, 10_000);
        assert!((i - exact).abs() < 1e-12, "{c}: {i}");
    }
}

/// The runs of the vector tests: RIS by reservoir with K = 1 and 4, by CDF
/// scan, and MIS with the balance heuristic over a source that covers only
/// half the domain (`Left`, where constant weights would be biased) and
/// with constant weights over two that cover it all.
fn vector_runs() -> Vec<(&'static str, Summary<[f64; 3]>)> {
    const N: usize = 200_000;
    let linear = Three::vector(&[Source::Linear]);
    let ris = |m, k| Ris::new(m, k).unwrap();
    let mis = |sources: &[Source], weights| {
        MisRis::new(&[4, 4], 2, weights)
            .unwrap()
            .run(&Three::vector(sources), N, 31)
            .unwrap()
    };
    vec![
        ("RIS M=8 K=1", ris(8, 1).run(&linear, N, 27).unwrap()),
        ("RIS M=8 K=4", ris(8, 4).run(&linear, N, 28).unwrap()),
        (
            "RIS M=8 K=4 by CDF scan",
            ris(8, 4)
                .with_resampler(Resampler::CdfScan)
                .run(&linear, N, 29)
                .unwrap(),
        ),
        (
            "MIS balance, left + linear",
            mis(&[Source::Left, Source::Linear], MisWeights::Balance),
        ),
        (
            "MIS constant, uniform + linear",
            mis(&[Source::Uniform, Source::Linear], MisWeights::Constant),
        ),
    ]
}

/// A vector integrand's three integrals, estimated at once by `Ris` (by
/// reservoir at K = 1 and 4, by CDF scan) and by `MisRis` (balance
/// heuristic with a source that covers half the domain, and constant
/// weights), each from 2·10⁵ estimates: every component within 4.5
/// standard errors of its exact value. A 4.5σ bound has a false-alarm rate
/// of 6.8e-6; over the 5 runs × 3 components, 1.0e-4.
///
/// Power: every component's standard error is asserted below 0.15% of its
/// integral (measured: 0.04% to 0.13%), so a break that moves a component
/// by 1.5% (10σ at the bound) fails with probability above Φ(5.5), 1 − 2e-8:
/// one component scaled by 1.015, say. Dropping the balance heuristic for
/// constant weights with the `Left` source, which covers only (0, 1],
/// moves component c's expectation to `½∫₀¹ f_c + ½∫₀² f_c`, 55% to 66% of
/// its integral: hundreds of standard errors.
#[test]
fn a_vector_integrand_is_estimated_component_by_component() {
    for (name, s) in vector_runs() {
        let sigma = s.std_error.unwrap();
        for (c, &exact) in THREE.iter().enumerate() {
            assert!(
                sigma[c] < 1.5e-3 * exact,
                "{name}, component {c}: σ = {}",
                sigma[c]
            );
            let z = (s.mean[c] - exact).abs() / sigma[c];
            assert!(
                z < 4.5,
                "{name}, component {c}: {} ± {} against {exact}",
                s.mean[c],
                sigma[c]
            );
        }
        assert_eq!((s.estimates, s.invalid), (200_000, 0), "{name}");
    }
}

/// The bits of a summary's mean, variance and standard error.
fn bits(mean: f64, variance: f64, sigma: f64) -> [u64; 3] {
    [mean.to_bits(), variance.to_bits(), sigma.to_bits()]
}

/// The batch summary of a vector problem is per component: component c of
/// its mean, variance and standard error is, bit for bit, the summary of
/// the scalar problem of component c alone from the same seed, for every
/// estimator and resampler (the selections do not depend on the integrand,
/// and every step is the scalar one); its counts are the scalar run's; and
/// its deviation is the largest of the components' deviations. N = 5000 at
/// M = 8 spans three chunks of the batch runner, so the chunks' merges are
/// covered. Deterministic: no false alarm.
#[test]
fn a_vector_summary_is_the_scalar_summaries_of_its_components() {
    fn check<E>(name: &str, estimator: &E, sources: &[Source])
    where
        E: Estimator<Three, [f64; 3]> + Estimator<Three> + Sync,
        <E as Estimator<Three, [f64; 3]>>::Sample: Send,
        <E as Estimator<Three>>::Sample: Send,
    {
        let (n, seed) = (5000, 77);
        let vector: Summary<[f64; 3]> = estimator.run(&Three::vector(sources), n, seed).unwrap();
        let (variance, sigma) = (vector.variance.unwrap(), vector.std_error.unwrap());
        let mut deviations = [None; 3];
        for c in 0..3 {
            let scalar: Summary = estimator.run(&Three::scalar(sources, c), n, seed).unwrap();
            assert_eq!(
                bits(vector.mean[c], variance[c], sigma[c]),
                bits(
                    scalar.mean,
                    scalar.variance.unwrap(),
                    scalar.std_error.unwrap()
                ),
                "{name}, component {c}"
            );
            assert_eq!(
                (vector.estimates, vector.candidates, vector.draws),
                (scalar.estimates, scalar.candidates, scalar.draws)
            );
            assert_eq!(
                (vector.invalid, vector.support_violations),
                (scalar.invalid, scalar.support_violations)
            );
            deviations[c] = scalar.deviation(THREE[c]);
        }
        // None where a component's standard error is 0 (importance
        // sampling of x with p(x) = x/2 is exactly 2 at every sample).
        let largest = deviations
            .into_iter()
            .try_fold(0.0, |a: f64, d| d.map(|d| a.max(d)));
        assert_eq!(vector.deviation(THREE), largest, "{name}");
        let finite = deviations.iter().flatten();
        assert!(finite.clone().all(|&d| d < 6.0), "{name}: {deviations:?}");
    }
    let linear = [Source::Linear];
    check("IS", &ImportanceSampling, &linear);
    for k in [1, 4] {
        for resampler in [Resampler::Reservoir, Resampler::CdfScan] {
            let ris = Ris::new(8, k).unwrap().with_resampler(resampler);
            check(&format!("RIS K={k} {resampler:?}"), &ris, &linear);
            let ris = StratifiedRis::new(ris, Primaries::Strata);
            check(&format!("stratified K={k} {resampler:?}"), &ris, &linear);
        }
    }
    // Constant weights need sources that each cover (0, 2]; the balance
    // heuristic does not.
    for (weights, first) in [
        (MisWeights::Balance, Source::Left),
        (MisWeights::Constant, Source::Uniform),
    ] {
        let mis = MisRis::new(&[3, 5], 2, weights).unwrap();
        check(&format!("MIS {weights:?}"), &mis, &[first, Source::Linear]);
    }
}

/// A vector's deviation is `None` when a component's standard error is 0,
/// as a scalar's is: importance sampling of `f₁(x) = x` with `p(x) = x/2`
/// is exactly 2 at every sample. And a NaN in any component is not hidden
/// by the others.
#[test]
fn a_vector_deviation_needs_every_standard_error() {
    let linear = Three::vector(&[Source::Linear]);
    let s: Summary<[f64; 3]> = ImportanceSampling.run(&linear, 100, 1).unwrap();
    let sigma = s.std_error.unwrap();
    assert_eq!((s.mean[1], sigma[1]), (2.0, 0.0));
    assert!(sigma[0] > 0.0 && sigma[2] > 0.0);
    assert_eq!(s.deviation(THREE), None);
    let s: Summary<[f64; 3]> = Ris::new(4, 1).unwrap().run(&linear, 100, 1).unwrap();
    assert!(s.deviation([f64::NAN, 2.0, 1.0]).unwrap().is_nan());
    assert!(s.deviation([2.5, f64::NAN, 1.4]).unwrap().is_nan());
}
