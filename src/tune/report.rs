//! What the tuner reports: intervals, the grid's rows, and the findings.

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

/// The report on the measured `rows`: the best row, its efficiency against
/// importance sampling's, and the estimates and seconds it needs to reach
/// the standard error `target_error`.
pub(super) fn report(
    rows: Vec<TuneRow>,
    target_error: f64,
    measured: [Interval; 2],
    fitted: [Interval; 4],
    model_error: f64,
) -> TuneReport {
    let [candidate_seconds, integrand_seconds] = measured;
    let [
        overhead_seconds,
        slot_seconds,
        acceptance_seconds,
        multi_seconds,
    ] = fitted;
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
    // N = σ²/ε², at the variance's value and at its interval's ends.
    let needed = |variance: f64| (variance / target_error.powi(2)).ceil().max(1.0);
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
    TuneReport {
        candidate_seconds,
        integrand_seconds,
        overhead_seconds,
        slot_seconds,
        acceptance_seconds,
        multi_seconds,
        best,
        efficiency_vs_is,
        model_error,
        target_error,
        estimates_needed,
        estimates_needed_interval,
        predicted_seconds,
        rows,
    }
}
