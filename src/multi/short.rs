//! The two-pass path of a slice of weights in memory into draws that hold
//! no weight yet: one pass sums the slice, and each slot's index is then
//! counted from the kept running sums ([`Prefix`], [`RunningSums`]) or
//! found by the merge of the slots' sorted uniforms with a second pass
//! ([`select_sorted`]).

use rand::Rng;

use super::coins::UNIT;
use super::draws::{Cells, Draws, Order};
use super::threshold::Threshold;
use crate::slice::{ENDS_1024, Prefix, RunningSums, SHORT, select_sorted};
use crate::sum::{BLOCK, WeightSum};
use crate::uniform::open_closed;
use crate::weight::Weight;

/// Whether K ≥ 2 slots take their indices from counts over the kept
/// running sums ([`Draws::many_slots_by_sums`]) for a two-pass slice of
/// `len` weights, rather than from the merge of [`select_sorted`]: a
/// whole block at least, a weight per slot, and at most 256 weights per
/// slot up to 1 024 (the buffers on the stack). Chosen by measurement
/// (`docs/performance.md`, "K draws from a short slice": the counts take
/// 0.50–0.67 of the merge's time at K = 16 from M = 32 to 1 024, but lose
/// at K = 64 below M = 64 and at K = 2 beyond M = 512).
#[inline]
pub(super) fn by_sums(len: usize, draws: usize) -> bool {
    (2..=64).contains(&draws)
        && len >= BLOCK.max(draws)
        && len <= (256 * draws).min(RunningSums::<ENDS_1024>::CAPACITY)
}

/// `keys` (at most 64, distinct) in ascending order, by rank: each key's
/// place is the count of keys below it, K² compares without a branch,
/// which cost less than a sort's mispredictions at these K.
#[inline(always)]
fn sorted_by_rank(keys: &[u64]) -> [u64; 64] {
    debug_assert!(keys.len() <= 64);
    let mut sorted = [0u64; 64];
    for &key in keys {
        let rank = keys
            .iter()
            .map(|&other| usize::from(other < key))
            .sum::<usize>();
        sorted[rank] = key;
    }
    sorted
}

/// The first `k` of `keys`, each below 2¹⁶, in ascending order, as
/// [`sorted_by_rank`] gives them, but ranked in 16 bits over all 64 keys,
/// the unused ones at `u16::MAX` (which the largest real key may equal:
/// it still ranks last): a fixed count of compares, eight to a vector
/// (SSE2), which costs less than K² scalar ones from 17 keys on
/// (`docs/performance.md`, "K draws from a short slice").
#[inline(always)]
fn sorted_by_rank_of_64(keys: &[u64; 64], k: usize) -> [u64; 64] {
    debug_assert!(keys[..k].iter().all(|&key| key <= u64::from(u16::MAX)));
    let mut narrow = [u16::MAX; 64];
    for (n, &key) in narrow.iter_mut().zip(&keys[..k]) {
        *n = key as u16;
    }
    let mut sorted = [0u64; 64];
    for &key in &narrow[..k] {
        let rank = narrow
            .iter()
            .map(|&other| u16::from(other < key))
            .sum::<u16>();
        sorted[usize::from(rank)] = u64::from(key);
    }
    sorted
}

/// The samples of indices chosen in ascending order, each built once by
/// `make` and cloned for the slots that chose it after the first.
struct BuiltOnce<'m, F, T> {
    make: &'m mut F,
    last: Option<(usize, T)>,
}

impl<'m, F: FnMut(usize) -> T, T: Clone> BuiltOnce<'m, F, T> {
    #[inline(always)]
    fn new(make: &'m mut F) -> Self {
        BuiltOnce { make, last: None }
    }

    /// The sample of `index`, no smaller than the last index asked for.
    #[inline(always)]
    fn sample(&mut self, index: usize) -> T {
        match &self.last {
            Some((i, sample)) if *i == index => sample.clone(),
            _ => {
                let sample = (self.make)(index);
                self.last = Some((index, sample.clone()));
                sample
            }
        }
    }
}

impl<S: Cells> Draws<S> {
    /// Fills the [`empty`](RunningSums::empty) `sums` from `weights` and
    /// counts them as candidates: their compensated sum, or `None`, nothing
    /// counted, when a weight is invalid or the sum needs rescaling.
    #[inline(always)]
    fn fill_fresh<const N: usize, W: Weight>(
        &mut self,
        sums: &mut RunningSums<N>,
        weights: &[W],
    ) -> Option<WeightSum> {
        if !sums.fill(weights) {
            return None;
        }
        self.candidates += weights.len() as u64;
        Some(sums.sum())
    }

    /// One slot over a slice of at most `RunningSums::<N>::CAPACITY`
    /// weights by counts over its kept running sums ([`RunningSums`]):
    /// whether the slot took a candidate, or `None`, nothing done, when
    /// a weight is invalid or the sum needs rescaling.
    #[inline(always)]
    pub(super) fn one_slot_by_sums<const N: usize, F, W, R>(
        &mut self,
        weights: &[W],
        make: &mut F,
        rng: &mut R,
    ) -> Option<bool>
    where
        F: FnMut(usize) -> S::Sample,
        W: Weight,
        R: Rng + ?Sized,
    {
        let mut sums = RunningSums::<N>::empty();
        let part = self.fill_fresh(&mut sums, weights)?;
        if part.scaled() == 0.0 {
            return Some(false);
        }
        let index = sums.select(weights, open_closed(rng));
        let slot = &mut self.slots.cells()[0];
        slot.sample = make(index);
        slot.weight = weights[index].to_f64();
        Some(self.chosen_by_scan(part))
    }

    /// The two-pass path of [`extend_by`](Self::extend_by) for a short
    /// slice of compensated sum `part` into draws that hold no weight yet:
    /// each of the `K ≤ 64` slots draws its own uniform `u`, and one pass
    /// over the slice ([`select_sorted`], the uniforms in ascending order,
    /// each still bound to its slot) gives every slot the index whose
    /// interval holds `u · Σ`: index i with probability `w_i / Σ`, in every
    /// slot independently. A sample is built once per index chosen (the
    /// uniforms that choose it are adjacent in that order) and cloned into
    /// its slots. What decides the next candidate is drawn afresh at Σ, as
    /// after any decision (given the slots, the law of what follows depends
    /// on the sum only), and a threshold's root only when a later push
    /// needs it ([`Threshold::deferred`]).
    pub(super) fn extend_by_scan<F, W, R>(
        &mut self,
        weights: &[W],
        part: WeightSum,
        mut make: F,
        rng: &mut R,
    ) -> bool
    where
        F: FnMut(usize) -> S::Sample,
        W: Weight,
        R: Rng + ?Sized,
    {
        let total = part.scaled();
        if total == 0.0 {
            return false;
        }
        let slots = self.slots.cells();
        let k = slots.len();
        if k == 1 {
            // One slot: its one uniform, as the keys below would give it,
            // without their sort.
            let u = open_closed(rng);
            let slot = &mut slots[0];
            select_sorted(weights, total, (1, |_| u), |_, index| {
                slot.sample = make(index);
                slot.weight = weights[index].to_f64();
            });
        } else {
            // Each slot's uniform (the 53 bits of `open_closed`) above its
            // slot (K ≤ 64: six bits), so that keys are distinct and their
            // order is that of the uniforms.
            let mut keys = [0u64; 64];
            for (i, key) in keys[..k].iter_mut().enumerate() {
                *key = (rng.next_u64() >> 11) << 6 | i as u64;
            }
            let sorted = sorted_by_rank(&keys[..k]);
            // The uniform of rank t, as `open_closed` makes it from its bits.
            let u = |t: usize| ((sorted[t] >> 6) + 1) as f64 * UNIT;
            let mut built = BuiltOnce::new(&mut make);
            select_sorted(weights, total, (k, u), |t, index| {
                let slot = &mut slots[(sorted[t] & 63) as usize];
                slot.sample = built.sample(index);
                slot.weight = weights[index].to_f64();
            });
        }
        self.chosen_by_scan(part)
    }

    /// 2 to 64 slots ([`by_sums`]) over a slice of at most
    /// `RunningSums::<N>::CAPACITY` weights into draws that hold no weight
    /// yet: each slot's index counted from the kept running sums, as
    /// [`one_slot_by_sums`](Self::one_slot_by_sums) counts one, from its
    /// own uniform in slot order. These are the uniforms, the sums and the
    /// exact compares of [`extend_by_scan`](Self::extend_by_scan), so each
    /// slot gets the index it would, without the merge's second pass over
    /// the slice. The running sums inside the blocks are written once into
    /// `inner` (at least the slice's length), and the kept sums raised
    /// once, so that each slot's index costs counts without a dependent
    /// chain ([`RunningSums::select_in`]). Whether some slot took a
    /// candidate, or `None`, nothing done, when a weight is invalid or the
    /// sum needs rescaling.
    #[inline(always)]
    pub(super) fn many_slots_by_sums<const N: usize, F, W, R>(
        &mut self,
        weights: &[W],
        inner: &mut [f64],
        make: &mut F,
        rng: &mut R,
    ) -> Option<bool>
    where
        F: FnMut(usize) -> S::Sample,
        W: Weight,
        R: Rng + ?Sized,
    {
        let mut sums = RunningSums::<N>::empty();
        let part = self.fill_fresh(&mut sums, weights)?;
        if part.scaled() == 0.0 {
            return Some(false);
        }
        let mut raised = [0.0; N];
        sums.inner(weights, inner, &mut raised);
        let slots = self.slots.cells();
        let k = slots.len();
        debug_assert!(by_sums(weights.len(), k) && weights.len() <= RunningSums::<N>::CAPACITY);
        // Each slot's index (< 1 024) above its slot (six bits), so that
        // the keys in ascending order visit the indices in ascending order
        // and each index chosen is built once, in the order the scan builds
        // them.
        let mut keys = [0u64; 64];
        for (t, key) in keys[..k].iter_mut().enumerate() {
            let index = sums.select_in(weights, (inner, &raised), open_closed(rng));
            *key = (index as u64) << 6 | t as u64;
        }
        let sorted = if k <= 16 {
            sorted_by_rank(&keys[..k])
        } else {
            sorted_by_rank_of_64(&keys, k)
        };
        let mut built = BuiltOnce::new(make);
        for &key in &sorted[..k] {
            let index = (key >> 6) as usize;
            let slot = &mut slots[(key & 63) as usize];
            slot.sample = built.sample(index);
            slot.weight = weights[index].to_f64();
        }
        Some(self.chosen_by_scan(part))
    }

    /// The two-pass path of [`extend_by`](Self::extend_by) for a slice
    /// shorter than a block, of valid weights, into draws that hold no
    /// weight yet: as [`extend_by_scan`](Self::extend_by_scan), each slot
    /// with its own uniform in slot order (the same uniforms), but each
    /// index counted from the running sums of [`Prefix`] without a branch.
    /// A sample is built once per index chosen.
    #[inline(always)]
    pub(super) fn extend_by_prefix<F, W, R>(
        &mut self,
        weights: &[W],
        prefix: &Prefix<'_>,
        mut make: F,
        rng: &mut R,
    ) -> bool
    where
        F: FnMut(usize) -> S::Sample,
        W: Weight,
        R: Rng + ?Sized,
    {
        let part = prefix.sum();
        if part.scaled() == 0.0 {
            return false;
        }
        let slots = self.slots.cells();
        if let [slot] = slots {
            let index = prefix.select(open_closed(rng));
            slot.sample = make(index);
            slot.weight = weights[index].to_f64();
        } else {
            // The indices first, and which were chosen as bits; then one
            // sample per index chosen, in ascending order, so that no
            // branch depends on whether a slot's index was built before.
            let mut chosen = [0u8; 64];
            let mut bits = 0u32;
            for (slot, index) in slots.iter_mut().zip(&mut chosen) {
                let i = prefix.select(open_closed(rng));
                slot.weight = weights[i].to_f64();
                // i < SHORT < 2⁸.
                *index = i as u8;
                bits |= 1 << i;
            }
            let mut built: [Option<S::Sample>; SHORT] = core::array::from_fn(|_| None);
            while bits != 0 {
                let i = bits.trailing_zeros() as usize;
                built[i] = Some(make(i));
                bits &= bits - 1;
            }
            for (slot, &i) in slots.iter_mut().zip(&chosen) {
                if let Some(sample) = &built[usize::from(i)] {
                    slot.sample = sample.clone();
                }
            }
        }
        self.chosen_by_scan(part)
    }

    /// The end of a two-pass path, every slot given its sample: the slot
    /// permutation restarts, the sum is the slice's, and what decides the
    /// next candidate is drawn afresh at Σ.
    #[inline]
    pub(super) fn chosen_by_scan(&mut self, part: WeightSum) -> bool {
        let slots = self.slots.cells();
        let k = slots.len();
        for (i, slot) in slots.iter_mut().enumerate() {
            slot.order = S::Order::of(i);
        }
        self.sum = part;
        self.threshold = Threshold::deferred(self.candidates, part.scaled(), k);
        true
    }
}
