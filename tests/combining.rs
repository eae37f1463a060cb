//! RIS combined with multiple importance sampling (candidates from several
//! sources) and with stratified candidates, on the book's integral.
//!
//! Every run uses 4·10⁵ estimates and a fixed seed. A 4σ bound has a
//! false-alarm rate of 6.3e-5; the variance comparisons are many standard
//! errors apart, as each comment states with the measured numbers. Sample
//! variances have a relative standard error of √((κ − 1)/N) ≈ 2e-3 for the
//! well-behaved estimators here (κ, the kurtosis, below 3).

use std::sync::Arc;

use ris::mis::MisWeights;
use ris::problems::book::{Book, MultiSource, Source};
use ris::stratified::{Primaries, VanDerCorput};
use ris::{Estimator, MisRis, Resampler, Ris, StratifiedRis, Summary};

const N: usize = 400_000;

fn mis(sources: &[Source], counts: &[usize], weights: MisWeights, seed: u64) -> Summary {
    MisRis::new(counts, 1, weights)
        .unwrap()
        .run(&MultiSource::new(sources.to_vec()), N, seed)
        .unwrap()
}

fn variance(s: &Summary) -> f64 {
    s.variance.unwrap()
}

/// Prints a measured variance, so that the README's tables can be read off
/// `cargo test --release --test combining -- --nocapture --test-threads 1`.
fn report(what: &str, s: &Summary) {
    eprintln!("{what}: mean {:.4}, variance {:.3}", s.mean, variance(s));
}

/// Both MIS weightings are unbiased with sources uniform(0, 2) and
/// p(x) = x/2, M₁ = M₂ = 4, and the balance heuristic's variance is at most
/// that of constant weights. Measured: balance 0.764, constant 0.867 (a
/// difference of 0.10, some 40 standard errors of the difference).
#[test]
fn balance_heuristic_beats_constant_weights() {
    let sources = [Source::Uniform, Source::Linear];
    let balance = mis(&sources, &[4, 4], MisWeights::Balance, 5);
    let constant = mis(&sources, &[4, 4], MisWeights::Constant, 5);
    report("uniform:4 + linear:4, balance", &balance);
    report("uniform:4 + linear:4, constant", &constant);
    for s in [&balance, &constant] {
        assert!(s.deviation(Book::EXACT).unwrap() < 4.0, "{s:?}");
    }
    assert!(
        variance(&balance) < variance(&constant),
        "{balance:?} vs {constant:?}"
    );
}

/// With a deliberately poor second source (crowded near 0, where f
/// vanishes, but covering the domain), the balance heuristic stays close
/// to the good source on its own, and constant weights do not. Measured:
/// uniform:4 alone 1.793; uniform:4 + narrow:4 with the balance heuristic
/// 1.798 (+0.3%), with constant weights 15.09 (8.4×). The bounds, 10% and 4×,
/// are far outside the noise: 2e-3 relative for the first two, and even a
/// 50% error in the heavy-tailed constant-weight variance keeps it above 4×.
#[test]
fn balance_heuristic_survives_a_poor_source() {
    let good = mis(&[Source::Uniform], &[4], MisWeights::Balance, 6);
    let sources = [Source::Uniform, Source::Narrow];
    let balance = mis(&sources, &[4, 4], MisWeights::Balance, 6);
    let constant = mis(&sources, &[4, 4], MisWeights::Constant, 6);
    report("uniform:4 alone", &good);
    report("uniform:4 + narrow:4, balance", &balance);
    report("uniform:4 + narrow:4, constant", &constant);
    for s in [&good, &balance, &constant] {
        assert!(s.deviation(Book::EXACT).unwrap() < 4.0, "{s:?}");
    }
    assert!(
        variance(&balance) < 1.1 * variance(&good),
        "{balance:?} vs {good:?}"
    );
    assert!(
        variance(&constant) > 4.0 * variance(&good),
        "{constant:?} vs {good:?}"
    );
}

/// A source that covers only part of the domain, (0, 1], is fine under the
/// balance heuristic, since with p(x) = x/2 the sources together cover g's
/// support; constant weights then lose the part of ∫ that the partial
/// source cannot reach: their mean is ½ ∫₀¹ f + ½ I = ½ (cos 1 + 2 sin 1 −
/// 2) + ½ I ≈ 1.3463 instead of I ≈ 2.4695. Measured: balance 2.4701,
/// constant 1.3472.
#[test]
fn constant_weights_need_every_source_to_cover() {
    let sources = [Source::Left, Source::Linear];
    let balance = mis(&sources, &[4, 4], MisWeights::Balance, 7);
    let constant = mis(&sources, &[4, 4], MisWeights::Constant, 7);
    report("left:4 + linear:4, balance", &balance);
    report("left:4 + linear:4, constant", &constant);
    assert!(balance.deviation(Book::EXACT).unwrap() < 4.0, "{balance:?}");
    let biased = 0.5 * (1f64.cos() + 2.0 * 1f64.sin() - 2.0) + 0.5 * Book::EXACT;
    assert!(
        constant.deviation(biased).unwrap() < 4.0,
        "{constant:?} vs {biased}"
    );
    assert!(constant.deviation(Book::EXACT).unwrap() > 100.0);
}

fn stratified(m: usize, resampler: Resampler, primaries: Primaries, seed: u64) -> Summary {
    let ris = Ris::new(m, 1).unwrap().with_resampler(resampler);
    StratifiedRis::new(ris, primaries)
        .run(&Book::new(), N, seed)
        .unwrap()
}

/// Stratified candidates keep RIS unbiased for M ∈ {2, 8, 32}, and lower
/// the per-estimate variance against independent candidates at the same M.
/// Measured variance ratios: 0.744, 0.868, 0.966 for jittered strata, and
/// 0.844, 0.887, 0.969 for a rotated van der Corput sequence. The smallest
/// gap, 3% at M = 32, is over ten standard errors of the difference.
#[test]
fn stratified_candidates_are_unbiased_and_lower_the_variance() {
    for m in [2, 8, 32] {
        let iid = Ris::new(m, 1)
            .unwrap()
            .run(&Book::new(), N, 10 + m as u64)
            .unwrap();
        report(&format!("M = {m}, independent"), &iid);
        for primaries in [
            Primaries::Strata,
            Primaries::Rotated(Arc::new(VanDerCorput)),
        ] {
            let s = stratified(m, Resampler::Reservoir, primaries.clone(), 10 + m as u64);
            report(&format!("M = {m}, {primaries:?}"), &s);
            assert!(
                s.deviation(Book::EXACT).unwrap() < 4.0,
                "M = {m} {primaries:?}: {s:?}"
            );
            assert!(
                variance(&s) < variance(&iid),
                "M = {m} {primaries:?}: {s:?} vs {iid:?}"
            );
        }
    }
}

/// The reservoir and the CDF scan still agree when the candidates are
/// stratified: their means within 4 standard errors of the difference, and
/// their variances within 1.5% (five relative standard errors of the ratio,
/// √2 · 2e-3 each). Measured at M = 8: 0.5064 against 0.5070.
#[test]
fn reservoir_and_scan_agree_on_stratified_candidates() {
    for m in [2, 8, 32] {
        let a = stratified(m, Resampler::Reservoir, Primaries::Strata, 20 + m as u64);
        let b = stratified(m, Resampler::CdfScan, Primaries::Strata, 40 + m as u64);
        let sigma = a.std_error.unwrap().hypot(b.std_error.unwrap());
        assert!(
            (a.mean - b.mean).abs() < 4.0 * sigma,
            "M = {m}: {a:?} vs {b:?}"
        );
        assert!(
            (variance(&a) / variance(&b) - 1.0).abs() < 0.015,
            "M = {m}: {a:?} vs {b:?}"
        );
    }
}
