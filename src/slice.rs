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
use crate::sum::{BLOCK, LIMIT, Walk, WeightSum, walk};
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

/// Slices shorter than this take the prefix path ([`Prefix`]): shorter
/// than one block, so that [`slice_sum`] would add them one by one too and
/// the compensated sum is the same.
pub(crate) const SHORT: usize = BLOCK - 1;

/// The plain running sums of a short slice of valid weights, from which
/// each uniform's index is counted without a branch.
///
/// # Algorithm
///
/// One pass stores the running sums `s_i = fl(s_{i−1} + w_i)` and keeps
/// the compensated sum beside them (the `hi` of Neumaier's sum is `s_i`),
/// so that the sum a reservoir keeps is that of [`slice_sum`]. A uniform
/// `u` then selects the first `i` with `u · s_{n−1} ≤ s_i`, decided
/// exactly: its index is the count of running sums below `fl(u · s_{n−1})`
/// (compares without branches, vectorised), moved past the sums equal to
/// it only when the exact product exceeds them. Index i then has
/// probability `(s_i − s_{i−1}) / s_{n−1}`, a zero weight none. For
/// non-negative weights every plain running sum is within `(n − 1)·ε` of
/// the exact one, relative to the total (Higham 2002, §4.2), so each
/// probability is within `2(n − 1)·ε` of `w_i / Σw`, with n < 16: below
/// 3.4·10⁻¹⁵.
///
/// # Performance
///
/// One add per weight on the dependent chain (the compensation runs beside
/// it), then per uniform one product and 15 compares without a branch:
/// no mispredicted loop exit, where a scan for `u · Σ` has one.
pub(crate) struct Prefix<'a> {
    /// `s_0 … s_{n−1}`; the rest is never read.
    sums: &'a [f64; SHORT],
    /// n.
    len: usize,
    /// The compensated sum, as [`slice_sum`] gives it.
    sum: WeightSum,
    /// Every weight valid, and the sum within [`LIMIT`].
    valid: bool,
}

impl<'a> Prefix<'a> {
    /// The running sums of `weights` (fewer than [`BLOCK`]), written into
    /// the caller's `sums`. Check [`valid`](Self::valid) before using them.
    ///
    /// The sums stay where they are stored, so that each later load is
    /// forwarded from its store: a `Prefix` that owned them would be moved
    /// by 16-byte loads across two 8-byte stores, which wait for both to
    /// retire.
    #[inline(always)]
    pub(crate) fn of<W: Weight>(weights: &[W], sums: &'a mut [f64; SHORT]) -> Prefix<'a> {
        debug_assert!(weights.len() <= SHORT);
        // The largest bit pattern of `w + 0`: every weight is valid when it
        // lies below +inf's (`is_valid_weight`, one compare at the end).
        let mut worst = 0;
        let mut sum = WeightSum::ZERO;
        for (s, w) in sums.iter_mut().zip(weights) {
            let w = w.to_f64();
            worst = worst.max((w + 0.0).to_bits());
            sum = sum.plus(w);
            *s = sum.plain();
        }
        Prefix {
            sums,
            len: weights.len(),
            sum,
            valid: worst < f64::INFINITY.to_bits() && sum.scaled() <= LIMIT,
        }
    }

    /// `false` if a weight is invalid or the sum passes [`LIMIT`]: those
    /// take [`slice_sum`], which counts the invalid ones and rescales.
    #[inline(always)]
    pub(crate) fn valid(&self) -> bool {
        self.valid
    }

    /// The compensated sum of the slice.
    #[inline]
    pub(crate) fn sum(&self) -> WeightSum {
        self.sum
    }

    /// The index that `u ∈ (0, 1]` selects: the first `i` with
    /// `u · s_{n−1} ≤ s_i`, exactly. The sum must be positive.
    #[inline(always)]
    pub(crate) fn select(&self, u: f64) -> usize {
        let total = self.sum.plain();
        let target = u * total;
        // fl(u·Σ) ≠ s orders u·Σ and s (rounding is monotone), so the sums
        // below the target are those below u·Σ, but for one equal to it.
        // Scalar compares: their loads of the sums just stored are
        // forwarded from the stores one by one (a vector load across two
        // stores waits for both to retire; it measured slower for K ≥ 2
        // too).
        let mut index = 0;
        for &s in self.sums.iter().take(self.len) {
            index += usize::from(s < target);
        }
        // u·Σ ≤ Σ = s_{n−1} exactly, so this stops at n − 1 at the latest.
        while self.sums.get(index) == Some(&target) && product_exceeds(total, u, target) {
            index += 1;
        }
        index
    }
}

/// Entries of [`RunningSums`] for `n` weights: one per whole block and
/// one per weight of the tail.
const fn ends_for(n: usize) -> usize {
    n / BLOCK + BLOCK - 1
}

/// Entries of the [`RunningSums`] of the longest one-slot two-pass slice.
pub(crate) const ENDS: usize = ends_for(SCAN_LIMIT);

/// Entries of the [`RunningSums`] of K ≥ 2 slots over up to 1 024 weights.
pub(crate) const ENDS_1024: usize = ends_for(1024);

/// Entries of the smaller [`RunningSums`], for slices of up to 64 weights,
/// whose buffer costs less to zero.
pub(crate) const ENDS_64: usize = ends_for(64);

/// The running sums that [`slice_sum`] passes through, kept for one
/// uniform: the sum after each whole block, and after each weight of the
/// tail, when every weight is valid.
///
/// # Algorithm
///
/// The index of `u` is that of [`select_sorted`] with the one uniform,
/// found by counts instead of a scan: the count of kept sums below
/// `fl(u · Σ)` (each sum raised to the largest before it, so that the
/// count is the first sum reaching it even where Neumaier's rounded
/// `hi + lo` could step down) names the block or tail weight that holds
/// `u · Σ`, moved past sums equal to it only when the exact product
/// exceeds them; inside a block, the count of `start + partial` below it,
/// with what rounding leaves short of the block's end to its last positive
/// weight. The same sums, the same exact compares: the same index.
///
/// # Performance
///
/// Pass one as [`slice_sum`], plus one store per block. Pass two reads
/// the kept sums and one block, without a branch on where `u · Σ` lies:
/// a scan has a mispredicted exit at the block and another inside it.
///
/// `N` entries serve `(N + 1 − BLOCK) · BLOCK` weights; a shorter slice
/// takes a smaller `N` (see [`ends_for`]), whose buffer costs less to set
/// up.
pub(crate) struct RunningSums<const N: usize> {
    ends: [f64; N],
    /// Entries used: `blocks`, then the tail's.
    len: usize,
    blocks: usize,
    sum: WeightSum,
}

impl<const N: usize> RunningSums<N> {
    /// The most weights that `N` entries serve.
    pub(crate) const CAPACITY: usize = (N + 1 - BLOCK) * BLOCK;

    /// No sums yet; [`fill`](Self::fill) writes them in place. A function,
    /// not a constant: a constant's buffer was copied from read-only data
    /// by a call to `memcpy` on every slice, where zeroing it is a few
    /// vector stores.
    #[inline(always)]
    pub(crate) fn empty() -> RunningSums<N> {
        RunningSums {
            ends: [0.0; N],
            len: 0,
            blocks: 0,
            sum: WeightSum::ZERO,
        }
    }

    /// Writes the running sums of `weights` (at most [`CAPACITY`](Self::CAPACITY)) into
    /// an [`empty`](Self::empty) value; `false` if a weight is invalid or
    /// the sum passes [`LIMIT`]: those go to [`slice_sum`].
    #[inline(always)]
    pub(crate) fn fill<W: Weight>(&mut self, weights: &[W]) -> bool {
        debug_assert!(weights.len() <= Self::CAPACITY && self.len == 0);
        let mut pass = Filling {
            ends: &mut self.ends,
            len: self.len,
            blocks: self.blocks,
            sum: self.sum,
        };
        let filled = walk(&mut pass, weights).is_continue();
        (self.len, self.blocks, self.sum) = (pass.len, pass.blocks, pass.sum);
        filled
    }

    /// The compensated sum, as [`slice_sum`] gives it.
    #[inline(always)]
    pub(crate) fn sum(&self) -> WeightSum {
        self.sum
    }

    /// The index that `u ∈ (0, 1]` selects, as [`select_sorted`] would
    /// give it. The sum must be positive.
    #[inline(always)]
    pub(crate) fn select<W: Weight>(&self, weights: &[W], u: f64) -> usize {
        let (total, target) = self.target(u);
        let at = self.reached(total, u, target);
        if at >= self.blocks {
            return self.blocks * BLOCK + (at - self.blocks);
        }
        let mut sums = [0.0; BLOCK];
        self.block_sums(weights, at, &mut sums);
        in_block(weights, at, &sums, total, u, target)
    }

    /// As [`select`](Self::select), with the running sums inside every
    /// whole block read from `inner`, as [`inner`](Self::inner) wrote
    /// them: for many uniforms over the same sums, each then costs counts
    /// only, where `select` adds one block's weights in a dependent chain.
    #[inline(always)]
    pub(crate) fn select_in<W: Weight>(
        &self,
        weights: &[W],
        (inner, raised): (&[f64], &[f64; N]),
        u: f64,
    ) -> usize {
        let (total, target) = self.target(u);
        // The count of raised sums below the target, each compare on its
        // own: no chain of maxima as in `reached`.
        let mut at = raised[..self.len]
            .iter()
            .map(|&high| usize::from(high < target))
            .sum::<usize>();
        while raised[..self.len].get(at) == Some(&target) && product_exceeds(total, u, target) {
            at += 1;
        }
        if at >= self.blocks {
            return self.blocks * BLOCK + (at - self.blocks);
        }
        let sums = inner[at * BLOCK..][..BLOCK]
            .try_into()
            .expect("a whole block");
        in_block(weights, at, sums, total, u, target)
    }

    /// The running sums inside each whole block, written into
    /// `inner[..blocks · BLOCK]` (see [`block_sums`](Self::block_sums)),
    /// and each kept sum raised to the largest before it, into `raised`:
    /// what [`select_in`](Self::select_in) reads.
    #[inline(always)]
    pub(crate) fn inner<W: Weight>(&self, weights: &[W], inner: &mut [f64], raised: &mut [f64; N]) {
        let mut high = 0.0;
        for (r, &end) in raised.iter_mut().zip(&self.ends[..self.len]) {
            high = if end > high { end } else { high };
            *r = high;
        }
        for (b, sums) in inner[..self.blocks * BLOCK]
            .chunks_exact_mut(BLOCK)
            .enumerate()
        {
            self.block_sums(weights, b, sums.try_into().expect("a whole block"));
        }
    }

    /// `Σ` and `fl(u · Σ)`.
    #[inline(always)]
    fn target(&self, u: f64) -> (f64, f64) {
        let total = self.sum.scaled();
        (total, total * u)
    }

    /// The kept sum that first reaches `u · Σ`: a whole block's end (its
    /// index is the block's) or a tail weight's (`blocks` and on).
    #[inline(always)]
    fn reached(&self, total: f64, u: f64, target: f64) -> usize {
        let ends = self.ends.iter().take(self.len);
        // The first kept sum reaching u·Σ: the count of those below it,
        // each raised to the largest before it.
        let (mut high, mut at) = (0.0, 0);
        for &end in ends {
            high = if end > high { end } else { high };
            at += usize::from(high < target);
        }
        // The raised sum there is the kept one (it first reaches the
        // target); past a tie, raised again. It reaches Σ ≥ u·Σ by the last.
        let mut high = self.ends.get(at).copied();
        while high == Some(target) && product_exceeds(total, u, target) {
            at += 1;
            high = self.ends.get(at).map(|&end| end.max(target));
        }
        at
    }

    /// The running sums inside whole block `b`: `start + partial`, with
    /// `start` the kept sum before it and `partial` its weights' plain
    /// running sum.
    #[inline(always)]
    fn block_sums<W: Weight>(&self, weights: &[W], b: usize, sums: &mut [f64; BLOCK]) {
        let start = if b == 0 { 0.0 } else { self.ends[b - 1] };
        let mut partial = 0.0;
        for (w, q) in weights[b * BLOCK..][..BLOCK].iter().zip(sums) {
            // Adding ±0 leaves the partial sum as the walk's, which adds
            // the positive weights only.
            partial += w.to_f64();
            *q = start + partial;
        }
    }
}

/// The index inside whole block `b` (its running sums `sums`) that holds
/// `u · Σ`: the count of sums below `target = fl(u · Σ)`, moved past sums
/// equal to it only when the exact product exceeds them, with what
/// rounding leaves short of the block's end to its last positive weight.
#[inline(always)]
fn in_block<W: Weight>(
    weights: &[W],
    b: usize,
    sums: &[f64; BLOCK],
    total: f64,
    u: f64,
    target: f64,
) -> usize {
    let first = b * BLOCK;
    let mut below = sums.iter().map(|&q| usize::from(q < target)).sum::<usize>();
    while sums.get(below) == Some(&target) && product_exceeds(total, u, target) {
        below += 1;
    }
    if below < BLOCK {
        return first + below;
    }
    // Rounding left u·Σ short of the block's end (rare): its last positive
    // weight, which the end's sum reached.
    let block = &weights[first..][..BLOCK];
    first + block.iter().rposition(|w| w.to_f64() > 0.0).unwrap_or(0)
}

/// [`RunningSums::fill`]'s pass: the sums' buffer by reference and the
/// scalar state by value, so that the state stays in registers while the
/// kept sums are stored (stored beside the buffer, each store at a dynamic
/// index might alias the sum and the count, which every block and every
/// tail weight would then load back: a chain through memory).
struct Filling<'a, const N: usize> {
    ends: &'a mut [f64; N],
    len: usize,
    blocks: usize,
    sum: WeightSum,
}

impl<W: Weight, const N: usize> Walk<W> for Filling<'_, N> {
    /// A weight is invalid, or the sum passed [`LIMIT`].
    type Stop = ();

    #[inline(always)]
    fn whole(&mut self, total: f64) -> bool {
        let next = self.sum.plus(total);
        let fits = next.scaled() <= LIMIT;
        if fits {
            self.sum = next;
            self.ends[self.len] = next.scaled();
            self.len += 1;
            self.blocks += 1;
        }
        fits
    }

    #[inline(always)]
    fn each(&mut self, _: usize, weights: &[W], total: Option<f64>) -> ControlFlow<()> {
        // A refused or invalid block (the tail is shorter than a block).
        if total.is_some() || weights.len() == BLOCK {
            return ControlFlow::Break(());
        }
        for w in weights {
            let w = w.to_f64();
            if !is_valid_weight(w) {
                return ControlFlow::Break(());
            }
            self.sum = self.sum.plus(w);
            self.ends[self.len] = self.sum.scaled();
            self.len += 1;
        }
        if self.sum.scaled() <= LIMIT {
            ControlFlow::Continue(())
        } else {
            ControlFlow::Break(())
        }
    }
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

    /// The prefix of `weights`, which must be valid.
    fn prefix<'a>(weights: &[f64], sums: &'a mut [f64; SHORT]) -> Prefix<'a> {
        let prefix = Prefix::of(weights, sums);
        assert!(prefix.valid(), "{weights:?}");
        prefix
    }

    /// The index that [`select_sorted`] gives one uniform.
    fn walked(weights: &[f64], u: f64) -> usize {
        let (sum, _) = slice_sum(weights).expect("a small sum");
        let mut index = None;
        select_sorted(weights, sum.scaled(), (1, |_| u), |_, i| index = Some(i));
        index.expect("every uniform gets an index")
    }

    /// Where no sum rounds (small integers), the prefix's count and the
    /// walk's scan give every uniform the same index, at every boundary
    /// and just on either side of it: the first running sum at or above
    /// `u · Σ`, never a zero weight.
    #[test]
    fn the_prefix_selects_as_the_walk_does() {
        for weights in [
            &[1.0, 2.0][..],
            &[0.0, 3.0, 0.0, 0.0, 1.0, 4.0],
            &[
                5.0, 0.0, 0.0, 7.0, 1.0, 1.0, 2.0, 0.0, 9.0, 3.0, 3.0, 1.0, 0.0, 6.0, 1.0,
            ],
        ] {
            let mut sums = [0.0; SHORT];
            let prefix = prefix(weights, &mut sums);
            let total: f64 = weights.iter().sum();
            assert_eq!(prefix.sum().scaled(), total);
            let mut running = 0.0;
            for (i, &w) in weights.iter().enumerate() {
                running += w;
                let u = running / total;
                for u in [u.next_down(), u, u.next_up()] {
                    if u > 0.0 && u <= 1.0 {
                        let index = prefix.select(u);
                        assert_eq!(index, walked(weights, u), "{weights:?} at u = {u}");
                        assert!(weights[index] > 0.0, "{weights:?} at u = {u}");
                    }
                }
                if w > 0.0 {
                    // The largest uniform with u·Σ ≤ s_i ends in weight i.
                    let mut u = running / total;
                    while product_exceeds(total, u, running) {
                        u = u.next_down();
                    }
                    assert_eq!(prefix.select(u), i, "{weights:?}");
                }
            }
            assert_eq!(
                prefix.select(1.0),
                weights.iter().rposition(|&w| w > 0.0).unwrap()
            );
        }
    }

    /// `fl(u · Σ)` equal to a running sum decides nothing: the exact
    /// product does. With Σ = 3, `u · 3` rounds to 1 = s_0 for the uniform
    /// below 1/3 and for the one above, and only the first lies at or
    /// below s_0.
    #[test]
    fn a_rounded_tie_is_decided_by_the_exact_product() {
        let mut sums = [0.0; SHORT];
        let prefix = prefix(&[1.0, 2.0], &mut sums);
        let below: f64 = 1.0 / 3.0;
        assert!(below * 3.0 == 1.0 && product_exceeds(3.0, below.next_up(), 1.0));
        assert!(below.next_up() * 3.0 == 1.0 && !product_exceeds(3.0, below, 1.0));
        assert_eq!(prefix.select(below), 0);
        assert_eq!(prefix.select(below.next_up()), 1);
        // Past a zero weight's empty interval, equal to the tie too.
        let mut sums = [0.0; SHORT];
        let prefix = self::prefix(&[1.0, 0.0, 2.0], &mut sums);
        assert_eq!(prefix.select(below.next_up()), 2);
    }

    /// The index of `u` by [`RunningSums`], the same with the buffer for
    /// 64 weights where the slice fits it.
    fn counted(weights: &[f64], u: f64) -> usize {
        let mut sums = RunningSums::<ENDS>::empty();
        assert!(sums.fill(weights), "{weights:?}");
        let index = sums.select(weights, u);
        if weights.len() <= RunningSums::<ENDS_64>::CAPACITY {
            let mut small = RunningSums::<ENDS_64>::empty();
            assert!(small.fill(weights), "{weights:?}");
            assert_eq!(small.select(weights, u), index, "{weights:?} at {u}");
        }
        index
    }

    /// Over blocks and tails (2 to 512 weights of small integers, a third
    /// of them 0, so that every sum is exact), the counts of
    /// [`RunningSums`] give every uniform the walk's index: at each running
    /// sum's share of Σ and one step on either side, and at 1.
    #[test]
    fn running_sums_select_as_the_walk_does() {
        let mut state = 7u64;
        for len in [2, 15, 16, 17, 31, 32, 33, 48, 100, 257, 512] {
            let weights: Vec<f64> = (0..len)
                .map(|_| {
                    state = state
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    ((state >> 33) % 12).saturating_sub(4) as f64
                })
                .collect();
            let total: f64 = weights.iter().sum();
            let mut running = 0.0;
            for &w in &weights {
                running += w;
                let u = running / total;
                for u in [u.next_down(), u, u.next_up(), 1.0] {
                    if u > 0.0 && u <= 1.0 {
                        let index = counted(&weights, u);
                        assert_eq!(index, walked(&weights, u), "{len} weights at u = {u}");
                        assert!(weights[index] > 0.0);
                    }
                }
            }
        }
    }

    /// Inside a block the slack that rounding leaves short of its end goes
    /// to its last positive weight, by the counts too.
    #[test]
    fn running_sums_give_the_slack_to_the_last_positive_weight() {
        let mut weights = vec![0.0; BLOCK];
        weights.push(1.0);
        weights.extend([1e-16; BLOCK - 1]);
        let total = slice_sum(&weights).expect("a small sum").0.scaled();
        assert_eq!(counted(&weights, 1.0 / total), BLOCK);
        assert_eq!(counted(&weights, 1.0), 2 * BLOCK - 1);
        // The block's last weight 0: the slack goes to the one before.
        weights[2 * BLOCK - 1] = 0.0;
        weights.push(0.0);
        let total = slice_sum(&weights).expect("a small sum").0.scaled();
        assert!(total > 1.0, "{total}");
        assert_eq!(counted(&weights, 1.0), 2 * BLOCK - 2);
        assert_eq!(walked(&weights, 1.0), 2 * BLOCK - 2);
        // A rounded tie at a block's end: Σ = 3 over three blocks of 1.
        let weights = [[1.0 / 16.0; BLOCK]; 3].concat();
        let below: f64 = 1.0 / 3.0;
        assert_eq!(counted(&weights, below), BLOCK - 1);
        assert_eq!(counted(&weights, below.next_up()), BLOCK);
        assert_eq!(walked(&weights, below.next_up()), BLOCK);
    }

    /// Invalid weights, in a block or the tail, and sums past [`LIMIT`]
    /// are left to [`slice_sum`].
    #[test]
    fn running_sums_take_valid_weights_whose_sum_fits() {
        for at in [3, BLOCK + 2] {
            let mut weights = vec![1.0; BLOCK + 4];
            weights[at] = f64::NAN;
            assert!(!{ RunningSums::<ENDS>::empty() }.fill(&weights), "{at}");
        }
        assert!(!{ RunningSums::<ENDS>::empty() }.fill(&[LIMIT; BLOCK + 1]));
        assert!(!{ RunningSums::<ENDS>::empty() }.fill(&[f64::MAX; BLOCK]));
        assert!({ RunningSums::<ENDS>::empty() }.fill(&[1.0; 2 * BLOCK + 3]));
    }

    /// A slice with an invalid weight, or whose sum passes [`LIMIT`], is
    /// left to [`slice_sum`]; −0 is a valid weight.
    #[test]
    fn the_prefix_takes_valid_weights_whose_sum_fits() {
        for bad in [f64::NAN, -1.0, f64::INFINITY, -f64::MIN_POSITIVE] {
            assert!(
                !Prefix::of(&[1.0, bad, 2.0], &mut [0.0; SHORT]).valid(),
                "{bad}"
            );
        }
        assert!(!Prefix::of(&[LIMIT, LIMIT], &mut [0.0; SHORT]).valid());
        assert!(Prefix::of(&[LIMIT, 0.0], &mut [0.0; SHORT]).valid());
        let mut sums = [0.0; SHORT];
        let prefix = prefix(&[-0.0, 2.0], &mut sums);
        assert_eq!((prefix.sum().scaled(), prefix.select(1e-300)), (2.0, 1));
    }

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
