//! The state of K reservoirs that share one stream, over any slot storage.

use core::convert::Infallible;
use core::ops::ControlFlow;

use rand::Rng;

use super::coins::{UNIT, coin_mask};
use super::threshold::{Threshold, cross, direct};
use crate::error::is_valid_weight;
use crate::reservoir::{contribution_weight, probability};
use crate::slice::{select_sorted, slice_sum, two_pass};
use crate::sum::{BLOCK, LIMIT, Walk, WeightSum, walk};
use crate::weight::Weight;

/// One draw of a multi-draw reservoir: its sample and the sample's weight.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Slot<T> {
    pub(crate) sample: Option<T>,
    pub(crate) weight: f64,
    /// This slot's entry of a permutation of the slot indices, kept from
    /// crossing to crossing, from which the partial Fisher–Yates draws the
    /// slots to replace.
    pub(super) order: usize,
}

impl<T> Slot<T> {
    pub(crate) const EMPTY: Slot<T> = Slot {
        sample: None,
        weight: 0.0,
        order: 0,
    };
}

/// The state of K reservoirs that share one stream, over any slot storage:
/// an array for [`MultiReservoir`], a reused `Vec` for an estimator whose K
/// is known only at run time.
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

    #[inline]
    pub(crate) fn push_with<T, F, W, R>(&mut self, make: F, weight: W, rng: &mut R) -> bool
    where
        S: AsMut<[Slot<T>]>,
        T: Clone,
        F: FnOnce() -> T,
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
        // One multiply and compare against the one threshold, whatever K is.
        if self.threshold.reached(next.scaled()) {
            let slots = self.slots.as_mut();
            if self.threshold.direct && slots.len() <= 64 && !(next.scaled() > LIMIT) {
                // The direct phase, inline so that K is known where it is.
                let running = next.scaled();
                let w = weight * next.scale();
                self.sum = next;
                if !(w > 0.0) {
                    return false;
                }
                let taken = direct(slots, w, running, make, weight, rng);
                self.threshold = Threshold::after(self.candidates, running, slots.len(), rng);
                return taken;
            }
            // The sum and threshold go by value and only the slots by
            // reference, so the hot fields can stay in registers.
            let (sum, threshold, taken) = cross(
                slots,
                (self.sum, next),
                self.threshold,
                make,
                weight,
                self.candidates,
                rng,
            );
            self.sum = sum;
            self.threshold = threshold;
            return taken;
        }
        self.sum = next;
        false
    }

    /// Pushes every weight of `weights` in order, building the sample of
    /// index `i` by `make(i)` whenever some slot takes it; whole blocks
    /// that cannot reach the threshold are summed at once and skipped, as
    /// in [`Reservoir::extend_with`](crate::Reservoir::extend_with).
    pub(crate) fn extend_with<T, F, W, R>(&mut self, weights: &[W], make: F, rng: &mut R) -> bool
    where
        S: AsMut<[Slot<T>]>,
        T: Clone,
        F: FnMut(usize) -> T,
        W: Weight,
        R: Rng + ?Sized,
    {
        let k = self.slots.as_mut().len();
        if k <= 64
            && two_pass(weights.len(), k, self.sum.scaled())
            && let Some((part, invalid)) = slice_sum(weights)
        {
            self.candidates += weights.len() as u64;
            self.invalid += invalid;
            return self.extend_by_scan(weights, part, make, rng);
        }
        let mut pass = Streaming {
            draws: self,
            make,
            rng,
            any: false,
        };
        let ControlFlow::Continue(()) = walk(&mut pass, weights);
        pass.any
    }

    /// The two-pass path of [`extend_with`](Self::extend_with) for a short
    /// slice of compensated sum `part` into draws that hold no weight yet:
    /// each of the `K ≤ 64` slots draws its own uniform `u`, and one pass
    /// over the slice ([`select_sorted`], the uniforms in ascending order,
    /// each still bound to its slot) gives every slot the index whose
    /// interval holds `u · Σ`: index i with probability `w_i / Σ`, in every
    /// slot independently, as [`Reservoir::extend_with`](crate::Reservoir)
    /// chooses. A sample is built once per index chosen (the uniforms that
    /// choose it are adjacent in that order) and cloned into its slots.
    /// What decides the next candidate is drawn afresh at Σ, as after any
    /// decision (given the slots, the law of what follows depends on the
    /// sum only), and a threshold's root only when a later push needs it
    /// ([`Threshold::deferred`]).
    fn extend_by_scan<T, F, W, R>(
        &mut self,
        weights: &[W],
        part: WeightSum,
        mut make: F,
        rng: &mut R,
    ) -> bool
    where
        S: AsMut<[Slot<T>]>,
        T: Clone,
        F: FnMut(usize) -> T,
        W: Weight,
        R: Rng + ?Sized,
    {
        let total = part.scaled();
        if total == 0.0 {
            return false;
        }
        let slots = self.slots.as_mut();
        let k = slots.len();
        // Each slot's uniform (the 53 bits of `open_closed`) above its index
        // (K ≤ 64: six bits), so that keys are distinct and their order is
        // that of the uniforms; sorted by rank, K² branch-free compares.
        let mut keys = [0u64; 64];
        for (i, key) in keys[..k].iter_mut().enumerate() {
            *key = (rng.next_u64() >> 11) << 6 | i as u64;
        }
        let keys = &keys[..k];
        let mut sorted = [0u64; 64];
        for &key in keys {
            let rank = keys
                .iter()
                .map(|&other| usize::from(other < key))
                .sum::<usize>();
            sorted[rank] = key;
        }
        // The uniform of rank t, as `open_closed` makes it from its bits.
        let u = |t: usize| ((sorted[t] >> 6) + 1) as f64 * UNIT;
        let mut built: Option<(usize, T)> = None;
        select_sorted(weights, total, (k, u), |t, index| {
            let sample = match &built {
                Some((i, sample)) if *i == index => sample.clone(),
                _ => {
                    let sample = make(index);
                    built = Some((index, sample.clone()));
                    sample
                }
            };
            let slot = &mut slots[(sorted[t] & 63) as usize];
            slot.sample = Some(sample);
            slot.weight = weights[index].to_f64();
        });
        for (i, slot) in slots.iter_mut().enumerate() {
            slot.order = i;
        }
        self.sum = part;
        self.threshold = Threshold::deferred(self.candidates, total, k);
        true
    }

    /// Merges the draws of a disjoint stream: each slot independently keeps
    /// the other side's sample with probability `Σw_other / Σw` (decided
    /// exactly), and a fresh threshold is drawn from the merged sum. The
    /// inputs' thresholds are dropped: given the slots, the law of what
    /// follows depends on the merged sum only.
    pub(crate) fn merge<T, R>(&mut self, other: Draws<S>, rng: &mut R)
    where
        S: AsMut<[Slot<T>]> + IntoIterator<Item = Slot<T>>,
        R: Rng + ?Sized,
    {
        self.candidates += other.candidates;
        self.invalid += other.invalid;
        self.sum.absorb(other.sum);
        let theirs = self.sum.scaled_in(&other.sum);
        let total = self.sum.scaled();
        if !(total > 0.0) {
            return;
        }
        // Each slot's coin: u · total ≤ Σw_other, exactly.
        let theirs = theirs.min(total);
        let slots = self.slots.as_mut();
        let k = slots.len();
        let mut other = other.slots.into_iter();
        for (c, chunk) in slots.chunks_mut(64).enumerate() {
            let mask = coin_mask(chunk.len(), theirs, total, rng);
            for (i, (slot, their)) in chunk.iter_mut().zip(other.by_ref()).enumerate() {
                if mask >> i & 1 == 1 {
                    slot.sample = their.sample;
                    slot.weight = their.weight;
                }
                slot.order = 64 * c + i;
            }
        }
        self.threshold = Threshold::draw(total, k, rng);
    }

    /// `W = Σw / (M · g(y))`, or 0 without samples or a positive target.
    pub(crate) fn contribution_weight(&self, target_at_sample: f64) -> f64 {
        contribution_weight(&self.sum, self.candidates, target_at_sample)
    }

    /// `w / Σw` for a weight as pushed.
    pub(crate) fn probability(&self, weight: f64) -> f64 {
        probability(weight, &self.sum)
    }
}

/// The streaming pass of [`Draws::extend_with`].
struct Streaming<'a, S, F, R: ?Sized> {
    draws: &'a mut Draws<S>,
    make: F,
    rng: &'a mut R,
    /// Whether some slot took a candidate.
    any: bool,
}

impl<S, T, F, W, R> Walk<W> for Streaming<'_, S, F, R>
where
    S: AsMut<[Slot<T>]>,
    T: Clone,
    F: FnMut(usize) -> T,
    W: Weight,
    R: Rng + ?Sized,
{
    type Stop = Infallible;

    /// A block whose sum cannot reach the threshold is skipped.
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
            let make = &mut self.make;
            self.any |= self.draws.push_with(|| make(first + j), w, self.rng);
        }
        ControlFlow::Continue(())
    }
}
