//! The tuner's hard budget: every timed section is charged to it, and a
//! section is run only if its predicted time fits what is left.

use super::clock::{Stopwatch, Work};

/// The stopwatch with the seconds it has charged against the budget.
pub(super) struct Budget<'a, S> {
    stopwatch: &'a mut S,
    limit: f64,
    spent: f64,
}

impl<'a, S: Stopwatch> Budget<'a, S> {
    /// A budget of `limit` seconds read on `stopwatch`.
    pub(super) fn new(stopwatch: &'a mut S, limit: f64) -> Self {
        Budget {
            stopwatch,
            limit,
            spent: 0.0,
        }
    }

    /// Runs `section`, returning its seconds, which are charged.
    pub(super) fn time(&mut self, section: impl FnOnce() -> Work) -> f64 {
        self.stopwatch.start();
        let work = section();
        let seconds = self.stopwatch.seconds(work);
        self.spent += seconds;
        seconds
    }

    /// Seconds charged so far.
    pub(super) fn spent(&self) -> f64 {
        self.spent
    }

    /// Seconds left of the limit, 0 once it is spent.
    pub(super) fn left(&self) -> f64 {
        (self.limit - self.spent).max(0.0)
    }
}

/// A prediction of the seconds per estimate at (M, K) from timings
/// `(m', k', t')` already made: the cost of an estimate grows at most in
/// proportion to M and to K (`t = c + a·M + b·K` with c, a, b ≥ 0), so
/// `t(M, K) ≤ t' · max(M/m', K/k', 1)`, and the least of these bounds is
/// taken. `None` with no timing yet.
pub(super) fn predict(known: &[(usize, usize, f64)], (m, k): (usize, usize)) -> Option<f64> {
    known
        .iter()
        .map(|&(m0, k0, t)| t * (m as f64 / m0 as f64).max(k as f64 / k0 as f64).max(1.0))
        .min_by(f64::total_cmp)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tune::CostModel;

    #[test]
    fn charges_every_section_and_never_goes_below_zero() {
        let mut clock = CostModel {
            candidate: 1.0,
            integrand: 0.0,
        };
        let mut budget = Budget::new(&mut clock, 5.0);
        let work = |candidates| Work {
            candidates,
            ..Work::default()
        };
        assert_eq!(budget.time(|| work(3)), 3.0);
        assert_eq!((budget.spent(), budget.left()), (3.0, 2.0));
        budget.time(|| work(4));
        assert_eq!((budget.spent(), budget.left()), (7.0, 0.0));
    }

    #[test]
    fn predicts_from_the_tightest_bound() {
        assert_eq!(predict(&[], (1, 1)), None);
        let known = [(1, 1, 1.0), (8, 1, 4.0)];
        // From (8, 1): 4 · 16/8 = 8; from (1, 1): 1 · 16 = 16.
        assert_eq!(predict(&known, (16, 1)), Some(8.0));
        // From (1, 1): 1 · 2 = 2; from (8, 1): 4.
        assert_eq!(predict(&known, (2, 2)), Some(2.0));
    }
}
