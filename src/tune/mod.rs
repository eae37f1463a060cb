//! Choosing M and K: the speed–accuracy trade measured on the user's problem.
//!
//! [`tune`] runs the measurement; [`Stopwatch`] is how it reads time
//! ([`WallClock`], or a [`CostModel`] for deterministic what-if studies);
//! [`TuneReport`] is what it finds.

mod blocks;
mod budget;
mod clock;
mod error;
mod fit;
mod measure;
mod report;

use std::hint::black_box;
use std::time::Duration;

use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

pub use clock::{CostModel, Stopwatch, WallClock, Work};
pub use error::TuneError;
pub use report::{Interval, TuneReport, TuneRow};

use crate::error::ParamError;
use crate::estimator::Workspace;
use crate::problem::Problem;
use crate::ris::Ris;
use blocks::{MAX_BLOCKS, MIN_BLOCKS, run_blocks};
use budget::{Budget, predict};
use fit::{fit_overheads, jackknife, miss};
use measure::{Counting, MIN_ESTIMATES, Variance, efficiency, estimates, measure};
use report::{Findings, report};

/// The standard error wanted from the final estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Tolerance {
    /// ε itself.
    Absolute(f64),
    /// ε = r·|I|, with I the integral as the grid's estimates put it
    /// (their mean, pooled over the grid): for a problem whose scale is
    /// not known beforehand, such as a pixel.
    Relative(f64),
}

/// What to tune over, and for how long.
#[derive(Debug, Clone, PartialEq)]
pub struct TuneOptions {
    /// The time to spend measuring: a hard limit (see [`tune`]).
    pub budget: Duration,
    /// The standard error ε the user wants for the final estimate.
    pub tolerance: Tolerance,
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
            tolerance: Tolerance::Absolute(1e-3),
            candidates: (0..=10).map(|k| 1 << k).collect(),
            draws: vec![1, 2, 4, 8],
            variance_precision: 0.05,
            seed: 1,
        }
    }
}

impl TuneOptions {
    /// About the least budget that can measure the grid's first point, for
    /// estimates at (M, K) = (1, 1) of `seconds` each: its share
    /// `VARIANCE_SHARE · budget / points` must pay for 32 estimates, or
    /// [`tune`] returns [`TuneError::Budget`]. A caller that knows the
    /// integrand's cost can refuse a budget below it before anything runs.
    ///
    /// ```
    /// use ris::tune::TuneOptions;
    ///
    /// // 44 points, 32 estimates each, in 40% of the budget: 3520 t.
    /// let least = TuneOptions::default().least_budget(1e-3);
    /// assert!((least - 3.52).abs() < 1e-9);
    /// ```
    pub fn least_budget(&self, seconds: f64) -> f64 {
        let cells = self.candidates.len() * self.draws.len();
        MIN_ESTIMATES as f64 * seconds * cells as f64 / VARIANCE_SHARE
    }
}

/// The share of the budget for the grid's variances, split evenly among
/// its points (their warm-ups take at most a quarter more).
pub const VARIANCE_SHARE: f64 = 0.4;

/// The share of the budget kept back from the timing blocks, for the
/// misses of their predicted times: the budget is held to within it.
pub const RESERVE: f64 = 0.05;

/// How much slower than predicted a block may run with the fewest blocks
/// still fitting the budget.
const HEADROOM: f64 = 1.5;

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
/// First the variances: each grid point runs estimates in rounds until its
/// sample variance has relative standard error `√((κ̂ − 1)/n)` below
/// `variance_precision` (κ̂ the sample kurtosis), or its share
/// `VARIANCE_SHARE · budget / points` is spent, or it has 2²² estimates;
/// a point whose share cannot pay for 32 estimates is left out
/// (`unaffordable`), with the larger M of its K, and so is every point
/// after the variances have spent `1.25 · VARIANCE_SHARE` of the budget
/// (load on a shared machine can stretch a round past its prediction).
/// Along M, a K stops once
/// the efficiency has fallen below half its best for two grid steps
/// (`past_peak`).
///
/// Then the times, in blocks of interleaved repeats: each block times
/// every grid point and the calibrations once, each repeat long enough to
/// amortise the clock, so that load that comes and goes on a shared
/// machine falls on a whole block. Every time is the median over 6 to 15
/// blocks, its interval the distribution-free 95% interval of a median
/// over them; a ratio of two times (T_X's difference likewise) is taken
/// block by block, so that load common to a block cancels. The interval
/// thus holds the run-to-run noise of the timing, not only its
/// repeat-to-repeat jitter. The efficiency's interval is the ratio of the
/// ends; the best's over another's is the variances' ratio of ends times
/// the times' ratio over blocks, so two 95% intervals, at least 90%
/// together. The rows whose interval against the best reaches 1 are
/// `within_noise`; RIS [`pays`](TuneReport::pays) only if the interval
/// against importance sampling lies above 1.
///
/// # Budget
///
/// `budget` is a hard limit on the time the stopwatch reads: no round of
/// estimates and no block of timings starts that its predicted time
/// (from the timings before it, by `t(M, K) ≤ t(m', k')·max(M/m', K/k',
/// 1)`) would take past the budget, less [`RESERVE`] (5%) kept for the
/// predictions' misses. So the timed work ends within the budget, except
/// for the very first estimate, which nothing predicts; what the
/// stopwatch does not see (the fit, a few microseconds per grid point)
/// adds to it.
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
/// assert!(report.pays());
/// # Ok::<(), ris::tune::TuneError>(())
/// ```
///
/// # Errors
///
/// [`TuneError::Param`] for an empty grid or a 0 in it;
/// [`TuneError::Tolerance`] for a tolerance that is not a positive finite
/// number; [`TuneError::Budget`] when the budget cannot measure the first
/// grid point or time the grid in 6 blocks; [`TuneError::Unreachable`]
/// when ε needs more than 2⁶⁴ estimates.
///
/// # Panics
///
/// Never, unless the problem does.
pub fn tune<P, S>(
    problem: &P,
    options: &TuneOptions,
    stopwatch: &mut S,
    mut progress: impl FnMut(usize, usize),
) -> Result<TuneReport, TuneError>
where
    P: Problem,
    S: Stopwatch,
{
    if options.candidates.is_empty() || options.candidates.contains(&0) {
        return Err(ParamError::ZeroCandidates.into());
    }
    if options.draws.is_empty() || options.draws.contains(&0) {
        return Err(ParamError::ZeroDraws.into());
    }
    let (Tolerance::Absolute(tolerance) | Tolerance::Relative(tolerance)) = options.tolerance;
    if !(tolerance > 0.0 && tolerance.is_finite()) {
        return Err(TuneError::Tolerance(tolerance));
    }
    let limit = options.budget.as_secs_f64();
    let mut budget = Budget::new(stopwatch, limit);
    let counting = Counting::new(problem);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(options.seed);
    let floor = (limit / 1000.0).clamp(1e-4, 5e-3);
    let cells = options.candidates.len() * options.draws.len();
    let per_cell = VARIANCE_SHARE * limit / cells as f64;
    // One throwaway point first: the first measurement of a process runs
    // slow (page faults, frequency ramp). Its time is the first
    // prediction; its variance, if its small share paid for one, is not
    // used.
    let (_, t1) = measure(
        &counting,
        (1, 1),
        (per_cell / 4.0, None),
        options.variance_precision,
        &mut budget,
        &mut rng,
    );
    let mut known = vec![(1, 1, t1)];
    let (measured, left_out) = grid(
        &counting,
        options,
        per_cell,
        (&mut budget, &mut known),
        1.25 * VARIANCE_SHARE * limit,
        &mut rng,
        &mut progress,
    );
    if measured.is_empty() {
        return Err(TuneError::Budget {
            budget: limit,
            needed: options.least_budget(known[1].2),
        });
    }
    // The items of the timing blocks: the rows, t(1, 1) unless a row has
    // it, t(WIDE, 1), and a batch of integrand calls.
    let single = measured.iter().position(|(m, k, _)| (*m, *k) == (1, 1));
    let mut items: Vec<Option<(usize, usize)>> =
        measured.iter().map(|&(m, k, _)| Some((m, k))).collect();
    let single = single.unwrap_or_else(|| {
        items.push(Some((1, 1)));
        items.len() - 1
    });
    items.push(Some((WIDE, 1)));
    let wide = items.len() - 1;
    items.push(None);
    let integrand = items.len() - 1;
    let predicted: Vec<f64> = items
        .iter()
        .enumerate()
        .map(|(i, item)| match (measured.get(i), item) {
            (Some((_, _, v)), _) => v.seconds,
            (None, Some(point)) => predict(&known, *point).unwrap_or(0.0),
            // An integrand call costs at most an estimate at (1, 1).
            (None, None) => predict(&known, (1, 1)).unwrap_or(0.0),
        })
        .collect();
    let reserve = RESERVE * limit;
    let allowance = budget.left() - reserve;
    let size = |scale: f64| -> (Vec<u64>, f64) {
        let counts: Vec<u64> = predicted
            .iter()
            .map(|&p| {
                let count = if p > 0.0 { floor / p * scale } else { 1e12 };
                count.clamp(1.0, (1u64 << 26) as f64) as u64
            })
            .collect();
        let cost = counts
            .iter()
            .zip(&predicted)
            .map(|(&c, &p)| c as f64 * p)
            .sum();
        (counts, cost)
    };
    // The blocks are planned to fill the allowance only 1/HEADROOM full:
    // load slows a block past its prediction, and the fewest blocks must
    // still fit.
    let fewest = HEADROOM * MIN_BLOCKS as f64;
    let (mut counts, mut cost) = size(1.0);
    if allowance < fewest * cost {
        // Shorter repeats, so that the fewest blocks fit.
        (counts, cost) = size((allowance / (fewest * cost)).max(0.0));
        if allowance < fewest * cost {
            return Err(TuneError::Budget {
                budget: limit,
                needed: (budget.spent() + fewest * cost) / (1.0 - RESERVE),
            });
        }
    }
    let planned = if cost > 0.0 {
        ((allowance / (HEADROOM * cost)) as usize).clamp(MIN_BLOCKS, MAX_BLOCKS)
    } else {
        MAX_BLOCKS
    };
    let samples: Vec<P::Sample> = (0..256).map(|_| problem.draw(&mut rng).sample).collect();
    let estimators: Vec<Option<Ris>> = items
        .iter()
        .map(|item| item.map(|(m, k)| Ris::new(m, k).expect("m, k ≥ 1")))
        .collect();
    let mut workspace = Workspace::new();
    let blocks = run_blocks(
        &mut budget,
        &counts,
        (planned, cost, reserve),
        |item, count| match &estimators[item] {
            Some(ris) => estimates(&counting, ris, count, &mut workspace, &mut rng),
            None => {
                counting.reset();
                for i in 0..count {
                    black_box(counting.integrand(&samples[i as usize % samples.len()]));
                }
                counting.work(0)
            }
        },
    );
    if blocks.count() == 0 {
        return Err(TuneError::Budget {
            budget: limit,
            needed: (budget.spent() + MIN_BLOCKS as f64 * cost) / (1.0 - RESERVE),
        });
    }
    progress(cells, cells);
    let mut rows: Vec<TuneRow> = measured
        .iter()
        .enumerate()
        .map(|(i, (m, k, v))| {
            let seconds = blocks.seconds(i);
            TuneRow {
                candidates: *m,
                draws: *k,
                variance: v.variance,
                efficiency: efficiency(&v.variance, &seconds),
                seconds,
                model_seconds: Interval::normal(0.0, 0.0),
                estimates: v.estimates,
                mean: v.mean,
            }
        })
        .collect();
    // T_X differentially, block by block: the time per estimate at
    // M = WIDE less that at M = 1, per extra candidate, is what a
    // candidate costs inside an estimate (draw, weigh, stream).
    let span = (WIDE - 1) as f64;
    let candidate_seconds = blocks.paired(wide, single, |w, s| (w - s) / span);
    let integrand_seconds = blocks.seconds(integrand);
    let costs = fit_overheads(&rows, candidate_seconds.value, integrand_seconds.value);
    let (fitted, model_seconds) = jackknife(&rows, &costs);
    for (row, seconds) in rows.iter_mut().zip(model_seconds) {
        row.model_seconds = seconds;
    }
    let model_error = rows.iter().map(|r| miss(r, &costs)).fold(0.0, f64::max);
    let target_error = match options.tolerance {
        Tolerance::Absolute(e) => e,
        Tolerance::Relative(r) => {
            // The pooled mean Σ nᵢ Îᵢ / Σ nᵢ: every row estimates I.
            let n: f64 = rows.iter().map(|r| r.estimates as f64).sum();
            let sum: f64 = rows.iter().map(|r| r.estimates as f64 * r.mean.value).sum();
            r * (sum / n).abs()
        }
    };
    let times: Vec<Interval> = (0..rows.len())
        .flat_map(|a| (0..rows.len()).map(move |b| (a, b)))
        .map(|(a, b)| blocks.ratio(a, b))
        .collect();
    let n = rows.len();
    report(
        rows,
        target_error,
        Findings {
            measured: [candidate_seconds, integrand_seconds],
            fitted,
            model_error,
            time_ratio: Box::new(move |a, b| times[a * n + b]),
            left_out,
            blocks: blocks.count(),
        },
    )
}

/// A measured grid point: M, K and its variance.
type Measured = (usize, usize, Variance);

/// Measures the grid's variances, K by K and M by M in `options`' order,
/// each point with `per_cell` seconds for its variance and its time
/// predicted from `known`, which it adds to; along M, a K stops once the
/// efficiency has fallen below half its best for two grid steps, or at a
/// point its share cannot pay for. Returns the measured points and those
/// left out, for the budget and by the stopping rule. `progress(done, cells)` hears of each point as it starts,
/// the skipped ones counted as done.
fn grid<P: Problem, S: Stopwatch>(
    counting: &Counting<'_, P>,
    options: &TuneOptions,
    per_cell: f64,
    (budget, known): (&mut Budget<'_, S>, &mut Vec<(usize, usize, f64)>),
    // The variances stop here, whatever their shares say.
    phase_end: f64,
    rng: &mut Xoshiro256PlusPlus,
    progress: &mut impl FnMut(usize, usize),
) -> (Vec<Measured>, [Vec<(usize, usize)>; 2]) {
    let cells = options.candidates.len() * options.draws.len();
    let mut measured = Vec::new();
    let mut left_out = [Vec::new(), Vec::new()];
    let mut done = 0;
    for &k in &options.draws {
        let mut best_here = 0.0f64;
        let mut below = 0;
        for (i, &m) in options.candidates.iter().enumerate() {
            done += 1;
            progress(done, cells);
            let share = per_cell.min(phase_end - budget.spent());
            let (variance, t) = measure(
                counting,
                (m, k),
                (share, predict(known, (m, k))),
                options.variance_precision,
                budget,
                rng,
            );
            let stop: Option<usize> = match variance {
                Some(v) => {
                    known.push((m, k, v.seconds));
                    let efficiency = 1.0 / (v.variance.value * v.seconds);
                    measured.push((m, k, v));
                    if efficiency >= best_here {
                        best_here = efficiency;
                        below = 0;
                    } else if efficiency < 0.5 * best_here {
                        below += 1;
                    }
                    (below >= 2).then_some(1)
                }
                None => {
                    known.push((m, k, t));
                    left_out[0].push((m, k));
                    Some(0)
                }
            };
            if let Some(why) = stop {
                let rest = &options.candidates[i + 1..];
                done += rest.len();
                left_out[why].extend(rest.iter().map(|&m| (m, k)));
                break;
            }
        }
    }
    (measured, left_out)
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
                Err(TuneError::Param(error))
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
            mean: point,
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
