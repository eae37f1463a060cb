//! The tuner's recommendations on the book's problem, with a cost-model
//! clock so that they depend on the random numbers only, never on this
//! machine's load (speed itself is measured by `ris tune` and the benches,
//! not by tests).

use std::time::Duration;

use rand::{Rng, RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use ris::problems::book::Book;
use ris::tune::{
    CostModel, Stopwatch, Tolerance, TuneError, TuneOptions, TuneReport, VARIANCE_SHARE, Work, tune,
};
use ris::{Candidate, Problem};

fn run(problem: &impl Problem, candidate: f64, integrand: f64, seed: u64) -> TuneReport {
    let options = TuneOptions {
        budget: Duration::from_secs(1),
        seed,
        ..TuneOptions::default()
    };
    tune(
        problem,
        &options,
        &mut CostModel {
            candidate,
            integrand,
        },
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

/// The tuner with a cost-model clock and the given options.
fn run_options(candidate: f64, integrand: f64, options: &TuneOptions) -> TuneReport {
    tune(
        &Book::new(),
        options,
        &mut CostModel {
            candidate,
            integrand,
        },
        |_, _| {},
    )
    .unwrap()
}

/// Every figure carries its interval: it contains the value and has
/// positive width.
///
/// And every row's variance meets the tuner's stopping rule: a grid point
/// runs rounds of estimates until the variance's relative standard error
/// `√((κ̂ − 1)/n)` is below `variance_precision` (so the 95% half-width,
/// 1.96 times it, is at most `1.96 · precision`), or until its share of the
/// budget is spent. The share is `VARIANCE_SHARE · budget / cells`
/// (`per_cell` in src/tune/mod.rs), no round starts that would pass it,
/// and under the cost model a row's variance rounds cost exactly
/// `n · (M·T_X + K·T_Y)`, so the test tells the two stops apart without
/// trusting the tuner: a row whose half-width is above the bound must have
/// spent its share to within one estimate. No row is exempt for its number of
/// estimates: n is no substitute for the precision, which depends on the
/// kurtosis too. At 5% (the default) every row of this seed stops on
/// precision; at 2% with the same 1 s budget the costly rows run out of
/// budget (M = 256 to 1024 at K = 8 end above the bound), so both stops
/// are exercised, and the cheap rows need several thousand estimates, so
/// a tuner that stopped at some n instead of at the precision fails.
#[test]
fn figures_have_intervals() {
    let (candidate, integrand) = (2e-8, 2e-7);
    for precision in [0.05, 0.02] {
        let options = TuneOptions {
            budget: Duration::from_secs(1),
            seed: 5,
            variance_precision: precision,
            ..TuneOptions::default()
        };
        let report = run_options(candidate, integrand, &options);
        let cells = options.candidates.len() * options.draws.len();
        let share = VARIANCE_SHARE * options.budget.as_secs_f64() / cells as f64;
        let contains =
            |i: &ris::tune::Interval| i.low <= i.value && i.value <= i.high && i.low < i.high;
        assert!(
            contains(&report.candidate_seconds)
                || report.candidate_seconds.low == report.candidate_seconds.high
        );
        let mut on_budget = 0;
        for row in &report.rows {
            assert!(
                contains(&row.variance) && contains(&row.efficiency),
                "{row:?}"
            );
            assert!(row.seconds.low <= row.seconds.value && row.seconds.value <= row.seconds.high);
            let half = (row.variance.high - row.variance.value) / row.variance.value;
            let t = row.candidates as f64 * candidate + row.draws as f64 * integrand;
            let spent = row.estimates as f64 * t;
            let budget_spent = spent >= (share - t) * (1.0 - 1e-9);
            on_budget += usize::from(budget_spent);
            assert!(
                half <= 1.96 * precision * (1.0 + 1e-12) || budget_spent,
                "precision {precision}: half-width {half:.4} > {:.4} after {spent:.3e} s of a \
                 {share:.3e} s share: {row:?}",
                1.96 * precision
            );
        }
        if precision == 0.02 {
            assert!(on_budget > 0, "the budget stop is exercised");
        }
        let e = &report.efficiency_vs_is;
        assert!(e.low <= e.value && e.value <= e.high);
        assert!(report.estimates_needed >= 1 && report.predicted_seconds.value > 0.0);
        for i in [
            &report.estimates_needed_interval,
            &report.predicted_seconds,
            &report.overhead_seconds,
            &report.slot_seconds,
            &report.acceptance_seconds,
            &report.multi_seconds,
        ] {
            assert!(i.low <= i.value && i.value <= i.high, "{i:?}");
        }
        for row in &report.rows {
            let m = &row.model_seconds;
            assert!(m.low <= m.value && m.value <= m.high, "{row:?}");
        }
    }
}

/// A clock with a real one's troubles, seeded: it charges T_X per
/// candidate, T_Y per integrand and an overhead c per estimate that the
/// tuner must find, times a uniform jitter of ±5% per timed section; and
/// once in 100 sections a burst of load starts that slows the next 6
/// sections threefold (about 6% of sections), as other work on a shared
/// machine does.
struct Bursty {
    candidate: f64,
    integrand: f64,
    estimate: f64,
    rng: Xoshiro256PlusPlus,
    burst_left: u32,
    bursts: u32,
    sections: u32,
}

impl Stopwatch for Bursty {
    fn start(&mut self) {}

    fn seconds(&mut self, work: Work) -> f64 {
        self.sections += 1;
        let base = work.candidates as f64 * self.candidate
            + work.integrands as f64 * self.integrand
            + work.estimates as f64 * self.estimate;
        if self.burst_left == 0 && self.rng.random::<f64>() < 1.0 / 100.0 {
            self.burst_left = 6;
            self.bursts += 1;
        }
        let slow = if self.burst_left > 0 {
            self.burst_left -= 1;
            3.0
        } else {
            1.0
        };
        base * slow * (1.0 + 0.05 * (2.0 * self.rng.random::<f64>() - 1.0))
    }
}

/// The model's predicted t is within 25% of the measured t over the grid,
/// on a clock whose costs include a per-estimate overhead (c = 40 ns beside
/// T_X = 15 ns and T_Y = 10 ns, so that the book's `M·T_X + K·T_Y` alone
/// misses t(1, 1) by 62%) and whose sections suffer jitter and bursts of
/// load. A burst triples six sections in a row, which in a block of
/// interleaved timings is six different items, so each item's median over
/// blocks keeps clear of it. Measured over clock seeds 1 to 30: the largest
/// model error was 5.5%; with the mean over blocks in place of the median,
/// 6 of 30 seeds broke the bound (errors up to 66%). The fitted c comes
/// out within 15% of the truth, and T_X and T_Y too.
#[test]
fn model_predicts_the_measured_time() {
    let mut clock = Bursty {
        candidate: 15e-9,
        integrand: 10e-9,
        estimate: 40e-9,
        rng: Xoshiro256PlusPlus::seed_from_u64(11),
        burst_left: 0,
        bursts: 0,
        sections: 0,
    };
    let options = TuneOptions {
        budget: Duration::from_secs(1),
        seed: 6,
        ..TuneOptions::default()
    };
    let report = tune(&Book::new(), &options, &mut clock, |_, _| {}).unwrap();
    assert!(
        clock.bursts >= 3 && clock.sections > 500,
        "the bursts are exercised: {} in {} sections",
        clock.bursts,
        clock.sections
    );
    assert!(report.model_error <= 0.25, "{}", report.model_error);
    for row in &report.rows {
        let error = (row.model_seconds.value - row.seconds.value).abs() / row.seconds.value;
        assert!(error <= 0.25, "{row:?}");
    }
    assert!(
        (report.overhead_seconds.value - 40e-9).abs() <= 0.15 * 40e-9,
        "c = {:?}",
        report.overhead_seconds
    );
    assert!((report.candidate_seconds.value - 15e-9).abs() <= 0.15 * 15e-9);
    assert!((report.integrand_seconds.value - 10e-9).abs() <= 0.15 * 10e-9);
}

/// A cost-model clock that also sums every second it reads out: the
/// tuner's total time as its stopwatch sees it.
struct Metered {
    clock: CostModel,
    total: f64,
}

impl Stopwatch for Metered {
    fn start(&mut self) {}

    fn seconds(&mut self, work: Work) -> f64 {
        let seconds = self.clock.seconds(work);
        self.total += seconds;
        seconds
    }
}

/// `budget` is a hard limit: the time the stopwatch reads over the whole
/// run stays within it, for budgets from 20 ms to 2 s and integrands from
/// as cheap as a candidate to 1 ms a call (where the K = 8 points cannot
/// be paid for and are left out), on the default grid of 44 points.
#[test]
fn the_budget_is_held() {
    for budget in [0.02, 0.3, 2.0] {
        for integrand in [2e-8, 2e-6, 1e-3] {
            let mut clock = Metered {
                clock: CostModel {
                    candidate: 2e-8,
                    integrand,
                },
                total: 0.0,
            };
            let options = TuneOptions {
                budget: Duration::from_secs_f64(budget),
                ..TuneOptions::default()
            };
            match tune(&Book::new(), &options, &mut clock, |_, _| {}) {
                Ok(report) => assert!(report.blocks >= 6, "{budget} s, {integrand} s"),
                Err(TuneError::Budget { needed, .. }) => {
                    assert!(needed > budget, "{budget} s, {integrand} s: needs {needed}")
                }
                Err(e) => panic!("{e}"),
            }
            assert!(
                clock.total <= budget,
                "{budget} s budget, T_Y = {integrand} s: the clock read {} s",
                clock.total
            );
        }
    }
}

/// A budget that cannot pay for the first grid point is an error that
/// says how much would, and the run stops at once (it read one estimate).
#[test]
fn a_budget_too_small_is_an_error() {
    let mut clock = Metered {
        clock: CostModel {
            candidate: 1e-3,
            integrand: 1e-3,
        },
        total: 0.0,
    };
    let options = TuneOptions {
        budget: Duration::from_millis(10),
        ..TuneOptions::default()
    };
    match tune(&Book::new(), &options, &mut clock, |_, _| {}) {
        Err(TuneError::Budget { budget, needed }) => {
            assert_eq!(budget, 0.01);
            assert!(needed > 1.0, "{needed}");
        }
        other => panic!("{other:?}"),
    }
    assert!(clock.total <= 2e-3 * 1.0001, "{}", clock.total);
}

/// A tolerance that cannot be met is an error, not a saturated N: ε =
/// 1e-300 needs σ²/ε² ≈ 10⁶⁰⁰ estimates; a tolerance that is not a
/// positive finite number is refused before anything runs.
#[test]
fn tolerances_that_cannot_be_met_are_errors() {
    let options = TuneOptions {
        budget: Duration::from_millis(100),
        tolerance: Tolerance::Absolute(1e-300),
        ..TuneOptions::default()
    };
    match tune(
        &Book::new(),
        &options,
        &mut CostModel {
            candidate: 1e-8,
            integrand: 1e-8,
        },
        |_, _| {},
    ) {
        Err(TuneError::Unreachable {
            target_error,
            estimates,
        }) => {
            assert_eq!(target_error, 1e-300);
            assert!(estimates >= u64::MAX as f64, "{estimates}");
        }
        other => panic!("{other:?}"),
    }
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        for tolerance in [Tolerance::Absolute(bad), Tolerance::Relative(bad)] {
            let options = TuneOptions {
                tolerance,
                ..TuneOptions::default()
            };
            let mut clock = Metered {
                clock: CostModel {
                    candidate: 1e-8,
                    integrand: 1e-8,
                },
                total: 0.0,
            };
            let result = tune(&Book::new(), &options, &mut clock, |_, _| {});
            assert!(
                matches!(result, Err(TuneError::Tolerance(t)) if t.to_bits() == bad.to_bits()),
                "{result:?}"
            );
            assert_eq!(clock.total, 0.0, "nothing ran");
        }
    }
}

/// The book's problem with its integrand 1000 times larger: its estimates
/// are the book's times 1000 exactly.
struct Scaled;

impl Problem for Scaled {
    type Sample = f64;
    fn draw<R: Rng + ?Sized>(&self, rng: &mut R) -> Candidate<f64> {
        Book::new().draw(rng)
    }
    fn target(&self, x: &f64) -> f64 {
        Book::new().target(x)
    }
    fn integrand(&self, x: &f64) -> f64 {
        1000.0 * Book::new().integrand(x)
    }
}

/// A relative tolerance is relative to the integral's own scale: scaling
/// the integrand by 1000 scales ε by 1000 (the pooled mean, I ≈ 2.4695 for
/// the book, by 1000) and leaves N = σ²/ε² as it was (to rounding), where
/// an absolute tolerance multiplies N by 10⁶.
#[test]
fn a_relative_tolerance_follows_the_scale() {
    let clock = || CostModel {
        candidate: 2e-8,
        integrand: 2e-7,
    };
    let run = |problem: &dyn Fn(&TuneOptions) -> TuneReport, tolerance| {
        problem(&TuneOptions {
            budget: Duration::from_millis(300),
            tolerance,
            ..TuneOptions::default()
        })
    };
    let book = |o: &TuneOptions| tune(&Book::new(), o, &mut clock(), |_, _| {}).unwrap();
    let scaled = |o: &TuneOptions| tune(&Scaled, o, &mut clock(), |_, _| {}).unwrap();
    let (a, b) = (
        run(&book, Tolerance::Relative(1e-2)),
        run(&scaled, Tolerance::Relative(1e-2)),
    );
    assert!(
        (a.target_error - 1e-2 * 2.4695).abs() < 1e-2 * 0.05,
        "{}",
        a.target_error
    );
    assert!((b.target_error / a.target_error - 1000.0).abs() < 1e-9 * 1000.0);
    let (na, nb) = (a.estimates_needed as f64, b.estimates_needed as f64);
    assert!((na - nb).abs() <= 1.0 + 1e-9 * na, "{na} vs {nb}");
    let (a, b) = (
        run(&book, Tolerance::Absolute(1e-2)),
        run(&scaled, Tolerance::Absolute(1e-2)),
    );
    let ratio = b.estimates_needed as f64 / a.estimates_needed as f64;
    assert!((ratio / 1e6 - 1.0).abs() < 1e-3, "{ratio}");
}

/// A cost-model clock under load that comes and goes: the load level is
/// held for 20 ms of the clock's time, then drawn afresh, uniform in
/// [1, 2], and slows every section that starts in it. Repeats timed back
/// to back share a level; timings far apart do not, as on a shared
/// machine.
struct Loaded {
    clock: CostModel,
    rng: Xoshiro256PlusPlus,
    now: f64,
    level: f64,
    until: f64,
}

impl Loaded {
    fn new(candidate: f64, integrand: f64, seed: u64) -> Self {
        Loaded {
            clock: CostModel {
                candidate,
                integrand,
            },
            rng: Xoshiro256PlusPlus::seed_from_u64(seed),
            now: 0.0,
            level: 1.0,
            until: 0.0,
        }
    }
}

impl Stopwatch for Loaded {
    fn start(&mut self) {
        if self.now >= self.until {
            self.level = 1.0 + self.rng.random::<f64>();
            self.until = self.now + 0.02;
        }
    }

    fn seconds(&mut self, work: Work) -> f64 {
        let seconds = self.clock.seconds(work) * self.level;
        self.now += seconds;
        seconds
    }
}

/// The intervals hold the run-to-run timing noise: two runs of the same
/// tuner seed under different load (the [`Loaded`] clock, seeds 1 to 6
/// paired) never contradict each other: they recommend the same (M, K),
/// or one run puts the other's pick within the noise of its own (the
/// issue's complaint was two runs whose intervals each excluded the
/// other's pick). On the book's problem with T_Y = 10·T_X the efficiency
/// is flat near its top (M = 2 to 8 within a few percent), and variances
/// measured to 0.5% leave the times' noise to decide: taking each time
/// and ratio from one block, with no interval, made seeds 1 and 2
/// recommend (1, 1) and (4, 1), each excluding the other.
#[test]
fn runs_under_different_load_agree_within_the_noise() {
    let options = TuneOptions {
        budget: Duration::from_secs(2),
        variance_precision: 0.005,
        ..TuneOptions::default()
    };
    let run = |seed| {
        let mut clock = Loaded::new(2e-8, 2e-7, seed);
        tune(&Book::new(), &options, &mut clock, |_, _| {}).unwrap()
    };
    let picks = |r: &TuneReport| -> Vec<(usize, usize)> {
        std::iter::once(r.best)
            .chain(r.within_noise.iter().copied())
            .map(|i| (r.rows[i].candidates, r.rows[i].draws))
            .collect()
    };
    for seeds in [(1, 2), (3, 4), (5, 6)] {
        let (a, b) = (run(seeds.0), run(seeds.1));
        let best = |r: &TuneReport| (r.best_row().candidates, r.best_row().draws);
        assert!(
            picks(&a).contains(&best(&b)) || picks(&b).contains(&best(&a)),
            "load seeds {seeds:?}: {:?} within {:?}, {:?} within {:?}",
            best(&a),
            picks(&a),
            best(&b),
            picks(&b)
        );
    }
}
