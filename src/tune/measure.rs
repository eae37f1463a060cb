//! Measuring a grid point: its variance, and its time per estimate.

use std::cell::Cell;
use std::hint::black_box;

use rand::Rng;
use rand_xoshiro::Xoshiro256PlusPlus;

use super::clock::{Stopwatch, Work};
use super::report::{Interval, TuneRow};
use crate::estimator::{Estimator, Workspace};
use crate::moments::Moments;
use crate::problem::{Candidate, Problem};
use crate::ris::Ris;

/// A problem that counts its candidates and integrand evaluations.
pub(super) struct Counting<'a, P> {
    problem: &'a P,
    candidates: Cell<u64>,
    integrands: Cell<u64>,
}

impl<P: Problem> Problem for Counting<'_, P> {
    type Sample = P::Sample;

    fn draw<R: Rng + ?Sized>(&self, rng: &mut R) -> Candidate<P::Sample> {
        self.candidates.set(self.candidates.get() + 1);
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

impl<'a, P> Counting<'a, P> {
    /// `problem`, with its counters at 0.
    pub(super) fn new(problem: &'a P) -> Self {
        Counting {
            problem,
            candidates: Cell::new(0),
            integrands: Cell::new(0),
        }
    }

    /// The work counted since the last [`reset`](Self::reset).
    pub(super) fn work(&self, estimates: u64) -> Work {
        Work {
            candidates: self.candidates.get(),
            integrands: self.integrands.get(),
            estimates,
        }
    }

    /// Sets the counters to 0.
    pub(super) fn reset(&self) {
        self.candidates.set(0);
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

/// Times `section(count)` for growing counts until one repeat takes
/// `floor` seconds, so the clock's own cost is amortised; returns seconds
/// per unit over [`REPEATS`] repeats.
pub(super) fn per_unit<S: Stopwatch>(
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

/// The faster of two timings of the same thing.
pub(super) fn faster(a: Interval, b: Interval) -> Interval {
    if b.value < a.value { b } else { a }
}

/// `1/(σ² t)` with the interval of the ratio of the ends.
pub(super) fn efficiency(variance: &Interval, seconds: &Interval) -> Interval {
    Interval {
        value: 1.0 / (variance.value * seconds.value),
        low: 1.0 / (variance.high * seconds.high.max(seconds.value)),
        high: 1.0
            / (variance.low.max(variance.value * 1e-3) * seconds.low.max(seconds.value * 1e-3)),
    }
}

/// Seconds per estimate of RIS with (M, K), timed by [`per_unit`].
pub(super) fn time_estimates<P: Problem, S: Stopwatch>(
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
pub(super) fn measure<P: Problem, S: Stopwatch>(
    counting: &Counting<'_, P>,
    (m, k): (usize, usize),
    (budget, floor): (f64, f64),
    precision: f64,
    stopwatch: &mut S,
    rng: &mut Xoshiro256PlusPlus,
) -> TuneRow {
    let ris = Ris::new(m, k).expect("the grid has no zeros");
    let mut workspace = Workspace::new();
    let mut moments = Moments::new();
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
        // The running moments over the new values.
        let n = values.len();
        for &x in &values[moments.count() as usize..] {
            moments.add(x);
        }
        let mean = moments.mean();
        let variance = moments.sample_variance().unwrap_or(0.0);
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
