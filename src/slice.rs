//! The two-pass path for a short slice of weights in memory: its
//! compensated sum, then the indices that given uniforms select.
//!
//! [`Reservoir::extend_with`](crate::Reservoir::extend_with) and
//! [`MultiReservoir::extend_with`](crate::MultiReservoir::extend_with) take
//! it for a slice into a reservoir that holds no weight yet: one pass sums
//! the slice as the streaming path would, a second finds the index whose
//! interval of running sums holds `u · Σ` for each slot's uniform `u`, so
//! that index i has probability `w_i / Σ` in every slot, independently.

use core::ops::ControlFlow;

use crate::error::is_valid_weight;
use crate::float::product_exceeds;
use crate::sum::{LIMIT, Walk, WeightSum, walk};
use crate::weight::Weight;

/// One reservoir's slices up to this length go through the two-pass path:
/// with one random number for the choice instead of one per acceptance
/// (about `ln M`), it is faster than the jump rule while a second pass over
/// the slice costs less than the acceptances it saves. Chosen by
/// measurement (`ris compare`).
pub(crate) const SCAN_LIMIT: usize = 512;

/// K ≥ 2 slots take the two-pass path for slices up to this length per
/// slot: the streaming path's crossings, about `K ln(M/K)`, each cost a
/// count, slot indices and a fresh threshold, so the second pass pays for
/// itself over longer slices as K grows. Chosen by measurement
/// (`ris compare`: at M = 10⁴ and K = 16 the two-pass path takes 0.7 of the
/// streaming path's time, at M = 10⁶ the streaming path wins).
pub(crate) const SCAN_PER_DRAW: usize = 1024;

/// Below this length the jump rule's few acceptances cost less than the
/// two-pass path's random numbers.
pub(crate) const SCAN_MIN: usize = 2;

/// Whether a slice of `len` weights into `draws` slots whose scaled sum is
/// `scaled` takes the two-pass path: at most [`SCAN_LIMIT`] weights for one
/// slot or [`SCAN_PER_DRAW`] per slot for more, and no weight yet (into a
/// reservoir that holds weight, the acceptances are few, about
/// `Σ_slice/Σw` per slot, and the streaming path wins).
#[inline]
pub(crate) fn two_pass(len: usize, draws: usize, scaled: f64) -> bool {
    let limit = if draws == 1 {
        SCAN_LIMIT
    } else {
        SCAN_PER_DRAW.saturating_mul(draws)
    };
    (SCAN_MIN..=limit).contains(&len) && scaled == 0.0
}

/// The compensated sum of a slice of weights (invalid ones as 0) and the
/// number of invalid ones: whole blocks of [`BLOCK`](crate::sum::BLOCK) at
/// once where valid, the rest weight by weight ([`walk`]). It is the one
/// procedure whose running sums [`select_sorted`] retraces. `None` when
/// the sum would pass [`LIMIT`] and need rescaling.
pub(crate) fn slice_sum<W: Weight>(weights: &[W]) -> Option<(WeightSum, u64)> {
    let mut pass = SliceSum {
        sum: WeightSum::ZERO,
        invalid: 0,
    };
    walk(&mut pass, weights)
        .is_continue()
        .then_some((pass.sum, pass.invalid))
}

/// The pass of [`slice_sum`].
struct SliceSum {
    sum: WeightSum,
    invalid: u64,
}

impl<W: Weight> Walk<W> for SliceSum {
    /// The sum passed [`LIMIT`].
    type Stop = ();

    #[inline(always)]
    fn whole(&mut self, total: f64) -> bool {
        let next = self.sum.plus(total);
        // Refused only when the block's sum passes LIMIT: `each` stops.
        let fits = next.scaled() <= LIMIT;
        if fits {
            self.sum = next;
        }
        fits
    }

    #[inline(always)]
    fn each(&mut self, _: usize, weights: &[W], total: Option<f64>) -> ControlFlow<()> {
        if total.is_some() {
            return ControlFlow::Break(());
        }
        for w in weights {
            let w = w.to_f64();
            if is_valid_weight(w) {
                self.sum = self.sum.plus(w);
            } else {
                self.invalid += 1;
            }
        }
        if self.sum.scaled() <= LIMIT {
            ControlFlow::Continue(())
        } else {
            ControlFlow::Break(())
        }
    }
}

/// For each of `n` uniforms `u(t) ∈ (0, 1]`, `t < n`, in ascending order,
/// the index whose interval of [`slice_sum`]'s running sums holds
/// `u(t) · Σ` (`total` that sum), reported as `chosen(t, index)` in the
/// order of `t`.
///
/// An index is the first running sum `q` with `u · Σ ≤ q`, decided
/// exactly. Inside a valid block, reached when `u · Σ` is at most the
/// block's end, the running sums are `start + partial`, and the block's
/// last positive weight takes what rounding leaves short of the end; so a
/// zero weight's interval is empty and index i has probability `w_i / Σ`
/// up to the rounding of the sums. The running sums never decrease, so one
/// pass serves all the uniforms, and each gets the index it would get
/// alone.
#[inline]
pub(crate) fn select_sorted<W: Weight, U: Fn(usize) -> f64, C: FnMut(usize, usize)>(
    weights: &[W],
    total: f64,
    (n, u): (usize, U),
    chosen: C,
) {
    debug_assert!((1..n).all(|t| u(t - 1) <= u(t)));
    if n == 0 {
        return;
    }
    let mut pass = Select {
        sum: WeightSum::ZERO,
        start: 0.0,
        t: 0,
        n,
        total,
        u,
        chosen,
    };
    if walk(&mut pass, weights).is_break() {
        return;
    }
    let Select { t, mut chosen, .. } = pass;
    // u·Σ ≤ Σ, the last running sum: unreachable, but the last positive
    // weight is the safe answer.
    debug_assert!(false, "u·Σ lies beyond Σ");
    let last = crate::cdf::last_positive(weights).expect("Σ is positive");
    for t in t..n {
        chosen(t, last);
    }
}

/// The pass of [`select_sorted`]: the running sum of [`slice_sum`], the
/// next uniform `t` of `n`, and where the choices go.
struct Select<U, C> {
    sum: WeightSum,
    /// The running sum before the block [`whole`](Walk::whole) last saw.
    start: f64,
    t: usize,
    n: usize,
    total: f64,
    u: U,
    chosen: C,
}

impl<U: Fn(usize) -> f64, C: FnMut(usize, usize)> Select<U, C> {
    /// Whether `u(t)·Σ > q` exactly: uniform t's index lies past q.
    #[inline(always)]
    fn beyond(&self, t: usize, q: f64) -> bool {
        product_exceeds(self.total, (self.u)(t), q)
    }

    /// Gives `index` to every uniform from `t` on that ends at running sum
    /// `q` or before.
    #[inline(always)]
    fn choose_up_to(&mut self, q: f64, index: usize) {
        while self.t < self.n && !self.beyond(self.t, q) {
            (self.chosen)(self.t, index);
            self.t += 1;
        }
    }
}

impl<W: Weight, U: Fn(usize) -> f64, C: FnMut(usize, usize)> Walk<W> for Select<U, C> {
    /// Every uniform has its index.
    type Stop = ();

    /// A block that ends below the next u·Σ is passed whole. Either way
    /// the sum moves to the block's end, which a refused block's `each`
    /// reads, with its start.
    #[inline(always)]
    fn whole(&mut self, total: f64) -> bool {
        self.start = self.sum.scaled();
        self.sum = self.sum.plus(total);
        self.beyond(self.t, self.sum.scaled())
    }

    #[inline(always)]
    fn each(&mut self, first: usize, weights: &[W], total: Option<f64>) -> ControlFlow<()> {
        if total.is_some() {
            // Some uniforms end in this block, whose total is positive (u·Σ
            // > 0 and u·Σ exceeded the running sum before it): its running
            // sums are `start + partial`, and its last positive weight
            // takes what rounding leaves short of the end, as `slice_sum`
            // added the block at once.
            let start = self.start;
            let mut partial = 0.0;
            let mut last = 0;
            for (j, w) in weights.iter().enumerate() {
                let w = w.to_f64();
                if w > 0.0 {
                    partial += w;
                    last = j;
                    self.choose_up_to(start + partial, first + j);
                }
            }
            self.choose_up_to(self.sum.scaled(), first + last);
        } else {
            // Weight by weight, as `slice_sum` adds them: the first positive
            // weight whose running sum reaches u·Σ.
            for (j, w) in weights.iter().enumerate() {
                let w = w.to_f64();
                if is_valid_weight(w) {
                    self.sum = self.sum.plus(w);
                    if w > 0.0 {
                        self.choose_up_to(self.sum.scaled(), first + j);
                    }
                    if self.t == self.n {
                        break;
                    }
                }
            }
        }
        if self.t == self.n {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sum::BLOCK;

    /// The rounding slack of a block: its running sums `start + partial`
    /// stop short of its end (the block sum adds in another order), and a
    /// uniform in the slack goes to the block's last positive weight, at
    /// its index in the slice.
    #[test]
    fn the_slack_of_a_block_goes_to_its_last_positive_weight() {
        // A block of zeros, then 1 and fifteen 1e-16: added one by one the
        // 1e-16 are lost (1 + 1e-16 rounds to 1), while the block sum keeps
        // them (eight lanes of pairs), so the end lies above 1.
        let mut weights = vec![0.0; BLOCK];
        weights.push(1.0);
        weights.extend([1e-16; BLOCK - 1]);
        let (sum, invalid) = slice_sum(&weights).expect("a small sum");
        let total = sum.scaled();
        assert_eq!(invalid, 0);
        assert!(total > 1.0, "{total}");
        let chosen = |u: f64| {
            let mut index = None;
            select_sorted(&weights, total, (1, |_| u), |_, i| index = Some(i));
            index.expect("every uniform gets an index")
        };
        // u·Σ at most 1: the weight 1 reaches it.
        assert_eq!(chosen(1.0 / total), BLOCK);
        // u·Σ in the slack above 1: the last positive weight of the block.
        assert_eq!(chosen(1.0), 2 * BLOCK - 1);
    }
}
