//! Choosing M and K: the speed–accuracy trade measured on the user's problem.
//!
//! [`tune`] runs the measurement; [`Stopwatch`] is how it reads time
//! ([`WallClock`], or a [`CostModel`] for deterministic what-if studies);
//! [`TuneReport`] is what it finds.

mod clock;
mod fit;
mod measure;
mod report;

use std::hint::black_box;
use std::time::Duration;

use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

pub use clock::{CostModel, Stopwatch, WallClock, Work};
pub use report::{Interval, TuneReport, TuneRow};

use crate::error::ParamError;
use crate::estimator::Workspace;
use crate::problem::Problem;
use fit::{fit_overheads, jackknife, miss};
use measure::{Counting, efficiency, faster, measure, per_unit, time_estimates};
use report::report;

/// What to tune over, and for how long.
#[derive(Debug, Clone, PartialEq)]
pub struct TuneOptions {
    /// The time to spend measuring, about.
    pub budget: Duration,
    /// The standard error ε the user wants for the final estimate.
    pub target_error: f64,
    /// The grid of M.
    pub candidates: Vec<usize>,
    /// The grid of K.
    pub draws: Vec<usize>,
    /// The largest relative standard error accepted for a variance.
    pub variance_precision: f64,
    /// The seed of every measurement.
    pub seed: u64,
}

impl Default for TuneOptions {
    /// M ∈ {1, 2, 4, …, 1024}, K ∈ {1, 2, 4, 8}, 10 s, ε = 1e-3, variances
    /// to 5%.
    fn default() -> Self {
        TuneOptions {
            budget: Duration::from_secs(10),
            target_error: 1e-3,
            candidates: (0..=10).map(|k| 1 << k).collect(),
            draws: vec![1, 2, 4, 8],
            variance_precision: 0.05,
            seed: 1,
        }
    }
}

/// The relative miss of the model beyond which a grid point is timed
/// again.
const RETIME: f64 = 0.25;

/// The M of the differential timing of T_X.
const WIDE: usize = 256;

/// Measures T_X, T_Y and the efficiency 1/(σ²·t) of RIS over a grid of M
/// and K, and recommends the most efficient (M, K).
///
/// # Algorithm
///
/// The cost model of resampled importance sampling (Talbot et al. 2005):
/// an estimate costs `t ≈ M·T_X + K·T_Y`, where T_X samples, weighs and
/// streams a candidate and T_Y evaluates the integrand on a selected
/// sample; its variance `σ²(M, K)` falls with M and K. The best (M, K)
/// maximises the efficiency `1/(σ² t)`; N = σ²/ε² estimates then reach
/// standard error ε.
///
/// T_Y is timed on batches of integrand calls alone, and T_X as the
/// difference of the time per estimate at M = 256 and at M = 1, per
/// candidate. The estimator adds costs of its own, which the model
/// carries as `t = c + M·T_X + K·(T_Y + T_S) + K·(H_M − 1)·T_A +
/// M·[K > 1]·T_M`: an overhead c per estimate, T_S per draw (its
/// contribution weight), T_A per acceptance of a reservoir slot beyond its
/// first (each of K slots accepts about `H_M = 1 + 1/2 + … + 1/M ≈ ln M`
/// times over M candidates), and T_M per candidate when K > 1 slots share
/// them. c, T_S, T_A and T_M are fitted to the grid's measured times by
/// non-negative least squares on the relative error; the report's model
/// error is the largest relative miss over the grid.
///
/// Each grid point runs estimates in rounds until its sample variance has
/// relative standard error `√((κ̂ − 1)/n)` below `variance_precision` (κ̂
/// the sample kurtosis) or its share of the budget is spent. Along M, a K
/// stops once the efficiency has fallen below half its best for two grid
/// steps. Every time (each grid point's t and the calibrations) is timed
/// in repeats long enough to amortise the clock, seven times, taking the
/// median; and more than once, taking the fastest, because load only
/// slows: each grid point during the grid and again after it, the
/// calibrations before, between and after, and a grid point that the
/// fitted model still misses by more than 25% up to twice more (then the
/// model is refitted). A burst of load on a shared machine slows one pass
/// but rarely all. All intervals are 95%: normal for means, and for the
/// efficiency the ratio of the ends.
///
/// # Performance
///
/// About `budget` seconds, on the calling thread.
///
/// # Example
///
/// ```
/// use ris::problems::book::Book;
/// use ris::tune::{tune, CostModel, TuneOptions};
///
/// // A cheap candidate and a costly integrand: RIS pays.
/// let mut clock = CostModel { candidate: 1e-8, integrand: 1e-6 };
/// let options = TuneOptions { budget: std::time::Duration::from_millis(200), ..TuneOptions::default() };
/// let report = tune(&Book::new(), &options, &mut clock, |_, _| {})?;
/// assert!(report.best_row().candidates >= 4);
/// assert!(report.efficiency_vs_is.value > 1.0);
/// # Ok::<(), ris::ParamError>(())
/// ```
///
/// # Errors
///
/// [`ParamError::ZeroCandidates`] or [`ParamError::ZeroDraws`] for an
/// empty grid or a 0 in it.
///
/// # Panics
///
/// Never, unless the problem does.
pub fn tune<P, S>(
    problem: &P,
    options: &TuneOptions,
    stopwatch: &mut S,
    mut progress: impl FnMut(usize, usize),
) -> Result<TuneReport, ParamError>
where
    P: Problem,
    S: Stopwatch,
{
    if options.candidates.is_empty() || options.candidates.contains(&0) {
        return Err(ParamError::ZeroCandidates);
    }
    if options.draws.is_empty() || options.draws.contains(&0) {
        return Err(ParamError::ZeroDraws);
    }
    let counting = Counting::new(problem);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(options.seed);
    let floor = (options.budget.as_secs_f64() / 1000.0).clamp(1e-4, 5e-3);
    let cells = options.candidates.len() * options.draws.len();
    let per_cell = options.budget.as_secs_f64() * 0.8 / cells as f64;
    // One throwaway cell first: the first measurement of a process runs
    // slow (page faults, frequency ramp), and it would be a calibration's.
    black_box(measure(
        &counting,
        (1, 1),
        (per_cell / 4.0, floor),
        options.variance_precision,
        stopwatch,
        &mut rng,
    ));
    let samples: Vec<P::Sample> = (0..256).map(|_| problem.draw(&mut rng).sample).collect();
    let mut workspace = Workspace::new();
    // The calibrations: t(1, 1), t(WIDE, 1) and a batch of integrand calls.
    let mut calibrate = |stopwatch: &mut S, rng: &mut Xoshiro256PlusPlus| {
        let single = time_estimates(&counting, (1, 1), &mut workspace, floor, stopwatch, rng);
        let wide = time_estimates(&counting, (WIDE, 1), &mut workspace, floor, stopwatch, rng);
        let integrand = per_unit(stopwatch, floor, |n| {
            counting.reset();
            for i in 0..n {
                black_box(counting.integrand(&samples[i as usize % samples.len()]));
            }
            counting.work(0)
        });
        [single, wide, integrand]
    };
    let first = calibrate(stopwatch, &mut rng);
    let mut rows = grid(
        &counting,
        options,
        (per_cell, floor),
        stopwatch,
        &mut rng,
        &mut progress,
    );
    // Every time again, after the grid (the calibrations twice more): a
    // burst of load on a shared machine slows one pass, rarely all, so
    // each time is the fastest of its passes.
    let second = calibrate(stopwatch, &mut rng);
    let mut workspace = Workspace::new();
    let mut retime = |row: &mut TuneRow, stopwatch: &mut S, rng: &mut Xoshiro256PlusPlus| {
        let again = time_estimates(
            &counting,
            (row.candidates, row.draws),
            &mut workspace,
            floor,
            stopwatch,
            rng,
        );
        row.seconds = faster(row.seconds, again);
        row.efficiency = efficiency(&row.variance, &row.seconds);
    };
    for row in &mut rows {
        retime(row, stopwatch, &mut rng);
    }
    let third = calibrate(stopwatch, &mut rng);
    let [single, wide, integrand_seconds] =
        [0, 1, 2].map(|i| faster(faster(first[i], second[i]), third[i]));
    // T_X differentially: the time per estimate at M = WIDE less that at
    // M = 1, per extra candidate, is what a candidate costs inside an
    // estimate (draw, weigh, stream).
    let span = (WIDE - 1) as f64;
    let candidate_seconds = Interval {
        value: (wide.value - single.value) / span,
        low: (wide.low - single.high) / span,
        high: (wide.high - single.low) / span,
    };
    let mut costs = fit_overheads(&rows, candidate_seconds.value, integrand_seconds.value);
    // A point the model misses by more than RETIME may have been slowed in
    // both passes: it is timed again, up to twice, keeping the fastest
    // time, and the model refitted. A faster timing of the same work is
    // never less trustworthy, since load only slows.
    for _ in 0..2 {
        let missed: Vec<usize> = (0..rows.len())
            .filter(|&i| miss(&rows[i], &costs) > RETIME)
            .collect();
        if missed.is_empty() {
            break;
        }
        for i in missed {
            retime(&mut rows[i], stopwatch, &mut rng);
        }
        costs = fit_overheads(&rows, candidate_seconds.value, integrand_seconds.value);
    }
    progress(cells, cells);
    let (fitted, model_seconds) = jackknife(&rows, &costs);
    for (row, seconds) in rows.iter_mut().zip(model_seconds) {
        row.model_seconds = seconds;
    }
    let model_error = rows.iter().map(|r| miss(r, &costs)).fold(0.0, f64::max);
    Ok(report(
        rows,
        options.target_error,
        [candidate_seconds, integrand_seconds],
        fitted,
        model_error,
    ))
}

/// Measures the grid, K by K and M by M in `options`' order, each point
/// with `budget` seconds for its variance; along M, a K stops once the
/// efficiency has fallen below half its best for two grid steps.
/// `progress(done, cells)` hears of each point as it starts, the skipped
/// ones counted as done.
fn grid<P: Problem, S: Stopwatch>(
    counting: &Counting<'_, P>,
    options: &TuneOptions,
    (per_cell, floor): (f64, f64),
    stopwatch: &mut S,
    rng: &mut Xoshiro256PlusPlus,
    progress: &mut impl FnMut(usize, usize),
) -> Vec<TuneRow> {
    let cells = options.candidates.len() * options.draws.len();
    let mut rows = Vec::new();
    let mut done = 0;
    for &k in &options.draws {
        let mut best_here = 0.0f64;
        let mut below = 0;
        for &m in &options.candidates {
            done += 1;
            progress(done, cells);
            let row = measure(
                counting,
                (m, k),
                (per_cell, floor),
                options.variance_precision,
                stopwatch,
                rng,
            );
            let efficiency = row.efficiency.value;
            rows.push(row);
            if efficiency >= best_here {
                best_here = efficiency;
                below = 0;
            } else if efficiency < 0.5 * best_here {
                below += 1;
                if below >= 2 {
                    done += options.candidates.iter().filter(|&&x| x > m).count();
                    break;
                }
            }
        }
    }
    rows
}

#[cfg(test)]
mod tests {
    use super::fit::{Costs, fit_overheads, model};
    use super::*;
    use crate::problems::book::Book;

    fn quick() -> TuneOptions {
        TuneOptions {
            budget: Duration::from_millis(300),
            ..TuneOptions::default()
        }
    }

    #[test]
    fn rejects_empty_and_zero_grids() {
        let mut clock = CostModel {
            candidate: 1e-8,
            integrand: 1e-8,
        };
        for (candidates, draws, error) in [
            (vec![], vec![1], ParamError::ZeroCandidates),
            (vec![0, 1], vec![1], ParamError::ZeroCandidates),
            (vec![1], vec![], ParamError::ZeroDraws),
            (vec![1], vec![0], ParamError::ZeroDraws),
        ] {
            let options = TuneOptions {
                candidates,
                draws,
                ..quick()
            };
            assert_eq!(
                tune(&Book::new(), &options, &mut clock, |_, _| {}),
                Err(error)
            );
        }
    }

    #[test]
    fn cost_model_timings_are_exact() {
        let mut clock = CostModel {
            candidate: 2e-8,
            integrand: 3e-7,
        };
        let report = tune(&Book::new(), &quick(), &mut clock, |_, _| {}).unwrap();
        assert!((report.candidate_seconds.value - 2e-8).abs() < 1e-20);
        assert!((report.integrand_seconds.value - 3e-7).abs() < 1e-19);
        for row in &report.rows {
            let t = row.candidates as f64 * 2e-8 + row.draws as f64 * 3e-7;
            assert!((row.seconds.value - t).abs() < 1e-12 * t, "{row:?}");
            assert!((row.model_seconds.value - t).abs() < 1e-12 * t);
        }
        assert!(report.model_error < 1e-9);
        let best = report.best_row();
        assert_eq!(
            report.estimates_needed,
            (best.variance.value / 1e-6).ceil() as u64
        );
    }

    fn row(m: usize, k: usize, seconds: f64) -> TuneRow {
        let point = Interval::normal(seconds, 0.0);
        TuneRow {
            candidates: m,
            draws: k,
            variance: point,
            seconds: point,
            efficiency: point,
            model_seconds: point,
            estimates: 1,
        }
    }

    #[test]
    fn the_fit_recovers_planted_costs() {
        let grid = || {
            [1, 2, 4, 8, 16, 64, 256]
                .into_iter()
                .flat_map(|m| [1, 2, 4, 8].map(|k| (m, k)))
        };
        for planted in [[3e-8, 5e-9, 2e-8, 4e-9], [0.0, 5e-9, 2e-8, 0.0], [0.0; 4]] {
            let truth = Costs {
                candidate: 1.5e-8,
                integrand: 1e-8,
                fitted: planted,
            };
            let rows: Vec<TuneRow> = grid()
                .map(|(m, k)| row(m, k, model(m, k, &truth)))
                .collect();
            let fitted = fit_overheads(&rows, truth.candidate, truth.integrand).fitted;
            for (f, p) in fitted.iter().zip(planted) {
                assert!((f - p).abs() <= 1e-6 * 3e-8, "{fitted:?} vs {planted:?}");
            }
        }
        // Times below what T_X and T_Y alone explain: no cost goes
        // negative.
        let rows: Vec<TuneRow> = grid().map(|(m, k)| row(m, k, 0.5e-8 * m as f64)).collect();
        let fitted = fit_overheads(&rows, 1.5e-8, 1e-8).fitted;
        assert!(fitted.iter().all(|&c| c >= 0.0), "{fitted:?}");
    }

    #[test]
    fn progress_reaches_the_end() {
        let mut clock = CostModel {
            candidate: 1e-8,
            integrand: 1e-8,
        };
        let mut last = (0, 0);
        tune(&Book::new(), &quick(), &mut clock, |done, of| {
            last = (done, of)
        })
        .unwrap();
        assert_eq!(last, (44, 44));
    }

    #[test]
    fn wall_clock_runs() {
        let options = TuneOptions {
            budget: Duration::from_millis(100),
            candidates: vec![1, 4],
            draws: vec![1],
            ..TuneOptions::default()
        };
        let report = tune(&Book::new(), &options, &mut WallClock::default(), |_, _| {}).unwrap();
        assert_eq!(report.rows.len(), 2);
        assert!(report.candidate_seconds.value > 0.0 && report.integrand_seconds.value > 0.0);
    }
}
