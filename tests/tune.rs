//! The tuner's recommendations on the book's problem, with a cost-model
//! clock so that they depend on the random numbers only, never on this
//! machine's load (speed itself is measured by `ris tune` and the benches,
//! not by tests).

use std::time::Duration;

use rand::Rng;
use ris::problems::book::Book;
use ris::tune::{CostModel, TuneOptions, TuneReport, tune};
use ris::{Candidate, Problem};

fn run(problem: &impl Problem, draw: f64, integrand: f64, seed: u64) -> TuneReport {
    let options = TuneOptions {
        budget: Duration::from_secs(1),
        seed,
        ..TuneOptions::default()
    };
    tune(
        problem,
        &options,
        &mut CostModel { draw, integrand },
        |_, _| {},
    )
    .unwrap()
}

/// The grid index of a report's best M.
fn step(report: &TuneReport) -> i32 {
    report.best_row().candidates.trailing_zeros() as i32
}

/// The recommendation is stable across seeds on the book's problem, whose
/// integrand costs about what a candidate does: the same M within one grid
/// step. With a costly integrand the efficiency has a flat ridge in (M, K)
/// (more draws trade for fewer candidates), where two seeds may pick
/// points far apart in M but of the same efficiency: their best
/// efficiencies' intervals overlap.
#[test]
fn recommendation_is_stable_across_seeds() {
    let a = run(&Book::new(), 2e-8, 2e-8, 1);
    let b = run(&Book::new(), 2e-8, 2e-8, 2);
    assert!(
        (step(&a) - step(&b)).abs() <= 1,
        "{:?} vs {:?}",
        a.best_row(),
        b.best_row()
    );
    let a = run(&Book::new(), 2e-8, 2e-6, 1);
    let b = run(&Book::new(), 2e-8, 2e-6, 2);
    let (x, y) = (&a.best_row().efficiency, &b.best_row().efficiency);
    assert!(x.low <= y.high && y.low <= x.high, "{x:?} vs {y:?}");
}

/// The best M grows with T_Y/T_X: at T_Y = 100·T_X it is at least 4 times
/// the best M at T_Y = T_X. With σ²(M) ≈ σ²∞ + (σ²₁ − σ²∞)/M (σ²₁ = 1.134,
/// σ²∞ = 0.504) and t = M·T_X + T_Y, the efficiency peaks near
/// M* = √((σ²₁ − σ²∞)/σ²∞ · T_Y/T_X): about 1 against 11, and RIS then
/// beats importance sampling by (1.134 · 101)/(0.561 · 111) ≈ 1.8, so more
/// than 1.5 even at the bottom of its interval.
#[test]
fn best_m_grows_with_the_integrand_cost() {
    let cheap = run(&Book::new(), 1e-8, 1e-8, 3);
    let costly = run(&Book::new(), 1e-8, 1e-6, 3);
    assert!(
        costly.best_row().candidates >= 4 * cheap.best_row().candidates,
        "{:?} vs {:?}",
        costly.best_row(),
        cheap.best_row()
    );
    assert!(
        costly.efficiency_vs_is.low > 1.5,
        "{:?}",
        costly.efficiency_vs_is
    );
}

/// The book's problem with a deliberately terrible target, g ∝ 1/f: the
/// resampling then prefers exactly the candidates where f is smallest.
struct Terrible;

impl Problem for Terrible {
    type Sample = f64;
    fn draw<R: Rng + ?Sized>(&self, rng: &mut R) -> Candidate<f64> {
        Book::new().draw(rng)
    }
    fn target(&self, x: &f64) -> f64 {
        1.0 / Book::new().integrand(x)
    }
    fn integrand(&self, x: &f64) -> f64 {
        Book::new().integrand(x)
    }
}

/// With g ∝ 1/f, RIS only hurts, and the tuner recommends M = 1 (plain
/// importance sampling) even when the integrand is costly.
#[test]
fn terrible_target_gets_m_equal_one() {
    for integrand in [1e-8, 1e-6] {
        let report = run(&Terrible, 1e-8, integrand, 4);
        assert_eq!(report.best_row().candidates, 1, "{:?}", report.best_row());
    }
}

/// Every figure carries its interval: it contains the value and has
/// positive width, and variances measured to the 5% precision have a
/// half-width of at most 1.96 · 5%.
#[test]
fn figures_have_intervals() {
    let report = run(&Book::new(), 2e-8, 2e-7, 5);
    let contains =
        |i: &ris::tune::Interval| i.low <= i.value && i.value <= i.high && i.low < i.high;
    assert!(contains(&report.draw_seconds) || report.draw_seconds.low == report.draw_seconds.high);
    for row in &report.rows {
        assert!(
            contains(&row.variance) && contains(&row.efficiency),
            "{row:?}"
        );
        assert!(row.seconds.low <= row.seconds.value && row.seconds.value <= row.seconds.high);
        let half = (row.variance.high - row.variance.value) / row.variance.value;
        assert!(
            half <= 1.96 * 0.05 + 1e-12 || row.estimates > 1000,
            "{row:?}"
        );
    }
    let e = &report.efficiency_vs_is;
    assert!(e.low <= e.value && e.value <= e.high);
    assert!(report.estimates_needed >= 1 && report.predicted_seconds > 0.0);
}
