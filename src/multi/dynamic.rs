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
/// # Serialisation
///
/// With the `serde` feature the reservoir is `Serialize` and
/// `Deserialize` whenever `T` is, in the form of
/// [`MultiReservoir`](crate::MultiReservoir) (its K is the number of slots
/// stored) and with its checks; reading refuses a state without slots.
///
/// ```
/// # #[cfg(feature = "serde")] {
/// # use rand::SeedableRng;
/// # let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(5);
/// let mut draws = ris::DynMultiReservoir::new(6);
/// draws.extend(&[1u32, 2, 3], &[1.0, 0.0, 2.0], &mut rng);
/// let bytes = postcard::to_allocvec(&draws).unwrap();
/// let back: ris::DynMultiReservoir<u32> = postcard::from_bytes(&bytes).unwrap();
/// assert_eq!(back, draws);
/// # }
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
#[cfg_attr(
    feature = "serde",
    derive(serde::Deserialize),
    serde(
        try_from = "crate::stored::multi::Stored<T>",
        bound = "T: serde::Deserialize<'de>"
    )
)]
pub struct DynMultiReservoir<T: Clone> {
    /// The engine over K slots (read and written by `crate::stored`).
    pub(crate) draws: Draws<Vec<Slot<T>>>,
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

    super::shared_methods!();

    /// K, the number of draws.
    #[inline]
    pub fn draws(&self) -> usize {
        self.draws.slots.len()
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

    /// Consumes the reservoir and returns its K samples, or `None` when no
    /// weight was positive.
    pub fn into_samples(self) -> Option<Vec<T>> {
        self.draws.slots.into_iter().map(|s| s.sample).collect()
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
