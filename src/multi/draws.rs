//! The one selection engine: K reservoirs that share one stream, over any
//! slot storage, with K = 1 the single [`Reservoir`](crate::Reservoir).

use alloc::vec::Vec;
use core::convert::Infallible;
use core::ops::ControlFlow;

use rand::Rng;

use super::coins::{coin, coin_mask};
use super::short::by_sums;
use super::threshold::{Crossing, Threshold, direct, within_limit};
use crate::error::is_valid_weight;
use crate::float::{product_exceeds, scaled_quotient};
use crate::slice::{ENDS, ENDS_64, ENDS_1024, Prefix, RunningSums, SHORT, slice_sum, two_pass};
#[cfg(feature = "serde")]
use crate::stored::draws::Next;
use crate::sum::{BLOCK, LIMIT, Walk, WeightSum, walk};
use crate::weight::Weight;

/// One draw of the engine: what it holds (`P`), the weight of its sample
/// as pushed, and its entry of the slot permutation (`O`).
///
/// [`MultiReservoir`](crate::MultiReservoir) keeps its samples in the
/// slots ([`Slot`]: `P = Option<T>`, `O = usize`). The one draw of a
/// [`Reservoir`](crate::Reservoir) keeps nothing but the weight (`P` and
/// `O` are `()`): it needs no permutation, and it builds its sample itself
/// once the engine says the candidate was taken, so that its samples need
/// not be `Clone`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Cell<P, O> {
    pub(crate) sample: P,
    pub(crate) weight: f64,
    /// This slot's entry of a permutation of the slot indices, kept from
    /// crossing to crossing, from which the partial Fisher–Yates draws the
    /// slots to replace.
    pub(crate) order: O,
}

/// A slot of a multi-draw reservoir: its sample, if any, and its weight.
pub(crate) type Slot<T> = Cell<Option<T>, usize>;

impl<T> Slot<T> {
    pub(crate) const EMPTY: Slot<T> = Cell {
        sample: None,
        weight: 0.0,
        order: 0,
    };
}

impl Cell<(), ()> {
    /// The one draw of a [`Reservoir`](crate::Reservoir): only its weight.
    pub(crate) const ONE: Cell<(), ()> = Cell {
        sample: (),
        weight: 0.0,
        order: (),
    };
}

/// An entry of the slot permutation: the index itself, or nothing for one
/// slot, which never needs a permutation.
pub(crate) trait Order: Copy {
    /// The entry of slot `i` in the identity permutation.
    fn of(i: usize) -> Self;
    /// The slot index this entry names.
    fn index(self) -> usize;
}

impl Order for usize {
    #[inline(always)]
    fn of(i: usize) -> Self {
        i
    }
    #[inline(always)]
    fn index(self) -> usize {
        self
    }
}

impl Order for () {
    #[inline(always)]
    fn of(_: usize) -> Self {}
    #[inline(always)]
    fn index(self) -> usize {
        0
    }
}

/// The slot storage of the engine: an array of cells, a `Vec` of them, or
/// a borrowed slice.
pub(crate) trait Cells {
    /// What a slot holds.
    type Sample: Clone;
    /// A slot's entry of the permutation.
    type Order: Order;
    /// The cells, in slot order.
    fn cells(&mut self) -> &mut [Cell<Self::Sample, Self::Order>];
}

impl<P: Clone, O: Order, const K: usize> Cells for [Cell<P, O>; K] {
    type Sample = P;
    type Order = O;
    #[inline(always)]
    fn cells(&mut self) -> &mut [Cell<P, O>] {
        self
    }
}

impl<P: Clone, O: Order> Cells for Vec<Cell<P, O>> {
    type Sample = P;
    type Order = O;
    #[inline(always)]
    fn cells(&mut self) -> &mut [Cell<P, O>] {
        self
    }
}

impl<P: Clone, O: Order> Cells for &mut [Cell<P, O>] {
    type Sample = P;
    type Order = O;
    #[inline(always)]
    fn cells(&mut self) -> &mut [Cell<P, O>] {
        self
    }
}

/// The state of K reservoirs that share one stream, over any slot storage:
/// an array for [`MultiReservoir`](crate::MultiReservoir) (one cell for
/// [`Reservoir`](crate::Reservoir)), a `Vec` for
/// [`DynMultiReservoir`](crate::DynMultiReservoir) and for an estimator
/// whose K is known only at run time.
///
/// Every decision is made here, whatever K is: the running sum, the one
/// threshold and its crossings (for K = 1 the jump rule of
/// [`Reservoir`](crate::Reservoir), whose root is the uniform itself), the
/// direct coins of the first 2·min(K, 64) candidates (K ≥ 2), the two-pass path of
/// short slices, merges and the caller-uniform decisions of one slot.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Draws<S> {
    pub(crate) slots: S,
    pub(crate) sum: WeightSum,
    pub(super) threshold: Threshold,
    pub(crate) candidates: u64,
    pub(crate) invalid: u64,
}

impl<S> Draws<S> {
    pub(crate) const fn with_slots(slots: S) -> Self {
        Draws {
            slots,
            sum: WeightSum::ZERO,
            threshold: Threshold::START,
            candidates: 0,
            invalid: 0,
        }
    }
}

impl<S: Cells> Draws<S> {
    /// Offers a candidate of weight `weight` to every slot; `make` builds
    /// what a slot holds, once, if some slot takes it. Returns whether one
    /// did.
    #[inline(always)]
    pub(crate) fn push_by<F, W, R>(&mut self, make: F, weight: W, rng: &mut R) -> bool
    where
        F: FnOnce() -> S::Sample,
        W: Weight,
        R: Rng + ?Sized,
    {
        self.offer::<true, F, W, R>(make, weight, rng)
    }

    /// [`push_by`](Self::push_by), with one slot's crossing inlined when
    /// `INLINE`: in a loop of pushes it saves a call at about `ln M` of
    /// the M pushes; in [`extend_by`](Self::extend_by), where most weights
    /// pass in whole blocks, its code would crowd the block loop's
    /// registers.
    #[inline(always)]
    fn offer<const INLINE: bool, F, W, R>(&mut self, make: F, weight: W, rng: &mut R) -> bool
    where
        F: FnOnce() -> S::Sample,
        W: Weight,
        R: Rng + ?Sized,
    {
        let weight = weight.to_f64();
        self.candidates += 1;
        if !is_valid_weight(weight) {
            self.invalid += 1;
            return false;
        }
        let next = self.sum.plus(weight * self.sum.scale());
        // One compare against the one threshold's bound, whatever K is:
        // below it nothing crosses and nothing needs rescaling. A zero
        // weight leaves the sum unchanged and never passes it.
        if self.threshold.reached(next.scaled()) {
            let slots = self.slots.cells();
            let k = slots.len();
            if k > 1 && self.threshold.is_direct() && k <= 64 && !(next.scaled() > LIMIT) {
                // The direct phase, inline so that K is known where it is.
                let running = next.scaled();
                let w = weight * next.scale();
                self.sum = next;
                if !(w > 0.0) {
                    return false;
                }
                let taken = direct(slots, w, running, make, weight, rng);
                self.threshold = Threshold::after(self.candidates, running, k, rng);
                return taken;
            }
            // The sum and threshold go by value and only the slots by
            // reference, so the hot fields can stay in registers. One slot
            // crosses about ln M times in M pushes, often enough at small M
            // that its crossing is inlined into the loop (an out-of-line
            // call would force the state out of registers on every push);
            // K ≥ 2 slots cross out of line.
            let crossing = Crossing {
                slots,
                sum: self.sum,
                next,
                threshold: self.threshold,
                make,
                weight,
                seen: self.candidates,
            };
            let (sum, threshold, taken) = if INLINE && k == 1 {
                crossing.decide(rng)
            } else {
                crossing.decide_cold(rng)
            };
            self.sum = sum;
            self.threshold = threshold;
            return taken;
        }
        self.sum = next;
        false
    }

    /// Pushes every weight of `weights` in order, building what a slot
    /// holds of index `i` by `make(i)` whenever some slot takes it; whole
    /// blocks that cannot reach the threshold are summed at once and
    /// skipped ([`walk`]). A short slice into draws that hold no weight yet
    /// takes the two-pass path instead. Returns whether some slot took a
    /// candidate.
    #[inline]
    pub(crate) fn extend_by<F, W, R>(&mut self, weights: &[W], make: F, rng: &mut R) -> bool
    where
        F: FnMut(usize) -> S::Sample,
        W: Weight,
        R: Rng + ?Sized,
    {
        // One weight is one push (the streaming pass would offer it the
        // same way), inline as a push is, without the pass's setup.
        if let [weight] = weights {
            let mut make = make;
            return self.offer::<true, _, _, _>(|| make(0), *weight, rng);
        }
        // A slice shorter than a block into draws that hold no weight yet,
        // inline too: its two passes cost about what a call does.
        let k = self.slots.cells().len();
        if k <= 64 && weights.len() <= SHORT && two_pass(weights.len(), k, self.sum.scaled()) {
            let mut sums = [0.0; SHORT];
            let prefix = Prefix::of(weights, &mut sums);
            if prefix.valid() {
                self.candidates += weights.len() as u64;
                return self.extend_by_prefix(weights, &prefix, make, rng);
            }
        }
        self.extend_many(weights, make, rng)
    }

    /// [`extend_by`](Self::extend_by) of two weights or more.
    #[inline(never)]
    fn extend_many<F, W, R>(&mut self, weights: &[W], mut make: F, rng: &mut R) -> bool
    where
        F: FnMut(usize) -> S::Sample,
        W: Weight,
        R: Rng + ?Sized,
    {
        let k = self.slots.cells().len();
        let two_pass = k <= 64 && two_pass(weights.len(), k, self.sum.scaled());
        if two_pass && k == 1 {
            // The sums' buffer is zeroed on every call: a small one where
            // the slice fits it.
            let taken = if weights.len() <= RunningSums::<ENDS_64>::CAPACITY {
                self.one_slot_by_sums::<ENDS_64, _, _, _>(weights, &mut make, rng)
            } else {
                self.one_slot_by_sums::<ENDS, _, _, _>(weights, &mut make, rng)
            };
            if let Some(taken) = taken {
                return taken;
            }
        }
        if two_pass && by_sums(weights.len(), k) {
            // The running sums inside the blocks, in the smallest buffer
            // that fits the slice (it is zeroed on every call).
            let taken = if weights.len() <= RunningSums::<ENDS_64>::CAPACITY {
                let mut inner = [0.0; RunningSums::<ENDS_64>::CAPACITY];
                self.many_slots_by_sums::<ENDS_64, _, _, _>(weights, &mut inner, &mut make, rng)
            } else if weights.len() <= RunningSums::<ENDS>::CAPACITY {
                let mut inner = [0.0; RunningSums::<ENDS>::CAPACITY];
                self.many_slots_by_sums::<ENDS, _, _, _>(weights, &mut inner, &mut make, rng)
            } else {
                let mut inner = [0.0; RunningSums::<ENDS_1024>::CAPACITY];
                self.many_slots_by_sums::<ENDS_1024, _, _, _>(weights, &mut inner, &mut make, rng)
            };
            if let Some(taken) = taken {
                return taken;
            }
        }
        if two_pass && let Some((part, invalid)) = slice_sum(weights) {
            self.candidates += weights.len() as u64;
            self.invalid += invalid;
            return self.extend_by_scan(weights, part, make, rng);
        }
        self.extend_streaming(weights, make, rng)
    }

    /// The streaming path of [`extend_by`](Self::extend_by), out of line so
    /// that the two-pass path's code does not crowd its loop's registers.
    ///
    /// It runs on a view of the draws whose scalar state is a local copy,
    /// written back at the end: the slots are then the only memory that a
    /// crossing touches, so the running sum and the threshold stay in
    /// registers across the whole loop.
    #[inline(never)]
    fn extend_streaming<F, W, R>(&mut self, weights: &[W], make: F, rng: &mut R) -> bool
    where
        F: FnMut(usize) -> S::Sample,
        W: Weight,
        R: Rng + ?Sized,
    {
        let mut view = Draws {
            slots: self.slots.cells(),
            sum: self.sum,
            threshold: self.threshold,
            candidates: self.candidates,
            invalid: self.invalid,
        };
        let mut make = make;
        let mut pass = Streaming {
            draws: &mut view,
            make: &mut make,
            rng,
            any: false,
        };
        let ControlFlow::Continue(()) = walk(&mut pass, weights);
        let any = pass.any;
        let Draws {
            sum,
            threshold,
            candidates,
            invalid,
            ..
        } = view;
        (self.sum, self.threshold) = (sum, threshold);
        (self.candidates, self.invalid) = (candidates, invalid);
        any
    }

    /// Merges the draws of a disjoint stream: each slot independently keeps
    /// the other side's sample with probability `Σw_other / Σw` (decided
    /// exactly), and a fresh threshold is drawn from the merged sum. The
    /// inputs' thresholds are dropped: given the slots, the law of what
    /// follows depends on the merged sum only. Returns whether some slot
    /// took the other side's.
    pub(crate) fn merge<R>(&mut self, other: Draws<S>, rng: &mut R) -> bool
    where
        S: IntoIterator<Item = Cell<S::Sample, S::Order>>,
        R: Rng + ?Sized,
    {
        self.candidates += other.candidates;
        self.invalid += other.invalid;
        self.sum.absorb(other.sum);
        let theirs = self.sum.scaled_in(&other.sum);
        let total = self.sum.scaled();
        if !(total > 0.0) {
            return false;
        }
        // Each slot's coin: u · total ≤ Σw_other, exactly.
        let theirs = theirs.min(total);
        let slots = self.slots.cells();
        let k = slots.len();
        let mut other = other.slots.into_iter();
        let mut any = false;
        for (c, chunk) in slots.chunks_mut(64).enumerate() {
            // One slot's coin is one uniform: the lanes of `coin_mask` save
            // words only when slots share them.
            let mask = if k == 1 {
                u64::from(coin(theirs, total, rng))
            } else {
                coin_mask(chunk.len(), theirs, total, rng)
            };
            any |= mask != 0;
            for (i, (slot, their)) in chunk.iter_mut().zip(other.by_ref()).enumerate() {
                if mask >> i & 1 == 1 {
                    slot.sample = their.sample;
                    slot.weight = their.weight;
                }
                slot.order = S::Order::of(64 * c + i);
            }
        }
        self.threshold = Threshold::draw(total, k, rng);
        any
    }

    /// `W = Σw / (M · g(y))`, or 0 without samples or a positive target.
    pub(crate) fn contribution_weight(&self, target_at_sample: f64) -> f64 {
        contribution_weight(&self.sum, self.candidates, target_at_sample)
    }

    /// `w / Σw` for a weight as pushed.
    pub(crate) fn probability(&self, weight: f64) -> f64 {
        // w·scale may lose a weight below 2⁻¹⁰⁰⁰ of the sum: its probability
        // is 0 in f64 anyway.
        (weight * self.sum.scale() / self.sum.scaled()).min(1.0)
    }
}

/// The engine's state as stored (`crate::stored`).
#[cfg(feature = "serde")]
impl<S> Draws<S> {
    /// What decides the next candidate, as stored.
    pub(crate) fn stored_next(&self) -> Next {
        self.threshold.stored()
    }
}

#[cfg(feature = "serde")]
impl<S: Cells> Draws<S> {
    /// The engine from stored parts, checked against each other: the
    /// threshold ([`Threshold::from_stored`], its bound recomputed), at
    /// most as many invalid candidates as candidates, and slots that hold
    /// samples (`filled`, all of them: the first positive weight fills
    /// every slot) exactly when the sum is positive, which needs a valid
    /// candidate. The slots themselves are checked by the caller.
    pub(crate) fn from_stored(
        mut slots: S,
        filled: bool,
        sum: WeightSum,
        next: Next,
        candidates: u64,
        invalid: u64,
    ) -> Result<Self, &'static str> {
        let threshold = Threshold::from_stored(next, slots.cells().len())?;
        if invalid > candidates {
            return Err("invalid: more invalid candidates than candidates");
        }
        let weighed = sum.scaled() > 0.0;
        if weighed && !filled {
            return Err("sum: positive, but no sample");
        }
        if filled && !weighed {
            return Err("sum: a sample, but no weight in the sum");
        }
        if weighed && candidates == invalid {
            return Err("candidates: a positive sum, but no valid candidate");
        }
        Ok(Draws {
            slots,
            sum,
            threshold,
            candidates,
            invalid,
        })
    }
}

/// The engine over slots that hold an `Option` of the sample.
impl<T: Clone, S: Cells<Sample = Option<T>>> Draws<S> {
    /// [`push_by`](Self::push_by) for slots that hold an `Option` of the
    /// sample: `make` builds the sample.
    #[inline]
    pub(crate) fn push_with<F, W, R>(&mut self, make: F, weight: W, rng: &mut R) -> bool
    where
        F: FnOnce() -> T,
        W: Weight,
        R: Rng + ?Sized,
    {
        self.push_by(|| Some(make()), weight, rng)
    }

    /// [`extend_by`](Self::extend_by) for slots that hold an `Option` of
    /// the sample: `make(i)` builds the sample of index `i`.
    pub(crate) fn extend_with<F, W, R>(&mut self, weights: &[W], mut make: F, rng: &mut R) -> bool
    where
        F: FnMut(usize) -> T,
        W: Weight,
        R: Rng + ?Sized,
    {
        self.extend_by(weights, |i| Some(make(i)), rng)
    }
}

/// The decisions of one slot by the caller's uniforms (RTXDI's
/// `RTXDI_StreamSample` and `RTXDI_CombineDIReservoirs`): one uniform per
/// call, whatever the weights. K slots would need K uniforms per call.
impl<P, O: Order> Draws<[Cell<P, O>; 1]> {
    /// Counts a candidate of weight `weight` and takes it when `u · Σw ≤
    /// w` exactly (Σw including `w`), building what the slot holds by
    /// `make`; returns whether it was taken. The threshold then restarts
    /// at Σw, its uniform drawn when a later push reaches it.
    #[inline]
    pub(crate) fn push_with_uniform<F: FnOnce() -> P>(
        &mut self,
        make: F,
        weight: f64,
        u: f64,
    ) -> bool {
        self.candidates += 1;
        if !is_valid_weight(weight) {
            self.invalid += 1;
            return false;
        }
        let next = self.sum.plus(weight * self.sum.scale());
        let next = within_limit(&mut self.sum, &mut self.threshold, next, weight);
        let scaled = weight * next.scale();
        // u·S ≤ w, exactly: the complement of u·S > w. A zero weight has
        // u·S > 0 unless u = 0, so it is tested apart.
        let taken = scaled > 0.0 && !product_exceeds(u, next.scaled(), scaled);
        self.sum = next;
        self.threshold = Threshold::deferred(self.candidates, next.scaled(), 1);
        if taken {
            let slot = &mut self.slots[0];
            slot.sample = make();
            slot.weight = weight;
        }
        taken
    }

    /// Merges the draws of a disjoint stream, deciding by the caller's
    /// uniform `u ∈ [0, 1)`: the other side's sample replaces this one's
    /// when u·total ≤ Σw_other and Σw_other > 0, exactly. The threshold
    /// restarts at the total. Returns whether it was replaced.
    pub(crate) fn merge_with_uniform(&mut self, other: Draws<[Cell<P, O>; 1]>, u: f64) -> bool {
        self.candidates += other.candidates;
        self.invalid += other.invalid;
        // The rescaling factor of the threshold is moot: it restarts.
        self.sum.absorb(other.sum);
        let theirs = self.sum.scaled_in(&other.sum);
        let total = self.sum.scaled();
        self.threshold = Threshold::deferred(self.candidates, total, 1);
        let taken = theirs > 0.0 && !product_exceeds(u, total, theirs);
        if taken {
            let [theirs] = other.slots;
            self.slots[0].sample = theirs.sample;
            self.slots[0].weight = theirs.weight;
        }
        taken
    }
}

/// `W = Σw / (M · g)`, exact to a few ulps and finite whenever the true
/// value is, however large Σw or small g; 0 when g is not positive.
#[inline]
pub(crate) fn contribution_weight(sum: &WeightSum, candidates: u64, target: f64) -> f64 {
    if !(target > 0.0) || target == f64::INFINITY || sum.scaled() == 0.0 {
        return 0.0;
    }
    // Fast path: unscaled sum and target well inside the normal range, so
    // M·g (M < 2⁶⁴) and the quotient neither overflow nor underflow.
    const SAFE: core::ops::RangeInclusive<f64> = 1e-250..=1e250;
    if sum.exponent() == 0 && SAFE.contains(&sum.scaled()) && SAFE.contains(&target) {
        return sum.scaled() / (candidates as f64 * target);
    }
    scaled_quotient(sum.scaled(), sum.exponent(), target, candidates as f64)
}

/// The streaming pass of [`Draws::extend_by`].
struct Streaming<'a, S, F, R: ?Sized> {
    draws: &'a mut Draws<S>,
    make: &'a mut F,
    rng: &'a mut R,
    /// Whether some slot took a candidate.
    any: bool,
}

impl<S, F, W, R> Walk<W> for Streaming<'_, S, F, R>
where
    S: Cells,
    F: FnMut(usize) -> S::Sample,
    W: Weight,
    R: Rng + ?Sized,
{
    type Stop = Infallible;

    /// A block whose sum stays within the threshold's bound is skipped.
    #[inline(always)]
    fn whole(&mut self, total: f64) -> bool {
        let draws = &mut *self.draws;
        let next = draws.sum.plus(total * draws.sum.scale());
        let skipped = !draws.threshold.reached(next.scaled());
        if skipped {
            draws.sum = next;
            draws.candidates += BLOCK as u64;
        }
        skipped
    }

    #[inline(always)]
    fn each(&mut self, first: usize, weights: &[W], _: Option<f64>) -> ControlFlow<Infallible> {
        for (j, &w) in weights.iter().enumerate() {
            // The closure holds `make` itself, not the pass, so that a
            // crossing out of line sees none of the pass's state.
            let make = &mut *self.make;
            let make = move || make(first + j);
            self.any |= self.draws.offer::<true, _, _, _>(make, w, self.rng);
        }
        ControlFlow::Continue(())
    }
}
