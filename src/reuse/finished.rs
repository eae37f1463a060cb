//! The finished reservoir: what a renderer stores per pixel and reuses.

use crate::error::ReuseError;
use crate::weight::is_valid_weight;
use crate::{MultiReservoir, Reservoir};

/// A finished reservoir: the selected sample y, its unbiased contribution
/// weight W and its confidence M, the number of candidates it stands for.
/// It is what a pixel keeps from one frame to the next and hands to its
/// neighbours, in 16 bytes for a `u32` sample.
///
/// # Algorithm
///
/// After RIS over M candidates with target p̂, `f(y) · W` with
/// `W = Σw / (M · p̂(y))` estimates `∫ f` (Talbot et al. 2005), and W is an
/// unbiased contribution weight: `E[W | y]` stands in for `1 / p_Y(y)`.
/// That is all that generalised RIS needs to resample `y` again in another
/// domain (Lin et al. 2022, §4): see [`Reuse`](super::Reuse). M is kept as
/// the confidence that weighs this reservoir against others (Bitterli et
/// al. 2020).
///
/// An empty reservoir is W = 0, with a placeholder sample
/// (`T::default()`); it combines as nothing, but its confidence still
/// counts in the MIS weights, because its domain *could* have produced the
/// samples the others bring.
///
/// # Performance
///
/// `size_of::<Finished<u32>>()` is 16: the sample, a `u32` confidence and
/// an `f64` W (a confidence above `u32::MAX` saturates). Making one costs
/// the reservoir's contribution weight: a division. No random numbers.
///
/// # Example
///
/// ```
/// use rand::SeedableRng;
/// use ris::Reservoir;
/// use ris::reuse::Finished;
///
/// let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
/// let mut r = Reservoir::new();
/// for (y, w) in [(3u32, 1.0), (5, 3.0)] {
///     r.push(y, w, &mut rng);
/// }
/// // The target at y; here g(3) = 1, g(5) = 3 (p uniform).
/// let g = if r.sample() == Some(&3) { 1.0 } else { 3.0 };
/// let finished = Finished::from_reservoir(r, g)?;
/// assert_eq!(finished.confidence(), 2);
/// assert_eq!(finished.contribution_weight(), 4.0 / (2.0 * g));
/// assert_eq!(size_of::<Finished<u32>>(), 16);
/// # Ok::<(), ris::ReuseError>(())
/// ```
///
/// # Errors
///
/// [`new`](Self::new), [`from_reservoir`](Self::from_reservoir) and
/// [`from_slot`](Self::from_slot) return
/// [`ReuseError::InvalidContributionWeight`] for a W that is NaN,
/// negative or beyond `f64::MAX`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Finished<T> {
    sample: T,
    /// W; 0 for an empty reservoir.
    weight: f64,
    confidence: u32,
}

impl<T> Finished<T> {
    /// A finished reservoir from its parts: the sample y, its contribution
    /// weight W (0 makes it empty) and its confidence.
    ///
    /// # Errors
    ///
    /// [`ReuseError::InvalidContributionWeight`] unless W is finite and
    /// non-negative (`-0.0` is 0).
    pub fn new(sample: T, contribution_weight: f64, confidence: u32) -> Result<Self, ReuseError> {
        if !is_valid_weight(contribution_weight) {
            return Err(ReuseError::InvalidContributionWeight);
        }
        Ok(Finished {
            sample,
            // +0.0 for −0.0, so that an empty reservoir has one W.
            weight: contribution_weight + 0.0,
            confidence,
        })
    }

    /// An empty reservoir that stands for `confidence` candidates, none of
    /// which had a positive weight.
    pub fn empty(confidence: u32) -> Self
    where
        T: Default,
    {
        Finished {
            sample: T::default(),
            weight: 0.0,
            confidence,
        }
    }

    /// The reservoir's sample with `W = Σw / (M · p̂(y))`, given the
    /// target `p̂(y)` at its sample; empty when it has no sample or the
    /// target is not positive. The confidence is M, saturated at
    /// `u32::MAX`.
    ///
    /// # Errors
    ///
    /// [`ReuseError::InvalidContributionWeight`] when W exceeds `f64::MAX`
    /// (a target far below the sample's weight).
    pub fn from_reservoir(
        reservoir: Reservoir<T>,
        target_at_sample: f64,
    ) -> Result<Self, ReuseError>
    where
        T: Default,
    {
        let weight = reservoir.contribution_weight(target_at_sample);
        let confidence = saturate(reservoir.candidates());
        match reservoir.into_sample() {
            Some(sample) if weight > 0.0 => Finished::new(sample, weight, confidence),
            _ => Ok(Finished::empty(confidence)),
        }
    }

    /// Slot `slot` of a [`MultiReservoir`] as a finished reservoir, given
    /// the target at its sample: each slot is an RIS sample over the same M
    /// candidates, with the same W formula.
    ///
    /// # Errors
    ///
    /// As [`from_reservoir`](Self::from_reservoir).
    ///
    /// # Panics
    ///
    /// When `slot >= K`.
    pub fn from_slot<const K: usize>(
        reservoir: &MultiReservoir<T, K>,
        slot: usize,
        target_at_sample: f64,
    ) -> Result<Self, ReuseError>
    where
        T: Clone + Default,
    {
        assert!(slot < K, "slot {slot} of a reservoir with {K} slots");
        let weight = reservoir.contribution_weight(target_at_sample);
        let confidence = saturate(reservoir.candidates());
        match reservoir.samples().nth(slot) {
            Some(sample) if weight > 0.0 => Finished::new(sample.clone(), weight, confidence),
            _ => Ok(Finished::empty(confidence)),
        }
    }

    /// The sample, or `None` when the reservoir is empty (W = 0).
    pub fn sample(&self) -> Option<&T> {
        (self.weight > 0.0).then_some(&self.sample)
    }

    /// W, the unbiased contribution weight of the sample; 0 when empty.
    pub fn contribution_weight(&self) -> f64 {
        self.weight
    }

    /// The confidence: how many candidates the reservoir stands for.
    pub fn confidence(&self) -> u32 {
        self.confidence
    }

    /// Whether the reservoir has no sample (W = 0).
    pub fn is_empty(&self) -> bool {
        self.weight == 0.0
    }

    /// The same reservoir with its confidence at most `cap`: the M-cap,
    /// which bounds how much an old (temporal) or distant reservoir weighs
    /// against a fresh one (Bitterli et al. 2020, §6). Capping changes the
    /// MIS weights, not the unbiasedness of the unbiased ones.
    pub fn capped(self, cap: u32) -> Self {
        Finished {
            confidence: self.confidence.min(cap),
            ..self
        }
    }

    /// The reservoir with its sample moved by a shift map T into another
    /// domain: the sample becomes `shift(y)` and W is multiplied by the
    /// Jacobian `|∂T/∂y|` of the map (1 for a rigid motion of a light), as
    /// generalised RIS requires (Lin et al. 2022, eq. 8). Empty stays
    /// empty.
    ///
    /// # Errors
    ///
    /// [`ReuseError::InvalidContributionWeight`] when the Jacobian is
    /// negative or NaN, or W times it exceeds `f64::MAX`.
    pub fn shifted<U: Default>(
        self,
        shift: impl FnOnce(T) -> U,
        jacobian: f64,
    ) -> Result<Finished<U>, ReuseError> {
        if self.is_empty() {
            return Ok(Finished::empty(self.confidence));
        }
        Finished::new(shift(self.sample), self.weight * jacobian, self.confidence)
    }
}

/// A candidate count as a confidence, saturated at `u32::MAX`.
fn saturate(candidates: u64) -> u32 {
    u32::try_from(candidates).unwrap_or(u32::MAX)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    #[test]
    fn a_finished_u32_reservoir_takes_16_bytes() {
        assert_eq!(size_of::<Finished<u32>>(), 16);
        assert_eq!(size_of::<Finished<f32>>(), 16);
    }

    #[test]
    fn invalid_weights_are_rejected_and_minus_zero_is_empty() {
        for w in [f64::NAN, -1.0, f64::INFINITY, -f64::MIN_POSITIVE] {
            assert_eq!(
                Finished::new(0u32, w, 1),
                Err(ReuseError::InvalidContributionWeight),
                "{w}"
            );
        }
        let f = Finished::new(7u32, -0.0, 3).unwrap();
        assert!(f.is_empty() && f.sample().is_none());
        assert!(f.contribution_weight().is_sign_positive());
        let f = Finished::new(7u32, 5e-324, 3).unwrap();
        assert_eq!(f.sample(), Some(&7));
    }

    #[test]
    fn from_reservoir_keeps_w_and_m() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        let mut r = Reservoir::new();
        r.push(9u32, 2.0, &mut rng);
        r.push(1u32, 0.0, &mut rng);
        r.push(2u32, f64::NAN, &mut rng);
        let f = Finished::from_reservoir(r.clone(), 4.0).unwrap();
        assert_eq!(f.sample(), Some(&9));
        assert_eq!(f.contribution_weight(), r.contribution_weight(4.0));
        assert_eq!(f.confidence(), 3);
        // A target of 0 at the sample leaves nothing to reuse, but M stays;
        // and it is the one empty reservoir, not one that keeps a hidden
        // sample (empty reservoirs compare equal whatever their history).
        let f = Finished::from_reservoir(r, 0.0).unwrap();
        assert!(f.is_empty());
        assert_eq!(f.confidence(), 3);
        assert_eq!(f, Finished::empty(3));
        // An empty reservoir, and a W beyond f64::MAX.
        let f = Finished::<u32>::from_reservoir(Reservoir::new(), 1.0).unwrap();
        assert_eq!((f.is_empty(), f.confidence()), (true, 0));
        let mut r = Reservoir::new();
        r.push(1u32, f64::MAX, &mut rng);
        assert_eq!(
            Finished::from_reservoir(r, 0.5),
            Err(ReuseError::InvalidContributionWeight)
        );
    }

    #[test]
    fn every_slot_of_a_multi_reservoir_finishes() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(4);
        let mut r = MultiReservoir::<u32, 3>::new();
        for y in 1..=5u32 {
            r.push(y, f64::from(y), &mut rng);
        }
        let samples: Vec<u32> = r.samples().copied().collect();
        for (slot, &y) in samples.iter().enumerate() {
            let f = Finished::from_slot(&r, slot, f64::from(y)).unwrap();
            assert_eq!(f.sample(), Some(&y));
            assert_eq!(f.contribution_weight(), 15.0 / (5.0 * f64::from(y)));
            assert_eq!(f.confidence(), 5);
        }
        let empty = MultiReservoir::<u32, 3>::new();
        assert!(Finished::from_slot(&empty, 2, 1.0).unwrap().is_empty());
        // A target of 0 at a slot's sample gives the one empty reservoir.
        assert_eq!(Finished::from_slot(&r, 0, 0.0).unwrap(), Finished::empty(5));
    }

    #[test]
    #[should_panic(expected = "slot 3")]
    fn a_slot_beyond_k_panics() {
        let _ = Finished::from_slot(&MultiReservoir::<u32, 3>::new(), 3, 1.0);
    }

    #[test]
    fn capping_and_shifting() {
        let f = Finished::new(2u32, 0.25, 100).unwrap();
        assert_eq!(f.capped(20).confidence(), 20);
        assert_eq!(f.capped(200).confidence(), 100);
        let moved = f.shifted(|y| f64::from(y) + 0.5, 2.0).unwrap();
        assert_eq!(moved.sample(), Some(&2.5));
        assert_eq!(moved.contribution_weight(), 0.5);
        assert_eq!(moved.confidence(), 100);
        assert!(f.shifted(|y| y, f64::NAN).is_err());
        assert!(f.shifted(|y| y, -1.0).is_err());
        let empty = Finished::<u32>::empty(4).shifted(|_| 1u8, 3.0).unwrap();
        assert_eq!((empty.is_empty(), empty.confidence()), (true, 4));
    }
}
