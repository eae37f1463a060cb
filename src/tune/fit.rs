//! The cost model, and its fit to the measured grid.

use super::report::{Interval, TuneRow};

/// `H_m = 1 + 1/2 + … + 1/m`, the expected acceptances of a reservoir over
/// m equal weights.
fn harmonic(m: usize) -> f64 {
    (1..=m).map(|i| 1.0 / i as f64).sum()
}

/// The model's costs: T_X and T_Y, measured alone, and the estimator's
/// own, fitted to the grid.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(super) struct Costs {
    /// T_X.
    pub(super) candidate: f64,
    /// T_Y.
    pub(super) integrand: f64,
    /// `[c, T_S, T_A, T_M]`.
    pub(super) fitted: [f64; FITTED],
}

/// The number of fitted costs.
pub(super) const FITTED: usize = 4;

/// What row (M, K) spends of each fitted cost: `[1, K, K (H_M − 1),
/// M·[K > 1]]`.
fn fitted_features(m: usize, k: usize) -> [f64; FITTED] {
    let kf = k as f64;
    let multi = if k > 1 { m as f64 } else { 0.0 };
    [1.0, kf, kf * (harmonic(m) - 1.0), multi]
}

/// What the costs measured alone charge for M candidates and K
/// integrand evaluations: `M·T_X + K·T_Y`, the book's cost model.
#[inline]
pub(super) fn measured_seconds(m: f64, k: f64, candidate: f64, integrand: f64) -> f64 {
    m * candidate + k * integrand
}

/// What fitted costs `x = [c, T_S, T_A, T_M]` charge at (M, K).
fn fitted_seconds(m: usize, k: usize, x: &[f64; FITTED]) -> f64 {
    let f = fitted_features(m, k);
    (0..FITTED).map(|i| f[i] * x[i]).sum::<f64>()
}

/// The model's seconds per estimate at (M, K), the one statement of the
/// cost model: `t = c + M·T_X + K·(T_Y + T_S) + K·(H_M − 1)·T_A +
/// M·[K > 1]·T_M`, the [measured](measured_seconds) `M·T_X + K·T_Y` and
/// the [fitted](fitted_features) rest.
pub(super) fn model(m: usize, k: usize, costs: &Costs) -> f64 {
    measured_seconds(m as f64, k as f64, costs.candidate, costs.integrand)
        + fitted_seconds(m, k, &costs.fitted)
}

/// How far the model misses a row's measured time, relative to it.
pub(super) fn miss(row: &TuneRow, costs: &Costs) -> f64 {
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
pub(super) fn fit_overheads(rows: &[TuneRow], candidate: f64, integrand: f64) -> Costs {
    let usable: Vec<&TuneRow> = rows.iter().filter(|r| r.seconds.value > 0.0).collect();
    let residual = |r: &TuneRow| {
        r.seconds.value
            - measured_seconds(r.candidates as f64, r.draws as f64, candidate, integrand)
    };
    let loss = |x: &[f64; FITTED]| {
        usable
            .iter()
            .map(|r| {
                let predicted = fitted_seconds(r.candidates, r.draws, x);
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
        candidate,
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

/// The fit's uncertainty by the jackknife over grid points (T_X and T_Y
/// held at their measured values): refit without each point in turn; a
/// statistic's standard error is `√((n−1)/n · Σ (θ_i − θ̄)²)`. Returns the
/// intervals of the fitted costs `[c, T_S, T_A, T_M]` (never below 0, as
/// they are fitted non-negative) and of the model's time at every row.
pub(super) fn jackknife(rows: &[TuneRow], costs: &Costs) -> ([Interval; FITTED], Vec<Interval>) {
    let leave_one_out: Vec<Costs> = if rows.len() > 2 {
        (0..rows.len())
            .map(|i| {
                let others: Vec<TuneRow> = rows
                    .iter()
                    .enumerate()
                    .filter(|&(j, _)| j != i)
                    .map(|(_, r)| r.clone())
                    .collect();
                fit_overheads(&others, costs.candidate, costs.integrand)
            })
            .collect()
    } else {
        Vec::new()
    };
    let interval = |value: f64, statistic: &dyn Fn(&Costs) -> f64| {
        let n = leave_one_out.len() as f64;
        if n < 2.0 {
            return Interval::normal(value, 0.0);
        }
        let thetas: Vec<f64> = leave_one_out.iter().map(statistic).collect();
        let mean = thetas.iter().sum::<f64>() / n;
        let spread = thetas.iter().map(|t| (t - mean).powi(2)).sum::<f64>();
        Interval::normal(value, ((n - 1.0) / n * spread).sqrt())
    };
    let fitted = [0, 1, 2, 3].map(|i| {
        let mut interval = interval(costs.fitted[i], &|c: &Costs| c.fitted[i]);
        interval.low = interval.low.max(0.0);
        interval
    });
    let model_seconds = rows
        .iter()
        .map(|row| {
            let (m, k) = (row.candidates, row.draws);
            interval(model(m, k, costs), &|c: &Costs| model(m, k, c))
        })
        .collect();
    (fitted, model_seconds)
}
