//! Measuring a grid point's variance, and running its estimates for timing.

use std::cell::Cell;
use std::hint::black_box;

use rand::Rng;
use rand_xoshiro::Xoshiro256PlusPlus;

use super::budget::Budget;
use super::clock::{Stopwatch, Work};
use super::report::Interval;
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

/// The most estimates a grid point keeps for its variance (32 MiB of
/// values): the kurtosis is taken over them, and at this n a relative
/// standard error of 5% allows a kurtosis up to 10⁴.
pub(super) const MAX_ESTIMATES: usize = 1 << 22;

/// The fewest estimates a grid point is measured from; a point whose
/// share of the budget cannot pay for them is left out.
pub(super) const MIN_ESTIMATES: usize = 32;

/// Estimates of the warm-up round, at most.
const WARM_UP: usize = 64;

/// Seconds a round of estimates is sized to, at first.
const ROUND: f64 = 1e-3;

/// The variance of one grid point, and what it took.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Variance {
    /// σ², with its interval.
    pub(super) variance: Interval,
    /// The mean of the estimates, with its normal interval.
    pub(super) mean: Interval,
    /// Estimates the variance was measured from.
    pub(super) estimates: usize,
    /// Seconds per estimate over its rounds: a rough time, for sizing
    /// what follows, not the reported t.
    pub(super) seconds: f64,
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

/// `count` estimates of RIS with (M, K), for timing: the work done.
pub(super) fn estimates<P: Problem>(
    counting: &Counting<'_, P>,
    ris: &Ris,
    count: u64,
    workspace: &mut Workspace<P::Sample>,
    rng: &mut Xoshiro256PlusPlus,
) -> Work {
    counting.reset();
    for _ in 0..count {
        black_box(ris.estimate(counting, workspace, rng));
    }
    counting.work(count)
}

/// Measures one grid point's variance: rounds of estimates until the
/// variance is precise enough, or `share` seconds are spent on them, or
/// [`MAX_ESTIMATES`] are made. A warm-up comes first, not counted: one
/// estimate when `predicted` (seconds per estimate) is `None`, then up to
/// [`WARM_UP`] in at most a quarter of the share. No round is started
/// that its predicted time would take past the share, so the point spends
/// at most `1.25 · share` and the time of its first estimate. Also
/// returns its seconds per estimate as last seen (predicted or timed);
/// the variance is `None` when the share cannot pay for
/// [`MIN_ESTIMATES`].
pub(super) fn measure<P: Problem, S: Stopwatch>(
    counting: &Counting<'_, P>,
    (m, k): (usize, usize),
    (share, predicted): (f64, Option<f64>),
    precision: f64,
    budget: &mut Budget<'_, S>,
    rng: &mut Xoshiro256PlusPlus,
) -> (Option<Variance>, f64) {
    let ris = Ris::new(m, k).expect("the grid has no zeros");
    let mut workspace = Workspace::new();
    let share = share.min(budget.left());
    let mut t = match predicted {
        Some(t) => t,
        None => budget.time(|| estimates(counting, &ris, 1, &mut workspace, rng)),
    };
    if t * MIN_ESTIMATES as f64 > share {
        return (None, t);
    }
    // A warm-up round, not counted: caches and branch predictors settle,
    // and its time sizes the rounds.
    let warm = ((share / 4.0 / t) as usize).clamp(1, WARM_UP) as u64;
    t = budget.time(|| estimates(counting, &ris, warm, &mut workspace, rng)) / warm as f64;
    let mut round = if t > 0.0 {
        ((ROUND / t) as usize).clamp(MIN_ESTIMATES, 1 << 16)
    } else {
        1 << 16
    };
    let mut moments = Moments::new();
    let mut values = Vec::new();
    let mut spent = 0.0;
    let mut rounds = 0;
    loop {
        // What is left of the share pays for this many estimates.
        let fits = if t > 0.0 {
            ((share - spent) / t).max(0.0).min(usize::MAX as f64) as usize
        } else {
            usize::MAX
        };
        let round_now = round.min(fits).min(MAX_ESTIMATES - values.len());
        if round_now > 0 {
            let seconds = budget.time(|| {
                counting.reset();
                for _ in 0..round_now {
                    let e = ris.estimate(counting, &mut workspace, rng);
                    values.push(e.value);
                }
                counting.work(round_now as u64)
            });
            spent += seconds;
            t = seconds / round_now as f64;
            rounds += 1;
        }
        let n = values.len();
        for &x in &values[moments.count() as usize..] {
            moments.add(x);
        }
        let mean = moments.mean();
        let variance = moments.sample_variance().unwrap_or(0.0);
        let fourth = values.iter().map(|x| (x - mean).powi(4)).sum::<f64>() / n.max(1) as f64;
        let kurtosis = if variance > 0.0 {
            fourth / (variance * variance)
        } else {
            1.0
        };
        // The relative standard error of a sample variance: √((κ − 1)/n).
        let relative = ((kurtosis - 1.0).max(0.0) / n.max(1) as f64).sqrt();
        let precise = rounds >= 2 && relative < precision;
        if precise || round_now < round || n >= MAX_ESTIMATES {
            if n < MIN_ESTIMATES {
                return (None, t);
            }
            let found = Variance {
                variance: Interval::normal(variance, variance * relative),
                mean: Interval::normal(mean, (variance / n as f64).sqrt()),
                estimates: n,
                seconds: spent / n as f64,
            };
            return (Some(found), t);
        }
        round = (round * 2).min(1 << 16);
    }
}
