//! What the tuner reports: intervals, the grid's rows, and the findings.

use super::error::TuneError;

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
    pub(super) fn normal(value: f64, standard_error: f64) -> Interval {
        Interval {
            value,
            low: value - 1.96 * standard_error,
            high: value + 1.96 * standard_error,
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
///     mean: i,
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
    /// The cost model's seconds per estimate (see [`tune`](super::tune)),
    /// its interval the fit's jackknife over grid points.
    pub model_seconds: Interval,
    /// Estimates the variance was measured from.
    pub estimates: usize,
    /// The mean of those estimates, with its normal 95% interval: every
    /// row estimates the same integral.
    pub mean: Interval,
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
///     candidate_seconds: i,
///     integrand_seconds: i,
///     overhead_seconds: i,
///     slot_seconds: i,
///     acceptance_seconds: i,
///     multi_seconds: i,
///     rows: Vec::new(),
///     best: 0,
///     efficiency_vs_is: i,
///     within_noise: Vec::new(),
///     unaffordable: Vec::new(),
///     past_peak: Vec::new(),
///     blocks: 6,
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
    pub candidate_seconds: Interval,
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
    /// The best efficiency over importance sampling's (M = K = 1), its
    /// interval the variances' ends times the times' ratio over blocks
    /// (each 95%, so at least 90% together). RIS pays only where its low
    /// end is above 1 ([`pays`](Self::pays)).
    pub efficiency_vs_is: Interval,
    /// The indices in `rows` of the points whose efficiency the best's
    /// does not exceed beyond the noise: the interval of the best's
    /// efficiency over theirs reaches down to 1. Another run on the same
    /// machine may pick any of them.
    pub within_noise: Vec<usize>,
    /// The grid's (M, K) left out because their share of the budget could
    /// not pay for the fewest estimates (32), with the larger M of the
    /// same K after them.
    pub unaffordable: Vec<(usize, usize)>,
    /// The grid's (M, K) left out by the stopping rule along M: the
    /// efficiency had fallen below half its best for two grid steps (see
    /// [`tune`](super::tune)).
    pub past_peak: Vec<(usize, usize)>,
    /// The blocks of interleaved timings every time is the median of: 6
    /// to 15, fewer only when load slowed the blocks past what the budget
    /// had left, and the times' intervals, `[min, max]` over n < 6
    /// blocks, then cover `1 − 2^(1−n)` (93.8% at 5).
    pub blocks: usize,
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

    /// Whether RIS measurably beats importance sampling: the best is not
    /// M = K = 1, and the low end of its efficiency over importance
    /// sampling's is above 1.
    pub fn pays(&self) -> bool {
        let best = self.best_row();
        (best.candidates, best.draws) != (1, 1) && self.efficiency_vs_is.low > 1.0
    }
}

/// What the report is made of besides the rows.
pub(super) struct Findings {
    /// T_X and T_Y.
    pub(super) measured: [Interval; 2],
    /// c, T_S, T_A and T_M.
    pub(super) fitted: [Interval; 4],
    /// The model's largest relative miss.
    pub(super) model_error: f64,
    /// `t_a / t_b` of rows a and b over the blocks.
    pub(super) time_ratio: Box<dyn Fn(usize, usize) -> Interval>,
    /// The grid points left out for the budget, and by the stopping rule.
    pub(super) left_out: [Vec<(usize, usize)>; 2],
    /// The blocks run.
    pub(super) blocks: usize,
}

/// The interval of row a's efficiency over row b's: `(σ²_b/σ²_a) ·
/// (t_b/t_a)`, the variances' ratio from their intervals' ends and the
/// times' from the blocks.
fn efficiency_ratio(rows: &[TuneRow], findings: &Findings, a: usize, b: usize) -> Interval {
    let (va, vb) = (&rows[a].variance, &rows[b].variance);
    let t = (findings.time_ratio)(b, a);
    Interval {
        value: vb.value / va.value * t.value,
        low: vb.low.max(0.0) / va.high * t.low,
        high: vb.high / va.low.max(va.value * 1e-3) * t.high,
    }
}

/// The report on the measured `rows`: the best row, its efficiency against
/// importance sampling's, the rows within the noise of it, and the
/// estimates and seconds it needs to reach the standard error
/// `target_error`, or [`TuneError::Unreachable`] when N passes 2^64.
pub(super) fn report(
    rows: Vec<TuneRow>,
    target_error: f64,
    findings: Findings,
) -> Result<TuneReport, TuneError> {
    let [candidate_seconds, integrand_seconds] = findings.measured;
    let [
        overhead_seconds,
        slot_seconds,
        acceptance_seconds,
        multi_seconds,
    ] = findings.fitted;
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
        .position(|r| r.candidates == 1 && r.draws == 1)
        .unwrap_or(0);
    let efficiency_vs_is = efficiency_ratio(&rows, &findings, best, is);
    let within_noise = (0..rows.len())
        .filter(|&i| i != best && efficiency_ratio(&rows, &findings, best, i).low <= 1.0)
        .collect();
    let b = &rows[best];
    // N = σ²/ε², at the variance's value and at its interval's ends.
    let needed = |variance: f64| (variance / target_error.powi(2)).ceil().max(1.0);
    let high = needed(b.variance.high);
    if !(high < u64::MAX as f64) {
        return Err(TuneError::Unreachable {
            target_error,
            estimates: high,
        });
    }
    let estimates_needed = needed(b.variance.value) as u64;
    let estimates_needed_interval = Interval {
        value: needed(b.variance.value),
        low: needed(b.variance.low.max(0.0)),
        high,
    };
    let predicted_seconds = Interval {
        value: estimates_needed_interval.value * b.seconds.value,
        low: estimates_needed_interval.low * b.seconds.low.max(0.0),
        high: estimates_needed_interval.high * b.seconds.high,
    };
    Ok(TuneReport {
        candidate_seconds,
        integrand_seconds,
        overhead_seconds,
        slot_seconds,
        acceptance_seconds,
        multi_seconds,
        best,
        efficiency_vs_is,
        within_noise,
        unaffordable: findings.left_out[0].clone(),
        past_peak: findings.left_out[1].clone(),
        blocks: findings.blocks,
        model_error: findings.model_error,
        target_error,
        estimates_needed,
        estimates_needed_interval,
        predicted_seconds,
        rows,
    })
}
