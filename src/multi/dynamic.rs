//! K weighted draws with replacement, K chosen at run time.

use alloc::vec::Vec;

use rand::Rng;

use super::draws::{Draws, Slot};
use crate::error::WeightError;
use crate::weight::Weight;

/// K independent weighted draws with replacement from one pass over a
/// stream, with K chosen at run time: [`MultiReservoir`](crate::MultiReservoir)
/// with its slots in a `Vec`.
///
/// # Algorithm
///
/// The engine of [`MultiReservoir`](crate::MultiReservoir), WRSWR-SKIP
/// (Meligrana & Fazzone 2026): one threshold for the K slots, a truncated
/// binomial slot count at each crossing and a partial Fisher–Yates for
/// which slots. For the same K, seed and calls the two types return the
/// same samples bit for bit (`tests/dyn_multi.rs`), so every law test of
/// `MultiReservoir` holds for this type too.
///
/// # Performance
///
/// As [`MultiReservoir`](crate::MultiReservoir): a candidate that no slot
/// takes costs one multiply and one compare, whatever K is. Memory is one
/// heap allocation of K slots (a sample, its weight and a slot index
/// each), made by [`new`](Self::new); nothing else allocates.
///
/// # Example
///
/// ```
/// use rand::SeedableRng;
/// use ris::DynMultiReservoir;
///
/// let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(3);
/// let draws = 6; // from a command line, a quality setting, …
/// let mut reservoir = DynMultiReservoir::new(draws);
/// for (x, w) in [("a", 1.0), ("b", 0.0), ("c", 3.0)] {
///     reservoir.push(x, w, &mut rng);
/// }
/// assert_eq!(reservoir.draws(), 6);
/// assert!(reservoir.samples().all(|&x| x == "a" || x == "c"));
/// assert_eq!(reservoir.contribution_weight(3.0), 4.0 / (3.0 * 3.0));
/// ```
///
/// # Errors
///
/// [`try_push`](Self::try_push) returns a [`WeightError`] for a NaN,
/// negative or infinite weight and leaves the reservoir unchanged;
/// [`push`](Self::push) counts such a weight as 0 and in
/// [`invalid`](Self::invalid).
///
/// # Panics
///
/// [`new`](Self::new) panics when `draws` is 0; [`merge`](Self::merge)
/// when the two reservoirs have different numbers of draws;
/// [`sample_probability`](Self::sample_probability) when its slot is not
/// below K; [`extend`](Self::extend) when its samples and weights differ in
/// length.
#[derive(Debug, Clone, PartialEq)]
pub struct DynMultiReservoir<T: Clone> {
    draws: Draws<Vec<Slot<T>>>,
}

impl<T: Clone> DynMultiReservoir<T> {
    /// An empty reservoir of `draws` slots.
    ///
    /// # Panics
    ///
    /// When `draws` is 0.
    pub fn new(draws: usize) -> Self {
        assert!(draws > 0, "a DynMultiReservoir needs at least one draw");
        let mut slots = Vec::with_capacity(draws);
        slots.resize_with(draws, || Slot::EMPTY);
        DynMultiReservoir {
            draws: Draws::with_slots(slots),
        }
    }

    /// K, the number of draws.
    #[inline]
    pub fn draws(&self) -> usize {
        self.draws.slots.len()
    }

    /// Offers `sample` with weight `weight` to every slot; returns true when
    /// at least one slot selected it. An invalid weight counts as 0 and in
    /// [`invalid`](Self::invalid).
    #[inline]
    pub fn push<W: Weight, R: Rng + ?Sized>(&mut self, sample: T, weight: W, rng: &mut R) -> bool {
        self.draws.push_with(|| sample, weight, rng)
    }

    /// Like [`push`](Self::push), but builds the sample only if some slot
    /// selects it.
    #[inline]
    pub fn push_with<F, W, R>(&mut self, make: F, weight: W, rng: &mut R) -> bool
    where
        F: FnOnce() -> T,
        W: Weight,
        R: Rng + ?Sized,
    {
        self.draws.push_with(make, weight, rng)
    }

    /// Pushes `samples[i]` with weight `weights[i]` for every `i`, in order,
    /// as [`MultiReservoir::extend`](crate::MultiReservoir::extend) does.
    ///
    /// # Panics
    ///
    /// When `samples` and `weights` differ in length.
    pub fn extend<W: Weight, R: Rng + ?Sized>(
        &mut self,
        samples: &[T],
        weights: &[W],
        rng: &mut R,
    ) -> bool {
        assert_eq!(samples.len(), weights.len(), "one weight per sample");
        self.draws.extend_with(weights, |i| samples[i].clone(), rng)
    }

    /// Like [`extend`](Self::extend), but builds the sample of index `i` by
    /// `make(i)`.
    pub fn extend_with<F, W, R>(&mut self, weights: &[W], make: F, rng: &mut R) -> bool
    where
        F: FnMut(usize) -> T,
        W: Weight,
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
    pub fn try_push<W: Weight, R: Rng + ?Sized>(
        &mut self,
        sample: T,
        weight: W,
        rng: &mut R,
    ) -> Result<bool, WeightError> {
        WeightError::check(weight.to_f64())?;
        Ok(self.push(sample, weight, rng))
    }

    /// Merges `other`, a reservoir of as many draws over a disjoint stream:
    /// each slot keeps `other`'s draw with probability `Σw_other / Σw`.
    ///
    /// # Panics
    ///
    /// When `other` has a different number of draws: its slots would be
    /// silently dropped or missing.
    pub fn merge<R: Rng + ?Sized>(&mut self, other: DynMultiReservoir<T>, rng: &mut R) {
        assert_eq!(
            self.draws(),
            other.draws(),
            "merged reservoirs need the same number of draws"
        );
        self.draws.merge(other.draws, rng);
    }

    /// The K selected samples in slot order: K items when any weight was
    /// positive, none otherwise.
    pub fn samples(&self) -> impl ExactSizeIterator<Item = &T> + '_ {
        let slots = &self.draws.slots;
        let count = if slots.iter().all(|s| s.sample.is_some()) {
            slots.len()
        } else {
            0
        };
        slots[..count]
            .iter()
            .map(|slot| slot.sample.as_ref().expect("every slot is filled"))
    }

    /// Consumes the reservoir and returns its K samples, or `None` when no
    /// weight was positive.
    pub fn into_samples(self) -> Option<Vec<T>> {
        self.draws.slots.into_iter().map(|s| s.sample).collect()
    }

    /// Σw, the sum of all valid weights pushed (`+inf` only past
    /// `f64::MAX`).
    #[inline]
    pub fn weight_sum(&self) -> f64 {
        self.draws.sum.value()
    }

    /// `ln Σw`, finite whenever some weight was positive.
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
    /// When `slot` is not below [`draws`](Self::draws).
    pub fn sample_probability(&self, slot: usize) -> f64 {
        let slot = &self.draws.slots[slot];
        if slot.sample.is_some() {
            self.draws.probability(slot.weight)
        } else {
            0.0
        }
    }

    /// The contribution weight `W = Σw / (M · g(y))` of a sample whose
    /// target is `target_at_sample`, the same for every slot; 0 without
    /// samples or a positive target.
    pub fn contribution_weight(&self, target_at_sample: f64) -> f64 {
        self.draws.contribution_weight(target_at_sample)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    #[test]
    #[should_panic(expected = "at least one draw")]
    fn zero_draws_panic() {
        DynMultiReservoir::<u8>::new(0);
    }

    #[test]
    #[should_panic(expected = "same number of draws")]
    fn merging_different_draws_panics() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        DynMultiReservoir::<u8>::new(2).merge(DynMultiReservoir::new(3), &mut rng);
    }

    #[test]
    fn empty_then_filled() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        let mut r = DynMultiReservoir::new(3);
        assert_eq!(r.samples().count(), 0);
        assert_eq!(r.clone().into_samples(), None);
        assert_eq!(r.sample_probability(2), 0.0);
        assert_eq!(
            r.try_push(9, f64::NAN, &mut rng),
            Err(WeightError::NotANumber)
        );
        assert_eq!(r.candidates(), 0);
        assert!(!r.push(1, f64::NAN, &mut rng));
        assert!(r.push(2, 0.5, &mut rng));
        assert_eq!(r.into_samples(), Some(vec![2, 2, 2]));
    }
}
