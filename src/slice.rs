//! The two-pass path for a short slice of weights in memory: its
//! compensated sum, then the indices that given uniforms select.
//!
//! [`Reservoir::extend_with`](crate::Reservoir::extend_with) and
//! [`MultiReservoir::extend_with`](crate::MultiReservoir::extend_with) take
//! it for a slice into a reservoir that holds no weight yet: one pass sums
//! the slice as the streaming path would, a second finds the index whose
//! interval of running sums holds `u · Σ` for each slot's uniform `u`, so
//! that index i has probability `w_i / Σ` in every slot, independently.

use crate::error::is_valid_weight;
use crate::float::product_exceeds;
use crate::sum::{BLOCK, LIMIT, WeightSum, block_sum};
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
/// number of invalid ones: whole blocks of [`BLOCK`] at once where valid,
/// the rest weight by weight. It is the one procedure whose running sums
/// [`select_sorted`] retraces. `None` when the sum would pass [`LIMIT`]
/// and need rescaling.
pub(crate) fn slice_sum<W: Weight>(weights: &[W]) -> Option<(WeightSum, u64)> {
    let mut sum = WeightSum::ZERO;
    let mut invalid = 0;
    let mut add = |sum: &mut WeightSum, w: f64| {
        if is_valid_weight(w) {
            *sum = sum.plus(w);
        } else {
            invalid += 1;
        }
    };
    let blocks = weights.chunks_exact(BLOCK);
    let tail = blocks.remainder();
    for block in blocks {
        let block: &[W; BLOCK] = block.try_into().expect("chunks_exact gives whole blocks");
        let total = block_sum(block);
        if total < f64::INFINITY {
            sum = sum.plus(total);
        } else {
            block.iter().for_each(|&w| add(&mut sum, w.to_f64()));
        }
        if !(sum.scaled() <= LIMIT) {
            return None;
        }
    }
    tail.iter().for_each(|&w| add(&mut sum, w.to_f64()));
    (sum.scaled() <= LIMIT).then_some((sum, invalid))
}

/// The index whose interval of [`slice_sum`]'s running sums holds `u · Σ`,
/// for `u ∈ (0, 1]` and `total` that sum: [`select_sorted`] for one
/// uniform.
#[inline]
pub(crate) fn select_in_slice<W: Weight>(weights: &[W], total: f64, u: f64) -> usize {
    let mut chosen = 0;
    select_sorted(weights, total, (1, |_| u), |_, i| chosen = i);
    chosen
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
pub(crate) fn select_sorted<W: Weight>(
    weights: &[W],
    total: f64,
    (n, u): (usize, impl Fn(usize) -> f64),
    mut chosen: impl FnMut(usize, usize),
) {
    debug_assert!((1..n).all(|t| u(t - 1) <= u(t)));
    // `beyond(t, q)`: u(t)·Σ > q exactly, so its index lies past q.
    let beyond = |t: usize, q: f64| product_exceeds(total, u(t), q);
    let mut t = 0;
    let mut sum = WeightSum::ZERO;
    // Weight by weight, as `slice_sum` adds them: the first positive weight
    // whose running sum reaches u·Σ. Returns whether every uniform is done.
    #[inline(always)]
    fn one_by_one<C: FnMut(usize, usize), W: Weight>(
        (sum, t, chosen): (&mut WeightSum, &mut usize, &mut C),
        beyond: impl Fn(usize, f64) -> bool,
        n: usize,
        first: usize,
        weights: &[W],
    ) -> bool {
        for (j, w) in weights.iter().enumerate() {
            let w = w.to_f64();
            if is_valid_weight(w) {
                *sum = sum.plus(w);
                while w > 0.0 && *t < n && !beyond(*t, sum.scaled()) {
                    chosen(*t, first + j);
                    *t += 1;
                }
                if *t == n {
                    return true;
                }
            }
        }
        false
    }
    if n == 0 {
        return;
    }
    let blocks = weights.chunks_exact(BLOCK);
    let tail = blocks.remainder();
    for (b, block) in blocks.enumerate() {
        let block: &[W; BLOCK] = block.try_into().expect("chunks_exact gives whole blocks");
        let block_total = block_sum(block);
        if !(block_total < f64::INFINITY) {
            if one_by_one((&mut sum, &mut t, &mut chosen), beyond, n, b * BLOCK, block) {
                return;
            }
            continue;
        }
        let start = sum.scaled();
        sum = sum.plus(block_total);
        let end = sum.scaled();
        if beyond(t, end) {
            continue;
        }
        // Some uniforms end in this block, whose total is positive (u·Σ > 0
        // and u·Σ exceeded the running sum before it).
        let mut partial = 0.0;
        let mut last = 0;
        for (j, w) in block.iter().enumerate() {
            let w = w.to_f64();
            if w > 0.0 {
                partial += w;
                last = j;
                while t < n && !beyond(t, start + partial) {
                    chosen(t, b * BLOCK + j);
                    t += 1;
                }
            }
        }
        while t < n && !beyond(t, end) {
            chosen(t, b * BLOCK + last);
            t += 1;
        }
        if t == n {
            return;
        }
    }
    let first = weights.len() - tail.len();
    if one_by_one((&mut sum, &mut t, &mut chosen), beyond, n, first, tail) {
        return;
    }
    // u·Σ ≤ Σ, the last running sum: unreachable, but the last positive
    // weight is the safe answer.
    debug_assert!(false, "u·Σ lies beyond Σ");
    let last = crate::cdf::last_positive(weights).expect("Σ is positive");
    for t in t..n {
        chosen(t, last);
    }
}
