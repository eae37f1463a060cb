//! K independent weighted draws from one pass over one stream.

use rand::Rng;

use crate::error::{WeightError, is_valid_weight};
use crate::float::product_exceeds;
use crate::reservoir::{bound, contribution_weight, probability};
use crate::sum::{BLOCK, LIMIT, WeightSum, block_sum};
use crate::uniform::open_closed;

/// One draw of a multi-draw reservoir: its sample, the sample's weight, and
/// the scaled running sum and uniform of its last acceptance.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Slot<T> {
    pub(crate) sample: Option<T>,
    pub(crate) weight: f64,
    accepted_sum: f64,
    u: f64,
    /// At most S/u: a running sum below it cannot be accepted here.
    bound: f64,
}

impl<T> Slot<T> {
    pub(crate) const EMPTY: Slot<T> = Slot {
        sample: None,
        weight: 0.0,
        accepted_sum: 0.0,
        u: 1.0,
        bound: 0.0,
    };

    /// Whether running sum `running` is accepted: a cheap compare first,
    /// then the exact `running · u > S`.
    #[inline]
    fn accepts(&self, running: f64) -> bool {
        running > self.bound && product_exceeds(running, self.u, self.accepted_sum)
    }

    /// Records an acceptance at `running` with a fresh uniform.
    fn restart<R: Rng + ?Sized>(&mut self, running: f64, rng: &mut R) {
        self.accepted_sum = running;
        self.u = open_closed(rng);
        self.bound = bound(running, self.u);
    }
}

/// A push past the smallest bound: rescales if needed, then offers the
/// candidate to every slot, deciding each acceptance exactly. The sample is
/// built once, at the first accepting slot, and cloned into every accepting
/// slot. Returns the new sum, the new smallest bound and whether any slot
/// accepted.
#[cold]
fn cross<T, F, R>(
    slots: &mut [Slot<T>],
    mut sum: WeightSum,
    make: F,
    weight: f64,
    rng: &mut R,
) -> (WeightSum, f64, bool)
where
    T: Clone,
    F: FnOnce() -> T,
    R: Rng + ?Sized,
{
    let mut next = sum.plus(weight * sum.scale());
    while next.scaled() > LIMIT {
        let factor = sum.rescale();
        for slot in slots.iter_mut() {
            slot.accepted_sum *= factor;
            slot.bound = bound(slot.accepted_sum, slot.u);
        }
        next = sum.plus(weight * sum.scale());
    }
    let running = next.scaled();
    // One pass: the sample is built at the first accepting slot and cloned
    // into each accepting slot after it.
    let mut make = Some(make);
    let mut built: Option<T> = None;
    let mut smallest = LIMIT;
    for slot in slots.iter_mut() {
        if slot.accepts(running) {
            if let Some(make) = make.take() {
                built = Some(make());
            }
            slot.sample = built.clone();
            slot.weight = weight;
            // Each slot is its own reservoir, with its own u ∈ (0, 1].
            slot.restart(running, rng);
        }
        // Bounds are never NaN: a plain compare, not the NaN-aware `min`.
        if slot.bound < smallest {
            smallest = slot.bound;
        }
    }
    (next, smallest, built.is_some())
}

/// The state of K reservoirs that share one stream, over any slot storage:
/// an array for [`MultiReservoir`], a reused `Vec` for an estimator whose K
/// is known only at run time.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Draws<S> {
    pub(crate) slots: S,
    pub(crate) sum: WeightSum,
    /// The smallest of the slots' bounds (and at most LIMIT).
    bound: f64,
    pub(crate) candidates: u64,
    pub(crate) invalid: u64,
}

impl<S> Draws<S> {
    pub(crate) const fn with_slots(slots: S) -> Self {
        Draws {
            slots,
            sum: WeightSum::ZERO,
            bound: 0.0,
            candidates: 0,
            invalid: 0,
        }
    }

    #[inline]
    pub(crate) fn push_with<T, F, R>(&mut self, make: F, weight: f64, rng: &mut R) -> bool
    where
        S: AsMut<[Slot<T>]>,
        T: Clone,
        F: FnOnce() -> T,
        R: Rng + ?Sized,
    {
        self.candidates += 1;
        if !is_valid_weight(weight) {
            self.invalid += 1;
            return false;
        }
        let next = self.sum.plus(weight * self.sum.scale());
        // One compare against the smallest bound, whatever K is.
        if next.scaled() > self.bound {
            // The sum and bound go by value and only the slots by
            // reference, so the hot fields can stay in registers.
            let (sum, bound, accepted) = cross(self.slots.as_mut(), self.sum, make, weight, rng);
            self.sum = sum;
            self.bound = bound;
            return accepted;
        }
        self.sum = next;
        false
    }

    /// Pushes every weight of `weights` in order, building the sample of
    /// index `i` by `make(i)` whenever some slot accepts it; whole blocks
    /// that cannot reach the smallest bound are summed at once and skipped,
    /// as in [`Reservoir::extend_with`](crate::Reservoir::extend_with).
    pub(crate) fn extend_with<T, F, R>(&mut self, weights: &[f64], mut make: F, rng: &mut R) -> bool
    where
        S: AsMut<[Slot<T>]>,
        T: Clone,
        F: FnMut(usize) -> T,
        R: Rng + ?Sized,
    {
        let mut any = false;
        let blocks = weights.chunks_exact(BLOCK);
        let start = weights.len() - blocks.remainder().len();
        for (b, block) in blocks.enumerate() {
            let block: &[f64; BLOCK] = block.try_into().expect("chunks_exact gives whole blocks");
            let total = block_sum(block);
            let next = self.sum.plus(total * self.sum.scale());
            // NaN (an invalid weight) and +inf fail `< inf`: weight by weight.
            if total < f64::INFINITY && !(next.scaled() > self.bound) {
                self.sum = next;
                self.candidates += BLOCK as u64;
                continue;
            }
            for (j, &w) in block.iter().enumerate() {
                any |= self.push_with(|| make(b * BLOCK + j), w, rng);
            }
        }
        for (j, &w) in weights[start..].iter().enumerate() {
            any |= self.push_with(|| make(start + j), w, rng);
        }
        any
    }

    pub(crate) fn merge<T, R>(&mut self, other: Draws<S>, rng: &mut R)
    where
        S: AsMut<[Slot<T>]> + IntoIterator<Item = Slot<T>>,
        R: Rng + ?Sized,
    {
        self.candidates += other.candidates;
        self.invalid += other.invalid;
        let factor = self.sum.absorb(other.sum);
        let theirs = self.sum.scaled_in(&other.sum);
        let total = self.sum.scaled();
        let mut smallest = LIMIT;
        for (slot, their) in self.slots.as_mut().iter_mut().zip(other.slots) {
            slot.accepted_sum *= factor;
            slot.bound = bound(slot.accepted_sum, slot.u);
            if total > 0.0 {
                // Each slot independently keeps the other side's draw when
                // u·total ≤ Σw_other, exactly, as a single reservoir does.
                if !product_exceeds(open_closed(rng), total, theirs) {
                    slot.sample = their.sample;
                    slot.weight = their.weight;
                }
                slot.restart(total, rng);
            }
            smallest = smallest.min(slot.bound);
        }
        self.bound = smallest;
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

/// K independent weighted draws, with replacement, from one pass over one
/// candidate stream.
///
/// Each of the K slots holds a sample distributed as `w_i / Σw`, and the K
/// samples are independent given the candidates: the law of K separate
/// [`Reservoir`](crate::Reservoir)s fed the same stream, or of K CDF scans
/// over the stored candidates (the book's §2.5, "several draws per
/// candidate set"), without storing the candidates. Averaging the K
/// estimates `f(y_k) · W_k` spends K integrand evaluations on one candidate
/// set of M.
///
/// # Algorithm
///
/// Every slot runs the jump rule of [`Reservoir`](crate::Reservoir)
/// (Chao 1982, with the threshold jumps of Efraimidis & Spirakis 2006): a
/// slot that accepted at running sum `S` accepts next when the running sum
/// exceeds `S / u_k` (decided exactly), with its own `u_k ∈ (0, 1]`. The
/// slots share the compensated, power-of-two-scaled running sum, and the
/// type keeps the smallest threshold, so a candidate that no slot takes
/// costs a single compare.
///
/// # Performance
///
/// - `push` costs one validity check, one multiply, a compensated add and
///   one compare against the smallest threshold, whatever K is.
/// - An acceptance costs O(K) compares, one random `u64` per accepting slot
///   and one clone per accepting slot but the last; about `K ln M` in all.
/// - Memory is K samples plus 4K + 6 machine words. Nothing allocates.
///
/// # Example
///
/// ```
/// use rand::SeedableRng;
/// use rand_xoshiro::Xoshiro256PlusPlus;
/// use ris::MultiReservoir;
///
/// let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
/// let mut draws = MultiReservoir::<u32, 4>::new();
/// for i in 0..1000 {
///     draws.push(i, f64::from(i % 10), &mut rng);
/// }
/// // Four independent draws, each with probability w_i / Σw.
/// assert_eq!(draws.samples().count(), 4);
/// assert!(draws.samples().all(|&i| i % 10 != 0));
/// ```
///
/// # Errors
///
/// [`try_push`](Self::try_push) returns a [`WeightError`] for a NaN,
/// negative or infinite weight and leaves the reservoir unchanged;
/// [`push`](Self::push) counts such a weight as 0 and in
/// [`invalid`](Self::invalid), as [`Reservoir`](crate::Reservoir) does.
///
/// # Panics
///
/// [`sample_probability`](Self::sample_probability) panics when its slot
/// index is not below K. `MultiReservoir<T, 0>` does not compile. Nothing
/// else panics.
#[derive(Debug, Clone, PartialEq)]
pub struct MultiReservoir<T: Clone, const K: usize> {
    draws: Draws<[Slot<T>; K]>,
}

impl<T: Clone, const K: usize> Default for MultiReservoir<T, K> {
    fn default() -> Self {
        Self::new()
    }
}

impl<T: Clone, const K: usize> MultiReservoir<T, K> {
    /// An empty reservoir: no samples, weight sum 0, no candidates.
    ///
    /// `K = 0` is rejected when the type is compiled.
    pub const fn new() -> Self {
        const { assert!(K > 0, "a MultiReservoir needs at least one draw") };
        MultiReservoir {
            draws: Draws::with_slots([const { Slot::EMPTY }; K]),
        }
    }

    /// Offers `sample` with weight `weight` to every slot; returns true when
    /// at least one slot selected it.
    ///
    /// A NaN, negative or infinite weight counts as weight 0 and in
    /// [`invalid`](Self::invalid).
    #[inline]
    pub fn push<R: Rng + ?Sized>(&mut self, sample: T, weight: f64, rng: &mut R) -> bool {
        self.draws.push_with(|| sample, weight, rng)
    }

    /// Like [`push`](Self::push), but builds the sample only if some slot
    /// selects it: `make` runs at most once per push, and never when no slot
    /// accepts.
    #[inline]
    pub fn push_with<F, R>(&mut self, make: F, weight: f64, rng: &mut R) -> bool
    where
        F: FnOnce() -> T,
        R: Rng + ?Sized,
    {
        self.draws.push_with(make, weight, rng)
    }

    /// Pushes `samples[i]` with weight `weights[i]` for every `i`, in order,
    /// cloning the selected ones; returns whether any slot selected one.
    ///
    /// Blocks of 16 weights that cannot reach the smallest threshold are
    /// summed at once and skipped, as in
    /// [`Reservoir::extend`](crate::Reservoir::extend): use it whenever a
    /// batch of weights is in memory.
    ///
    /// ```
    /// # use rand::SeedableRng;
    /// # let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
    /// let weights = vec![1.0; 1000];
    /// let samples: Vec<usize> = (0..1000).collect();
    /// let mut draws = ris::MultiReservoir::<usize, 8>::new();
    /// draws.extend(&samples, &weights, &mut rng);
    /// assert_eq!((draws.candidates(), draws.samples().count()), (1000, 8));
    /// ```
    ///
    /// # Panics
    ///
    /// When `samples` and `weights` differ in length.
    pub fn extend<R: Rng + ?Sized>(&mut self, samples: &[T], weights: &[f64], rng: &mut R) -> bool {
        assert_eq!(samples.len(), weights.len(), "one weight per sample");
        self.draws.extend_with(weights, |i| samples[i].clone(), rng)
    }

    /// Like [`extend`](Self::extend), but builds the sample of index `i`
    /// by `make(i)`, once per push that some slot accepts.
    pub fn extend_with<F, R>(&mut self, weights: &[f64], make: F, rng: &mut R) -> bool
    where
        F: FnMut(usize) -> T,
        R: Rng + ?Sized,
    {
        self.draws.extend_with(weights, make, rng)
    }

    /// Like [`push`](Self::push), but rejects an invalid weight.
    ///
    /// # Errors
    ///
    /// Returns the [`WeightError`] for a NaN, negative or infinite weight,
    /// and leaves the reservoir exactly as it was.
    pub fn try_push<R: Rng + ?Sized>(
        &mut self,
        sample: T,
        weight: f64,
        rng: &mut R,
    ) -> Result<bool, WeightError> {
        WeightError::check(weight)?;
        Ok(self.push(sample, weight, rng))
    }

    /// Merges `other`, a reservoir over a disjoint stream, into this one.
    ///
    /// Each slot independently keeps `other`'s draw with probability
    /// `Σw_other / (Σw_self + Σw_other)`; the counts add and every threshold
    /// is redrawn. It draws 2K random numbers when the merged sum is
    /// positive.
    pub fn merge<R: Rng + ?Sized>(&mut self, other: MultiReservoir<T, K>, rng: &mut R) {
        self.draws.merge(other.draws, rng);
    }

    /// The K selected samples in slot order: K items when any weight was
    /// positive, none otherwise. Samples may repeat (draws are with
    /// replacement).
    pub fn samples(&self) -> impl ExactSizeIterator<Item = &T> + '_ {
        let slots = &self.draws.slots;
        let count = if slots.iter().all(|s| s.sample.is_some()) {
            K
        } else {
            0
        };
        slots[..count]
            .iter()
            .map(|slot| slot.sample.as_ref().expect("every slot is filled"))
    }

    /// Consumes the reservoir and returns its K samples, or `None` when no
    /// weight was positive.
    pub fn into_samples(self) -> Option<[T; K]> {
        let slots = self.draws.slots;
        if slots.iter().any(|s| s.sample.is_none()) {
            return None;
        }
        let mut slots = slots.into_iter();
        Some(core::array::from_fn(|_| {
            slots
                .next()
                .and_then(|slot| slot.sample)
                .expect("every slot is filled")
        }))
    }

    /// Σw, the sum of all valid weights pushed: `+inf` only when the true
    /// sum exceeds `f64::MAX` (see [`log_weight_sum`](Self::log_weight_sum)).
    #[inline]
    pub fn weight_sum(&self) -> f64 {
        self.draws.sum.value()
    }

    /// `ln Σw`, finite whenever some weight was positive, even when Σw
    /// exceeds `f64::MAX`; `-inf` when no weight was positive.
    pub fn log_weight_sum(&self) -> f64 {
        self.draws.sum.ln()
    }

    /// M, the number of candidates pushed, invalid ones included.
    #[inline]
    pub fn candidates(&self) -> u64 {
        self.draws.candidates
    }

    /// How many of the candidates had a NaN, negative or infinite weight.
    #[inline]
    pub fn invalid(&self) -> u64 {
        self.draws.invalid
    }

    /// `w_y / Σw` for the sample in slot `slot`, or 0 when there is none.
    ///
    /// # Panics
    ///
    /// When `slot >= K`.
    pub fn sample_probability(&self, slot: usize) -> f64 {
        let slot = &self.draws.slots[slot];
        if slot.sample.is_some() {
            self.draws.probability(slot.weight)
        } else {
            0.0
        }
    }

    /// The unbiased contribution weight `W = Σw / (M · g(y))` of a sample
    /// `y` whose target is `target_at_sample`; the same formula serves every
    /// slot. It is 0 when there are no samples or the target is not
    /// positive (or NaN).
    pub fn contribution_weight(&self, target_at_sample: f64) -> f64 {
        self.draws.contribution_weight(target_at_sample)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    fn rng() -> Xoshiro256PlusPlus {
        Xoshiro256PlusPlus::seed_from_u64(0xabc)
    }

    #[test]
    fn new_and_default_are_empty() {
        const EMPTY: MultiReservoir<u8, 3> = MultiReservoir::new();
        for r in [EMPTY, MultiReservoir::default()] {
            assert_eq!(r.samples().count(), 0);
            assert_eq!(r.weight_sum(), 0.0);
            assert_eq!((r.candidates(), r.invalid()), (0, 0));
            assert_eq!(r.sample_probability(2), 0.0);
            assert_eq!(r.contribution_weight(1.0), 0.0);
            assert_eq!(r.into_samples(), None);
        }
    }

    #[test]
    fn first_positive_weight_fills_every_slot() {
        let mut rng = rng();
        let mut r = MultiReservoir::<_, 5>::new();
        assert!(!r.push(0, 0.0, &mut rng));
        assert!(r.push(1, 0.5, &mut rng));
        assert_eq!(r.into_samples(), Some([1; 5]));
    }

    #[test]
    fn invalid_weights_count_as_zero() {
        let mut rng = rng();
        let mut r = MultiReservoir::<usize, 2>::new();
        for (i, w) in [f64::NAN, -3.0, f64::INFINITY, -0.0]
            .into_iter()
            .enumerate()
        {
            assert!(!r.push(i, w, &mut rng));
        }
        assert_eq!(r.samples().count(), 0);
        assert_eq!((r.candidates(), r.invalid()), (4, 3));
        r.push(7, 1.0, &mut rng);
        assert!(r.samples().all(|&s| s == 7));
        assert_eq!(r.contribution_weight(1.0), 1.0 / 5.0);
    }

    #[test]
    fn try_push_leaves_state_unchanged_on_error() {
        let mut rng = rng();
        let mut r = MultiReservoir::<u8, 3>::new();
        r.push(1, 1.0, &mut rng);
        let before = r.clone();
        assert_eq!(r.try_push(2, -1.0, &mut rng), Err(WeightError::Negative));
        assert_eq!(
            r.try_push(2, f64::NAN, &mut rng),
            Err(WeightError::NotANumber)
        );
        assert_eq!(
            r.try_push(2, f64::INFINITY, &mut rng),
            Err(WeightError::Infinite)
        );
        assert_eq!(r, before);
        assert_eq!(r.try_push(2, 1.0, &mut rng).map(|_| ()), Ok(()));
    }

    #[test]
    fn push_with_builds_at_most_once_per_push() {
        let mut rng = rng();
        let mut r = MultiReservoir::<Vec<u32>, 8>::new();
        let mut built = 0;
        let mut accepted = 0;
        for i in 0..5000 {
            let took = r.push_with(
                || {
                    built += 1;
                    vec![i]
                },
                1.0,
                &mut rng,
            );
            accepted += u32::from(took);
        }
        assert_eq!(built, accepted);
        assert!(r.samples().all(|s| s.len() == 1));
    }

    #[test]
    fn slots_draw_independently() {
        // With two equal weights, slots agree with probability 1/2. Over
        // n = 20 000 resets of a 4-slot reservoir, the count of "slot 0 ==
        // slot 1" has sd √(n/4) ≈ 70.7; 6 sd bounds a false alarm at 2e-9.
        let mut rng = rng();
        let n = 20_000;
        let mut agree = 0;
        for _ in 0..n {
            let mut r = MultiReservoir::<u8, 4>::new();
            r.push(0, 1.0, &mut rng);
            r.push(1, 1.0, &mut rng);
            let s: Vec<_> = r.samples().copied().collect();
            agree += usize::from(s[0] == s[1]);
        }
        assert!(
            (agree as f64 - n as f64 / 2.0).abs() < 6.0 * 70.7,
            "{agree}"
        );
    }

    #[test]
    fn merge_adds_counts() {
        let mut rng = rng();
        let mut a = MultiReservoir::<char, 3>::new();
        let mut b = MultiReservoir::<char, 3>::new();
        a.push('a', 1.0, &mut rng);
        a.push('x', f64::NAN, &mut rng);
        b.push('b', 1.0, &mut rng);
        b.push('c', 2.0, &mut rng);
        a.merge(b, &mut rng);
        assert_eq!((a.candidates(), a.invalid(), a.weight_sum()), (4, 1, 4.0));
        assert_eq!(a.samples().count(), 3);
        for k in 0..3 {
            let p = a.sample_probability(k);
            assert!([0.25, 0.5].contains(&p), "{p}");
        }
    }

    #[test]
    fn merge_into_empty_takes_every_slot() {
        let mut rng = rng();
        let mut a = MultiReservoir::<u8, 2>::new();
        let mut b = MultiReservoir::<u8, 2>::new();
        b.push(4, 1.0, &mut rng);
        a.merge(b, &mut rng);
        assert_eq!(a.into_samples(), Some([4, 4]));
        let mut empty = MultiReservoir::<u8, 2>::new();
        empty.merge(MultiReservoir::new(), &mut rng);
        assert_eq!(empty.samples().count(), 0);
    }

    #[test]
    fn merging_empty_keeps_subnormal_samples() {
        let mut rng = rng();
        let mut r = MultiReservoir::<u8, 4>::new();
        r.push(1, f64::from_bits(9), &mut rng);
        for _ in 0..10_000 {
            r.merge(MultiReservoir::new(), &mut rng);
            assert_eq!(r.samples().count(), 4);
        }
    }

    #[test]
    fn extend_counts_like_pushes() {
        let mut rng = rng();
        let mut weights = vec![1.0; 64];
        weights[3] = f64::NAN;
        weights[40] = 0.0;
        let samples: Vec<usize> = (0..64).collect();
        let mut r = MultiReservoir::<usize, 3>::new();
        assert!(r.extend(&samples, &weights, &mut rng));
        assert_eq!((r.candidates(), r.invalid(), r.weight_sum()), (64, 1, 62.0));
        assert!(r.samples().all(|&i| i != 3 && i != 40));
        let mut lazy = MultiReservoir::<usize, 3>::new();
        let mut built = 0;
        lazy.extend_with(
            &weights,
            |i| {
                built += 1;
                i
            },
            &mut rng,
        );
        assert!((1..64).contains(&built), "{built}");
        assert_eq!(lazy.samples().count(), 3);
    }

    #[test]
    #[should_panic(expected = "one weight per sample")]
    fn extend_checks_lengths() {
        MultiReservoir::<u8, 2>::new().extend(&[1], &[], &mut rng());
    }

    #[test]
    #[should_panic]
    fn sample_probability_checks_the_slot() {
        MultiReservoir::<u8, 2>::new().sample_probability(2);
    }

    #[test]
    fn contribution_weight_rules() {
        let mut rng = rng();
        let mut r = MultiReservoir::<u8, 2>::new();
        r.push(1, 3.0, &mut rng);
        r.push(2, 1.0, &mut rng);
        assert_eq!(r.contribution_weight(2.0), 4.0 / 4.0);
        assert_eq!(r.contribution_weight(0.0), 0.0);
        assert_eq!(r.contribution_weight(f64::NAN), 0.0);
    }
}
