//! Choosing M and K: the speed–accuracy trade measured on the user's problem.

use std::cell::Cell;
use std::hint::black_box;
use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

use crate::error::ParamError;
use crate::estimator::{Candidate, Estimator, Problem, Ris, Workspace};

/// The work a timed section did: what a cost model charges for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Work {
    /// Candidates drawn and weighed.
    pub draws: u64,
    /// Integrand evaluations.
    pub integrands: u64,
    /// Estimates made (0 for a batch of integrand calls alone).
    pub estimates: u64,
}

/// How the tuner reads time: the wall clock, or, for tests and what-if
/// studies, a cost model.
pub trait Stopwatch {
    /// Starts timing a section.
    fn start(&mut self);
    /// Seconds since [`start`](Self::start), for a section that did `work`.
    fn seconds(&mut self, work: Work) -> f64;
}

/// The wall clock: `Instant` differences; the work is ignored.
///
/// # Example
///
/// ```
/// use ris::tune::{Stopwatch, WallClock, Work};
///
/// let mut clock = WallClock::default();
/// clock.start();
/// assert!(clock.seconds(Work::default()) >= 0.0);
/// ```
#[derive(Debug, Clone, Copy, Default)]
pub struct WallClock {
    started: Option<Instant>,
}

impl Stopwatch for WallClock {
    fn start(&mut self) {
        self.started = Some(Instant::now());
    }

    fn seconds(&mut self, _: Work) -> f64 {
        self.started.map_or(0.0, |s| s.elapsed().as_secs_f64())
    }
}

/// A clock that charges `draw` seconds per candidate and `integrand`
/// seconds per integrand evaluation: `T = draws·T_X + integrands·T_Y`
/// exactly (estimates themselves are free). It makes the tuner
/// deterministic, and answers "what if the integrand cost 100 times
/// more?".
///
/// # Example
///
/// ```
/// use ris::tune::{CostModel, Stopwatch, Work};
///
/// let mut clock = CostModel { draw: 1e-8, integrand: 1e-6 };
/// clock.start();
/// let work = Work { draws: 100, integrands: 1, estimates: 1 };
/// assert_eq!(clock.seconds(work), 100.0 * 1e-8 + 1e-6);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CostModel {
    /// T_X, seconds per candidate.
    pub draw: f64,
    /// T_Y, seconds per integrand evaluation.
    pub integrand: f64,
}

impl Stopwatch for CostModel {
    fn start(&mut self) {}

    fn seconds(&mut self, work: Work) -> f64 {
        work.draws as f64 * self.draw + work.integrands as f64 * self.integrand
    }
}

/// A measured value with a 95% confidence interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    /// The point estimate.
    pub value: f64,
    /// The interval's lower end.
    pub low: f64,
    /// The interval's upper end.
    pub high: f64,
}

impl Interval {
    /// `value ± 1.96 · standard_error`.
    fn normal(value: f64, standard_error: f64) -> Interval {
        Interval {
            value,
            low: value - 1.96 * standard_error,
            high: value + 1.96 * standard_error,
        }
    }
}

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

/// One measured point of the grid.
///
/// The tuner may report more about each point in a later version, so the
/// type is `#[non_exhaustive]`: outside this crate it is read, not built.
///
/// ```compile_fail,E0639
/// use ris::tune::{Interval, TuneRow};
///
/// let i = Interval { value: 1.0, low: 1.0, high: 1.0 };
/// let row = TuneRow {
///     candidates: 1,
///     draws: 1,
///     variance: i,
///     seconds: i,
///     efficiency: i,
///     model_seconds: i,
///     estimates: 1,
/// };
/// ```
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct TuneRow {
    /// M.
    pub candidates: usize,
    /// K.
    pub draws: usize,
    /// σ², the per-estimate variance.
    pub variance: Interval,
    /// t, seconds per estimate.
    pub seconds: Interval,
    /// 1 / (σ² t).
    pub efficiency: Interval,
    /// The model's `t = c + M·T_X + K·(T_Y + T_S) + K·(H_M − 1)·T_A +
    /// M·[K > 1]·T_M`, its interval the fit's jackknife over grid points.
    pub model_seconds: Interval,
    /// Estimates the variance was measured from.
    pub estimates: usize,
}

/// The tuner's findings.
///
/// A later version may report more, so the type is `#[non_exhaustive]`:
/// outside this crate it is read, not built.
///
/// ```compile_fail,E0639
/// use ris::tune::{Interval, TuneReport};
///
/// let i = Interval { value: 1.0, low: 1.0, high: 1.0 };
/// let report = TuneReport {
///     draw_seconds: i,
///     integrand_seconds: i,
///     overhead_seconds: i,
///     slot_seconds: i,
///     acceptance_seconds: i,
///     multi_seconds: i,
///     rows: Vec::new(),
///     best: 0,
///     efficiency_vs_is: i,
///     model_error: 0.0,
///     target_error: 1e-3,
///     estimates_needed: 1,
///     estimates_needed_interval: i,
///     predicted_seconds: i,
/// };
/// ```
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct TuneReport {
    /// T_X, seconds to draw and weigh one candidate.
    pub draw_seconds: Interval,
    /// T_Y, seconds for one integrand evaluation.
    pub integrand_seconds: Interval,
    /// c, the model's overhead per estimate, fitted to the grid. The
    /// fitted costs' intervals are the fit's jackknife over grid points.
    pub overhead_seconds: Interval,
    /// T_S, the model's cost per draw beyond its integrand (the draw's
    /// contribution weight and bookkeeping), fitted to the grid.
    pub slot_seconds: Interval,
    /// T_A, the model's cost of a reservoir slot's acceptance beyond its
    /// first, fitted to the grid.
    pub acceptance_seconds: Interval,
    /// T_M, the model's extra cost per candidate when K > 1 slots share
    /// the candidates (each is checked against the smallest of K
    /// thresholds), fitted to the grid.
    pub multi_seconds: Interval,
    /// Every measured (M, K), in grid order.
    pub rows: Vec<TuneRow>,
    /// The index in `rows` of the most efficient (M, K).
    pub best: usize,
    /// The best efficiency over importance sampling's (M = K = 1).
    pub efficiency_vs_is: Interval,
    /// The largest |model t − measured t| / measured t over the grid: how
    /// well the model, with T_X and T_Y measured alone and c, T_S, T_A, T_M
    /// fitted, accounts for every measured time.
    pub model_error: f64,
    /// ε, the standard error asked for.
    pub target_error: f64,
    /// N = σ²/ε² estimates at the best (M, K).
    pub estimates_needed: u64,
    /// N at the ends of the best variance's interval.
    pub estimates_needed_interval: Interval,
    /// N · t: the predicted seconds to reach ε, its interval from those
    /// of N and t.
    pub predicted_seconds: Interval,
}

impl TuneReport {
    /// The most efficient row.
    pub fn best_row(&self) -> &TuneRow {
        &self.rows[self.best]
    }
}

/// A problem that counts its candidate draws and integrand evaluations.
struct Counting<'a, P> {
    problem: &'a P,
    draws: Cell<u64>,
    integrands: Cell<u64>,
}

impl<P: Problem> Problem for Counting<'_, P> {
    type Sample = P::Sample;

    fn draw<R: Rng + ?Sized>(&self, rng: &mut R) -> Candidate<P::Sample> {
        self.draws.set(self.draws.get() + 1);
        self.problem.draw(rng)
    }

    fn target(&self, sample: &P::Sample) -> f64 {
        self.problem.target(sample)
    }

    fn integrand(&self, sample: &P::Sample) -> f64 {
        self.integrands.set(self.integrands.get() + 1);
        self.problem.integrand(sample)
    }
}

impl<P> Counting<'_, P> {
    fn work(&self, estimates: u64) -> Work {
        Work {
            draws: self.draws.get(),
            integrands: self.integrands.get(),
            estimates,
        }
    }

    fn reset(&self) {
        self.draws.set(0);
        self.integrands.set(0);
    }
}

/// The median of a few timed repeats, with the mean's standard error for
/// its interval: on a shared machine, a slow repeat moves the median
/// least.
fn mean_interval(values: &[f64]) -> Interval {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2];
    let half = 1.96 * (var / n).sqrt();
    Interval {
        value: median,
        low: (median - half).min(median),
        high: (median + half).max(median),
    }
}

/// Repeats of each timing.
const REPEATS: usize = 7;

/// The relative miss of the model beyond which a grid point is timed
/// again.
const RETIME: f64 = 0.25;

/// The M of the differential timing of T_X.
const WIDE: usize = 256;

/// `H_m = 1 + 1/2 + … + 1/m`, the expected acceptances of a reservoir over
/// m equal weights.
fn harmonic(m: usize) -> f64 {
    (1..=m).map(|i| 1.0 / i as f64).sum()
}

/// Times `section(count)` for growing counts until one repeat takes
/// `floor` seconds, so the clock's own cost is amortised; returns seconds
/// per unit over [`REPEATS`] repeats.
fn per_unit<S: Stopwatch>(
    stopwatch: &mut S,
    floor: f64,
    mut section: impl FnMut(u64) -> Work,
) -> Interval {
    let mut count = 16;
    loop {
        stopwatch.start();
        let work = section(count);
        let seconds = stopwatch.seconds(work);
        if seconds >= floor || count >= 1 << 26 {
            break;
        }
        count *= 4;
    }
    let repeats: Vec<f64> = (0..REPEATS)
        .map(|_| {
            stopwatch.start();
            let work = section(count);
            stopwatch.seconds(work) / count as f64
        })
        .collect();
    mean_interval(&repeats)
}

/// Measures T_X, T_Y and the efficiency 1/(σ²·t) of RIS over a grid of M
/// and K, and recommends the most efficient (M, K).
///
/// # Algorithm
///
/// The cost model of resampled importance sampling (Talbot et al. 2005):
/// an estimate costs `t ≈ M·T_X + K·T_Y`, where T_X draws, weighs and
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
/// let mut clock = CostModel { draw: 1e-8, integrand: 1e-6 };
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
    let counting = Counting {
        problem,
        draws: Cell::new(0),
        integrands: Cell::new(0),
    };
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
    let mut rows = Vec::new();
    let mut done = 0;
    for &k in &options.draws {
        let mut best_here = 0.0f64;
        let mut below = 0;
        for &m in &options.candidates {
            done += 1;
            progress(done, cells);
            let row = measure(
                &counting,
                (m, k),
                (per_cell, floor),
                options.variance_precision,
                stopwatch,
                &mut rng,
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
    let draw_seconds = Interval {
        value: (wide.value - single.value) / span,
        low: (wide.low - single.high) / span,
        high: (wide.high - single.low) / span,
    };
    let mut costs = fit_overheads(&rows, draw_seconds.value, integrand_seconds.value);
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
        costs = fit_overheads(&rows, draw_seconds.value, integrand_seconds.value);
    }
    progress(cells, cells);
    // The fit's uncertainty by the jackknife over grid points (T_X and T_Y
    // held at their measured values): refit without each point in turn;
    // a statistic's standard error is √((n−1)/n · Σ (θ_i − θ̄)²).
    let leave_one_out: Vec<Costs> = if rows.len() > 2 {
        (0..rows.len())
            .map(|i| {
                let others: Vec<TuneRow> = rows
                    .iter()
                    .enumerate()
                    .filter(|&(j, _)| j != i)
                    .map(|(_, r)| r.clone())
                    .collect();
                fit_overheads(&others, draw_seconds.value, integrand_seconds.value)
            })
            .collect()
    } else {
        Vec::new()
    };
    let jackknife = |value: f64, statistic: &dyn Fn(&Costs) -> f64| {
        let n = leave_one_out.len() as f64;
        if n < 2.0 {
            return Interval::normal(value, 0.0);
        }
        let thetas: Vec<f64> = leave_one_out.iter().map(statistic).collect();
        let mean = thetas.iter().sum::<f64>() / n;
        let spread = thetas.iter().map(|t| (t - mean).powi(2)).sum::<f64>();
        Interval::normal(value, ((n - 1.0) / n * spread).sqrt())
    };
    let [
        overhead_seconds,
        slot_seconds,
        acceptance_seconds,
        multi_seconds,
    ] = [0, 1, 2, 3].map(|i| {
        let mut interval = jackknife(costs.fitted[i], &|c: &Costs| c.fitted[i]);
        // The costs are fitted non-negative.
        interval.low = interval.low.max(0.0);
        interval
    });
    for row in &mut rows {
        let (m, k) = (row.candidates, row.draws);
        row.model_seconds = jackknife(model(m, k, &costs), &|c: &Costs| model(m, k, c));
    }
    let best = (0..rows.len())
        .max_by(|&a, &b| {
            rows[a]
                .efficiency
                .value
                .total_cmp(&rows[b].efficiency.value)
        })
        .expect("at least one row");
    let is = rows
        .iter()
        .find(|r| r.candidates == 1 && r.draws == 1)
        .unwrap_or(&rows[0]);
    let b = &rows[best];
    let efficiency_vs_is = Interval {
        value: b.efficiency.value / is.efficiency.value,
        low: b.efficiency.low / is.efficiency.high,
        high: b.efficiency.high / is.efficiency.low,
    };
    let model_error = rows.iter().map(|r| miss(r, &costs)).fold(0.0, f64::max);
    // N = σ²/ε², at the variance's value and at its interval's ends.
    let needed = |variance: f64| (variance / options.target_error.powi(2)).ceil().max(1.0);
    let estimates_needed = needed(b.variance.value) as u64;
    let estimates_needed_interval = Interval {
        value: needed(b.variance.value),
        low: needed(b.variance.low.max(0.0)),
        high: needed(b.variance.high),
    };
    let predicted_seconds = Interval {
        value: estimates_needed_interval.value * b.seconds.value,
        low: estimates_needed_interval.low * b.seconds.low.max(0.0),
        high: estimates_needed_interval.high * b.seconds.high,
    };
    Ok(TuneReport {
        draw_seconds,
        integrand_seconds,
        overhead_seconds,
        slot_seconds,
        acceptance_seconds,
        multi_seconds,
        best,
        efficiency_vs_is,
        model_error,
        target_error: options.target_error,
        estimates_needed,
        estimates_needed_interval,
        predicted_seconds,
        rows,
    })
}

/// The model's costs: T_X and T_Y, measured alone, and the estimator's
/// own, fitted to the grid.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Costs {
    draw: f64,
    integrand: f64,
    /// `[c, T_S, T_A, T_M]`.
    fitted: [f64; FITTED],
}

/// The number of fitted costs.
const FITTED: usize = 4;

/// What row (M, K) spends of each fitted cost: `[1, K, K (H_M − 1),
/// M·[K > 1]]`.
fn fitted_features(m: usize, k: usize) -> [f64; FITTED] {
    let kf = k as f64;
    let multi = if k > 1 { m as f64 } else { 0.0 };
    [1.0, kf, kf * (harmonic(m) - 1.0), multi]
}

/// The model's seconds per estimate at (M, K):
/// `c + M·T_X + K·(T_Y + T_S) + K·(H_M − 1)·T_A + M·[K > 1]·T_M`.
fn model(m: usize, k: usize, costs: &Costs) -> f64 {
    let f = fitted_features(m, k);
    m as f64 * costs.draw
        + k as f64 * costs.integrand
        + (0..FITTED).map(|i| f[i] * costs.fitted[i]).sum::<f64>()
}

/// How far the model misses a row's measured time, relative to it.
fn miss(row: &TuneRow, costs: &Costs) -> f64 {
    (model(row.candidates, row.draws, costs) - row.seconds.value).abs() / row.seconds.value
}

/// The estimator's own costs `[c, T_S, T_A, T_M]`, which the book's model
/// lacks, fitted to the grid's times with T_X and T_Y as measured alone:
/// non-negative least squares on the relative error,
/// `min Σ_r ((φ_r · x − y_r) / t_r)²` over `x ≥ 0`, where φ_r are row r's
/// [`fitted_features`] and `y_r = t_r − M_r T_X − K_r T_Y` is what the
/// measured costs leave of its time. With four unknowns the constrained
/// optimum is the best unconstrained fit, among the 2⁴ subsets of free
/// unknowns (the rest held at 0), that stays non-negative.
fn fit_overheads(rows: &[TuneRow], draw: f64, integrand: f64) -> Costs {
    let usable: Vec<&TuneRow> = rows.iter().filter(|r| r.seconds.value > 0.0).collect();
    let residual =
        |r: &TuneRow| r.seconds.value - r.candidates as f64 * draw - r.draws as f64 * integrand;
    let loss = |x: &[f64; FITTED]| {
        usable
            .iter()
            .map(|r| {
                let f = fitted_features(r.candidates, r.draws);
                let predicted: f64 = (0..FITTED).map(|i| f[i] * x[i]).sum();
                ((predicted - residual(r)) / r.seconds.value).powi(2)
            })
            .sum::<f64>()
    };
    let mut best = ([0.0; FITTED], loss(&[0.0; FITTED]));
    for subset in 1u32..(1 << FITTED) {
        let free: Vec<usize> = (0..FITTED).filter(|i| subset & (1 << i) != 0).collect();
        // Normal equations over the free unknowns, rows weighted by 1/t².
        let n = free.len();
        let mut a = [[0.0f64; FITTED + 1]; FITTED];
        for r in &usable {
            let f = fitted_features(r.candidates, r.draws);
            let (y, w) = (residual(r), 1.0 / r.seconds.value.powi(2));
            for (i, &fi) in free.iter().enumerate() {
                for (j, &fj) in free.iter().enumerate() {
                    a[i][j] += w * f[fi] * f[fj];
                }
                a[i][n] += w * f[fi] * y;
            }
        }
        let Some(solution) = solve(&mut a, n) else {
            continue;
        };
        let mut x = [0.0; FITTED];
        for (i, &fi) in free.iter().enumerate() {
            x[fi] = solution[i];
        }
        if x.iter().all(|&v| v >= 0.0) {
            let l = loss(&x);
            if l < best.1 {
                best = (x, l);
            }
        }
    }
    Costs {
        draw,
        integrand,
        fitted: best.0,
    }
}

/// Solves the `n × n` system in `a`'s first n columns with right-hand side
/// in column n, by Gaussian elimination with partial pivoting; `None` when
/// it is singular.
fn solve(a: &mut [[f64; FITTED + 1]; FITTED], n: usize) -> Option<[f64; FITTED]> {
    for i in 0..n {
        let pivot = (i..n).max_by(|&x, &y| a[x][i].abs().total_cmp(&a[y][i].abs()))?;
        a.swap(i, pivot);
        if !(a[i][i].abs() > 1e-300) {
            return None;
        }
        let pivot_row = a[i];
        for (r, row) in a.iter_mut().enumerate().take(n) {
            if r != i {
                let f = row[i] / pivot_row[i];
                for (x, p) in row[i..=n].iter_mut().zip(&pivot_row[i..=n]) {
                    *x -= f * p;
                }
            }
        }
    }
    let mut x = [0.0; FITTED];
    for i in 0..n {
        x[i] = a[i][n] / a[i][i];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// The faster of two timings of the same thing.
fn faster(a: Interval, b: Interval) -> Interval {
    if b.value < a.value { b } else { a }
}

/// `1/(σ² t)` with the interval of the ratio of the ends.
fn efficiency(variance: &Interval, seconds: &Interval) -> Interval {
    Interval {
        value: 1.0 / (variance.value * seconds.value),
        low: 1.0 / (variance.high * seconds.high.max(seconds.value)),
        high: 1.0
            / (variance.low.max(variance.value * 1e-3) * seconds.low.max(seconds.value * 1e-3)),
    }
}

/// Seconds per estimate of RIS with (M, K), timed by [`per_unit`].
fn time_estimates<P: Problem, S: Stopwatch>(
    counting: &Counting<'_, P>,
    (m, k): (usize, usize),
    workspace: &mut Workspace<P::Sample>,
    floor: f64,
    stopwatch: &mut S,
    rng: &mut Xoshiro256PlusPlus,
) -> Interval {
    let ris = Ris::new(m, k).expect("m, k ≥ 1");
    per_unit(stopwatch, floor, |count| {
        counting.reset();
        for _ in 0..count {
            black_box(ris.estimate(counting, workspace, rng));
        }
        counting.work(count)
    })
}

/// Measures one grid point: rounds of estimates until the variance is
/// precise enough or the cell's time is spent, then its time per estimate.
fn measure<P: Problem, S: Stopwatch>(
    counting: &Counting<'_, P>,
    (m, k): (usize, usize),
    (budget, floor): (f64, f64),
    precision: f64,
    stopwatch: &mut S,
    rng: &mut Xoshiro256PlusPlus,
) -> TuneRow {
    let ris = Ris::new(m, k).expect("the grid has no zeros");
    let mut workspace = Workspace::new();
    let (mut n, mut mean, mut m2) = (0usize, 0.0f64, 0.0f64);
    let mut spent = 0.0;
    let mut rounds = 0;
    let mut round = 64;
    let mut values = Vec::new();
    // A warm-up round, not counted: caches and branch predictors settle,
    // and its time sizes the rounds to about a millisecond each.
    counting.reset();
    stopwatch.start();
    for _ in 0..round {
        black_box(ris.estimate(counting, &mut workspace, rng));
    }
    let warm = stopwatch.seconds(counting.work(round as u64)) / round as f64;
    if warm > 0.0 {
        round = ((1e-3 / warm) as usize).clamp(64, 1 << 16);
    }
    loop {
        counting.reset();
        stopwatch.start();
        for _ in 0..round {
            let e = ris.estimate(counting, &mut workspace, rng);
            values.push(e.value);
        }
        spent += stopwatch.seconds(counting.work(round as u64));
        rounds += 1;
        // Welford over the new values.
        for &x in &values[n..] {
            n += 1;
            let delta = x - mean;
            mean += delta / n as f64;
            m2 += delta * (x - mean);
        }
        let variance = m2 / (n as f64 - 1.0);
        let fourth = values.iter().map(|x| (x - mean).powi(4)).sum::<f64>() / n as f64;
        let kurtosis = if variance > 0.0 {
            fourth / (variance * variance)
        } else {
            1.0
        };
        let relative = ((kurtosis - 1.0).max(0.0) / n as f64).sqrt();
        if (rounds >= 2 && relative < precision) || spent >= budget {
            let var = Interval::normal(variance, variance * relative);
            // t from its own timing, in repeats long enough for the clock,
            // rather than from the variance's rounds, which stop as soon as
            // the variance is precise and may be few and short.
            let t = time_estimates(counting, (m, k), &mut workspace, floor, stopwatch, rng);
            return TuneRow {
                candidates: m,
                draws: k,
                efficiency: efficiency(&var, &t),
                variance: var,
                seconds: t,
                model_seconds: Interval::normal(0.0, 0.0),
                estimates: n,
            };
        }
        round = (round * 2).min(1 << 16);
    }
}

#[cfg(test)]
mod tests {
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
            draw: 1e-8,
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
            draw: 2e-8,
            integrand: 3e-7,
        };
        let report = tune(&Book::new(), &quick(), &mut clock, |_, _| {}).unwrap();
        assert!((report.draw_seconds.value - 2e-8).abs() < 1e-20);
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
                draw: 1.5e-8,
                integrand: 1e-8,
                fitted: planted,
            };
            let rows: Vec<TuneRow> = grid()
                .map(|(m, k)| row(m, k, model(m, k, &truth)))
                .collect();
            let fitted = fit_overheads(&rows, truth.draw, truth.integrand).fitted;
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
            draw: 1e-8,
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
        assert!(report.draw_seconds.value > 0.0 && report.integrand_seconds.value > 0.0);
    }
}
