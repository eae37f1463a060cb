//! The finished reservoir: what a renderer stores per pixel and reuses.

use super::{Shift, strict};
use crate::error::ReuseError;
use crate::weight::{Weight, is_valid_weight};
use crate::{MultiReservoir, Reservoir};

/// A finished reservoir: the selected sample y, its unbiased contribution
/// weight W, the target p̂(y) at it (RTXDI's `targetPdf`) and its
/// confidence M, the number of candidates it stands for. It is what a
/// pixel keeps from one frame to the next and hands to its neighbours: 16
/// bytes for a `u32` sample in `f32`, 24 in `f64`.
///
/// # Algorithm
///
/// After RIS over M candidates with target p̂, `f(y) · W` with
/// `W = Σw / (M · p̂(y))` estimates `∫ f` (Talbot et al. 2005), and W is an
/// unbiased contribution weight: `E[W | y]` stands in for `1 / p_Y(y)`.
/// That is all that generalised RIS needs to resample `y` again in another
/// domain (Lin et al. 2022, §4): see [`Combiner`](super::Combiner) and
/// [`Reuse`](super::Reuse). p̂(y) travels with y so that a combination
/// that needs a neighbour's target at its own sample (pairwise MIS) need
/// not evaluate it again; M weighs this reservoir against others (Bitterli
/// et al. 2020).
///
/// An empty reservoir has W = 0 (and p̂ = 0). It still holds a value of
/// `T`, a *stand-in* that [`sample`](Self::sample) never returns, as
/// RTXDI's empty reservoir holds an invalid light index, so that no
/// `T: Default` is needed and the layout stays that of `T` (an
/// `Option<u32>` would take 8 bytes, not 4). The library takes the stand-in
/// from an input wherever one exists (a combination keeps the canonical
/// input's sample, a shift that fails keeps the sample it could not
/// move); where none exists, finishing a reservoir that selected nothing,
/// the caller gives it ([`from_reservoir`](Self::from_reservoir),
/// [`empty`](Self::empty)). An empty reservoir combines as nothing, but its
/// confidence still counts in the MIS weights, because its domain *could*
/// have produced the samples the others bring.
///
/// Precision: `F` is `f64` or `f32` ([`Weight`]). Every computation runs in
/// `f64` and rounds W and p̂ to `F` once, when they are stored. A W or p̂
/// that rounds to 0 in `f32` (below 2⁻¹⁵⁰) makes the reservoir empty; one
/// that rounds to `+inf` (beyond `f32::MAX`) is invalid.
///
/// # Performance
///
/// `#[repr(C)]`: W, p̂, M as `u32`, then the sample, so that
/// `size_of::<Finished<u32, f32>>()` is 16 and
/// `size_of::<Finished<u32, f64>>()` 24 (a confidence above `u32::MAX`
/// saturates); `Copy` when `T` is. Making one from a reservoir costs its
/// contribution weight, a division. No random numbers.
///
/// # Example
///
/// ```
/// use rand::SeedableRng;
/// use ris::Reservoir;
/// use ris::reuse::Finished;
///
/// /// The stand-in of an empty reservoir: no light.
/// const NO_LIGHT: u32 = u32::MAX;
/// let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
/// // The target over two lights, p uniform: g(3) = 1, g(5) = 3.
/// let g = |light: u32| if light == 3 { 1.0f32 } else { 3.0 };
/// let mut r = Reservoir::new();
/// for light in [3u32, 5] {
///     r.push(light, g(light), &mut rng);
/// }
/// let y = *r.sample().unwrap();
/// let finished = Finished::from_reservoir(r, g(y), NO_LIGHT);
/// assert_eq!(finished.confidence(), 2);
/// assert_eq!(finished.target(), g(y));
/// assert_eq!(finished.contribution_weight(), 4.0 / (2.0 * g(y)));
/// assert_eq!(size_of::<Finished<u32, f32>>(), 16);
/// // Nothing selected: empty, of confidence 0, holding the stand-in.
/// let none = Finished::<u32, f32>::from_reservoir(Reservoir::new(), 0.0, NO_LIGHT);
/// assert_eq!((none.sample(), none.confidence()), (None, 0));
/// ```
///
/// # Errors
///
/// The plain constructors and [`shifted`](Self::shifted) never fail: an
/// invalid W, target or Jacobian makes the reservoir empty (its
/// confidence kept). Their `try_` variants return
/// [`ReuseError::InvalidContributionWeight`] for a W that is NaN, negative
/// or beyond `F`'s range, [`ReuseError::InvalidTarget`] for such a target
/// and [`ReuseError::InvalidJacobian`] for such a Jacobian.
///
/// # Panics
///
/// [`from_slot`](Self::from_slot) and [`try_from_slot`](Self::try_from_slot)
/// panic when the slot is not below K.
#[derive(Debug, Clone, Copy)]
#[repr(C)]
pub struct Finished<T, F: Weight = f64> {
    /// W; 0 for an empty reservoir.
    weight: F,
    /// p̂(y); 0 for an empty reservoir.
    target: F,
    confidence: u32,
    /// y, or the stand-in of an empty reservoir.
    sample: T,
}

/// Empty reservoirs are equal whatever their stand-ins.
impl<T: PartialEq, F: Weight> PartialEq for Finished<T, F> {
    fn eq(&self, other: &Self) -> bool {
        self.weight == other.weight
            && self.target == other.target
            && self.confidence == other.confidence
            && self.sample() == other.sample()
    }
}

/// The stored W and p̂ of `(W, p̂)` computed in `f64`: `Ok(None)` when
/// either is 0 or rounds to 0 in `F` (empty), an error when either is
/// invalid or rounds to `+inf`.
pub(super) fn rounded<F: Weight>(w: f64, g: f64) -> Result<Option<(F, F)>, ReuseError> {
    let (wf, gf) = (F::from_f64(w), F::from_f64(g));
    if !is_valid_weight(wf.to_f64()) {
        return Err(ReuseError::InvalidContributionWeight);
    }
    if !is_valid_weight(gf.to_f64()) {
        return Err(ReuseError::InvalidTarget);
    }
    Ok((wf.to_f64() > 0.0 && gf.to_f64() > 0.0).then_some((wf, gf)))
}

impl<T, F: Weight> Finished<T, F> {
    /// A finished reservoir from its parts: the sample y, its contribution
    /// weight W, the target p̂(y) and the confidence. Empty when W or p̂ is
    /// 0 or invalid (y is then the stand-in).
    pub fn new(sample: T, contribution_weight: F, target: F, confidence: u32) -> Self {
        Self::checked(
            sample,
            contribution_weight.to_f64(),
            target.to_f64(),
            confidence,
        )
        .0
    }

    /// [`new`](Self::new), or the reason W or p̂ is invalid.
    ///
    /// # Errors
    ///
    /// [`ReuseError::InvalidContributionWeight`] or
    /// [`ReuseError::InvalidTarget`] unless both are finite and
    /// non-negative (`-0.0` is 0).
    pub fn try_new(
        sample: T,
        contribution_weight: F,
        target: F,
        confidence: u32,
    ) -> Result<Self, ReuseError> {
        let w = contribution_weight.to_f64();
        strict(Self::checked(sample, w, target.to_f64(), confidence))
    }

    /// The finished reservoir of `(W, p̂)` in `f64`, rounded once, with
    /// the error that made it empty, if any.
    pub(super) fn checked(
        sample: T,
        w: f64,
        g: f64,
        confidence: u32,
    ) -> (Self, Option<ReuseError>) {
        match rounded::<F>(w, g) {
            Ok(Some((weight, target))) => (
                Finished {
                    weight,
                    target,
                    confidence,
                    sample,
                },
                None,
            ),
            Ok(None) => (Finished::empty(sample, confidence), None),
            Err(e) => (Finished::empty(sample, confidence), Some(e)),
        }
    }

    /// W, p̂, M and the sample (or the stand-in), as stored.
    pub(crate) fn into_parts(self) -> (F, F, u32, T) {
        (self.weight, self.target, self.confidence, self.sample)
    }

    /// W, p̂, M and the sample (or the stand-in), borrowed.
    #[cfg(feature = "serde")]
    pub(crate) fn parts(&self) -> (F, F, u32, &T) {
        (self.weight, self.target, self.confidence, &self.sample)
    }

    /// An empty reservoir that stands for `confidence` candidates, none of
    /// which had a positive weight; it holds `stand_in`, which
    /// [`sample`](Self::sample) never returns.
    pub fn empty(stand_in: T, confidence: u32) -> Self {
        Finished {
            weight: F::ZERO,
            target: F::ZERO,
            confidence,
            sample: stand_in,
        }
    }

    /// The reservoir's sample with `W = Σw / (M · p̂(y))`, given the
    /// target `p̂(y)` at its sample; empty, holding `stand_in`, when it has
    /// no sample, or the target or W is 0 or invalid. The confidence is M,
    /// saturated at `u32::MAX`.
    pub fn from_reservoir(reservoir: Reservoir<T>, target_at_sample: F, stand_in: T) -> Self {
        Self::of_reservoir(reservoir, target_at_sample, stand_in).0
    }

    /// [`from_reservoir`](Self::from_reservoir), or the reason the target
    /// or W is invalid.
    ///
    /// # Errors
    ///
    /// [`ReuseError::InvalidTarget`] for a target that is NaN, negative or
    /// infinite; [`ReuseError::InvalidContributionWeight`] when W exceeds
    /// `F`'s range (a target far below the sample's weight).
    pub fn try_from_reservoir(
        reservoir: Reservoir<T>,
        target_at_sample: F,
        stand_in: T,
    ) -> Result<Self, ReuseError> {
        strict(Self::of_reservoir(reservoir, target_at_sample, stand_in))
    }

    fn of_reservoir(reservoir: Reservoir<T>, target: F, stand_in: T) -> (Self, Option<ReuseError>) {
        let g = target.to_f64();
        let confidence = saturate(reservoir.candidates());
        if !is_valid_weight(g) {
            let sample = reservoir.into_sample().unwrap_or(stand_in);
            return (
                Finished::empty(sample, confidence),
                Some(ReuseError::InvalidTarget),
            );
        }
        let w = reservoir.contribution_weight(g);
        match reservoir.into_sample() {
            Some(sample) => Self::checked(sample, w, g, confidence),
            None => (Finished::empty(stand_in, confidence), None),
        }
    }

    /// Slot `slot` of a [`MultiReservoir`] as a finished reservoir, given
    /// the target at its sample: each slot is an RIS sample over the same M
    /// candidates, with the same W formula. Empty, holding `stand_in`, as
    /// [`from_reservoir`](Self::from_reservoir).
    ///
    /// # Panics
    ///
    /// When `slot >= K`.
    pub fn from_slot<const K: usize>(
        reservoir: &MultiReservoir<T, K>,
        slot: usize,
        target_at_sample: F,
        stand_in: T,
    ) -> Self
    where
        T: Clone,
    {
        Self::of_slot(reservoir, slot, target_at_sample, stand_in).0
    }

    /// [`from_slot`](Self::from_slot), or the reason the target or W is
    /// invalid.
    ///
    /// # Errors
    ///
    /// As [`try_from_reservoir`](Self::try_from_reservoir).
    ///
    /// # Panics
    ///
    /// When `slot >= K`.
    pub fn try_from_slot<const K: usize>(
        reservoir: &MultiReservoir<T, K>,
        slot: usize,
        target_at_sample: F,
        stand_in: T,
    ) -> Result<Self, ReuseError>
    where
        T: Clone,
    {
        strict(Self::of_slot(reservoir, slot, target_at_sample, stand_in))
    }

    fn of_slot<const K: usize>(
        reservoir: &MultiReservoir<T, K>,
        slot: usize,
        target: F,
        stand_in: T,
    ) -> (Self, Option<ReuseError>)
    where
        T: Clone,
    {
        assert!(slot < K, "slot {slot} of a reservoir with {K} slots");
        let g = target.to_f64();
        let confidence = saturate(reservoir.candidates());
        let sample = reservoir.samples().nth(slot).cloned();
        if !is_valid_weight(g) {
            let sample = sample.unwrap_or(stand_in);
            return (
                Finished::empty(sample, confidence),
                Some(ReuseError::InvalidTarget),
            );
        }
        match sample {
            Some(sample) => Self::checked(sample, reservoir.contribution_weight(g), g, confidence),
            None => (Finished::empty(stand_in, confidence), None),
        }
    }

    /// The sample, or `None` when the reservoir is empty (W = 0).
    pub fn sample(&self) -> Option<&T> {
        (!self.is_empty()).then_some(&self.sample)
    }

    /// The sample, or the stand-in of an empty reservoir.
    pub(super) fn stored(&self) -> &T {
        &self.sample
    }

    /// The sample, or the stand-in of an empty reservoir, by value.
    pub(super) fn into_stored(self) -> T {
        self.sample
    }

    /// W, the unbiased contribution weight of the sample; 0 when empty.
    pub fn contribution_weight(&self) -> F {
        self.weight
    }

    /// p̂(y), the target at the sample in the domain the reservoir is
    /// expressed in; 0 when empty.
    pub fn target(&self) -> F {
        self.target
    }

    /// The confidence: how many candidates the reservoir stands for.
    pub fn confidence(&self) -> u32 {
        self.confidence
    }

    /// Whether the reservoir has no sample (W = 0).
    pub fn is_empty(&self) -> bool {
        self.weight == F::ZERO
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

    /// The same reservoir with its sample (or stand-in) mapped by `f`,
    /// which changes the sample's type (a light index to a light point,
    /// say); W, p̂ and M are kept.
    pub fn map<U>(self, f: impl FnOnce(T) -> U) -> Finished<U, F> {
        Finished {
            weight: self.weight,
            target: self.target,
            confidence: self.confidence,
            sample: f(self.sample),
        }
    }

    /// The reservoir moved into another domain by `shift`: the sample
    /// becomes `T(y)`, W is multiplied by the Jacobian `|∂T/∂y|` and p̂ is
    /// divided by it (the target carried along, so that `p̂ · W` is kept),
    /// as generalised RIS requires (Lin et al. 2022, eq. 8). Empty stays
    /// empty; a sample the shift cannot move, or an invalid Jacobian,
    /// leaves it empty, holding the old sample as its stand-in.
    pub fn shifted<S: Shift<T> + ?Sized>(self, shift: &S) -> Self {
        self.shift_by(shift).0
    }

    /// [`shifted`](Self::shifted), or the reason the Jacobian or the
    /// result is invalid.
    ///
    /// # Errors
    ///
    /// [`ReuseError::InvalidJacobian`] when the Jacobian is NaN, negative
    /// or infinite; [`ReuseError::InvalidContributionWeight`] or
    /// [`ReuseError::InvalidTarget`] when `W · |J|` or `p̂ / |J|` leaves
    /// `F`'s range.
    pub fn try_shifted<S: Shift<T> + ?Sized>(self, shift: &S) -> Result<Self, ReuseError> {
        strict(self.shift_by(shift))
    }

    fn shift_by<S: Shift<T> + ?Sized>(self, shift: &S) -> (Self, Option<ReuseError>) {
        if self.is_empty() {
            return (self, None);
        }
        let Some((moved, jacobian)) = shift.shift(&self.sample) else {
            return (Finished::empty(self.sample, self.confidence), None);
        };
        if !(is_valid_weight(jacobian) && jacobian > 0.0) {
            let error = (!is_valid_weight(jacobian)).then_some(ReuseError::InvalidJacobian);
            return (Finished::empty(self.sample, self.confidence), error);
        }
        let w = self.weight.to_f64() * jacobian;
        let g = self.target.to_f64() / jacobian;
        Self::checked(moved, w, g, self.confidence)
    }

    /// The reservoir after the shadow test of its sample, as RTXDI's
    /// `RTXDI_StoreVisibilityInDIReservoir` with `discardIfInvisible`:
    /// itself when `visible`, else occluded, an empty reservoir (W = 0)
    /// that keeps its confidence M and holds its sample as the stand-in.
    /// An empty reservoir stays empty.
    ///
    /// Law: the reservoir's W becomes `V(y) · W`, with `E[V(y) W | y] =
    /// V(y) / p_Y(y)`, an unbiased contribution weight over the visible
    /// part `{x: p̂(x) V(x) > 0}` of its domain only. Its own estimate
    /// `f(y) · W` keeps its mean, since this domain's integrand holds the
    /// factor V already. In a combination ([`Combiner`](super::Combiner),
    /// [`Reuse`](super::Reuse)) its M still counts in every MIS weight,
    /// as the weights need: the reservoir now stands for the target
    /// `p̂_i · V_i`, so the combination is unbiased when the MIS weights
    /// use that target, the neighbour's `there(y)` (or `target(j, y)`)
    /// times its visibility of y, one shadow ray from that domain per call
    /// (pairwise MIS: one per neighbour when the canonical input has a
    /// sample; 1/Z: one per input at the selected sample; balance: one per
    /// sample and other domain). This domain's own visibility needs no
    /// ray: where `V(x) = 0` its integrand is 0. With the unshadowed `p̂_i`
    /// in the weights instead (RTXDI's cheaper default), an input never
    /// brings an x that its domain cannot see, while its weight `m_i(x)`
    /// still counts, and the estimate's expectation is
    /// `∫ f(x) (1 − Σ_{i: p̂_i(x) > 0, V_i(x) = 0} m_i(x)) dx`: darker, by
    /// the MIS share of the domains that do not see x (in a renderer, near
    /// the edges of shadows, where neighbours' visibility differs).
    /// `tests/reuse_law.rs` checks both laws.
    ///
    /// ```
    /// use ris::reuse::Finished;
    ///
    /// let f = Finished::new(3u32, 0.5, 2.0, 8);
    /// assert_eq!(f.with_visibility(true), f);
    /// let occluded = f.with_visibility(false);
    /// assert_eq!((occluded.sample(), occluded.confidence()), (None, 8));
    /// assert_eq!(occluded.contribution_weight(), 0.0);
    /// ```
    pub fn with_visibility(self, visible: bool) -> Self {
        match visible {
            true => self,
            false => Finished::empty(self.sample, self.confidence),
        }
    }
}

/// A candidate count as a confidence, saturated at `u32::MAX`.
pub(super) fn saturate(candidates: u64) -> u32 {
    u32::try_from(candidates).unwrap_or(u32::MAX)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reuse::Identity;
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    /// A sample type with no `Default`, `Clone` only.
    #[derive(Debug, Clone, PartialEq)]
    struct Light(u32);

    /// Doubles a real sample, `|J| = 2`; cannot move a negative one.
    struct Double;

    impl Shift<f64> for Double {
        fn shift(&self, y: &f64) -> Option<(f64, f64)> {
            (*y >= 0.0).then_some((2.0 * y, 2.0))
        }
        fn inverse(&self, y: &f64) -> Option<(f64, f64)> {
            (*y >= 0.0).then_some((y / 2.0, 0.5))
        }
    }

    /// A shift whose Jacobian is `j`.
    struct Bad(f64);

    impl Shift<u32> for Bad {
        fn shift(&self, y: &u32) -> Option<(u32, f64)> {
            Some((*y, self.0))
        }
        fn inverse(&self, y: &u32) -> Option<(u32, f64)> {
            Some((*y, 1.0 / self.0))
        }
    }

    #[test]
    fn finished_reservoirs_take_16_and_24_bytes() {
        assert_eq!(size_of::<Finished<u32, f32>>(), 16);
        assert_eq!(size_of::<Finished<f32, f32>>(), 16);
        assert_eq!(size_of::<Finished<u32, f64>>(), 24);
        assert_eq!(size_of::<Finished<u32>>(), 24);
    }

    #[test]
    fn invalid_values_make_it_empty_or_an_error() {
        for w in [f64::NAN, -1.0, f64::INFINITY, -f64::MIN_POSITIVE] {
            assert_eq!(
                Finished::try_new(0u32, w, 1.0, 1),
                Err(ReuseError::InvalidContributionWeight),
                "{w}"
            );
            assert_eq!(
                Finished::try_new(0u32, 1.0, w, 1),
                Err(ReuseError::InvalidTarget),
                "{w}"
            );
            let f = Finished::new(0u32, w, 1.0, 3);
            assert!(f.is_empty() && f.sample().is_none(), "{w}");
            assert_eq!((f.confidence(), f.target()), (3, 0.0));
            assert!(Finished::new(0u32, 1.0, w, 3).is_empty(), "{w}");
        }
        let f = Finished::new(7u32, -0.0f64, 1.0, 3);
        assert!(f.is_empty() && f.sample().is_none());
        assert!(f.contribution_weight().is_sign_positive());
        assert!(Finished::new(7u32, 1.0, 0.0, 3).is_empty());
        let f = Finished::new(7u32, 5e-324, 1.0, 3);
        assert_eq!(f.sample(), Some(&7));
        assert_eq!(f.target(), 1.0);
    }

    #[test]
    fn f32_rounds_once_underflow_empties_and_overflow_is_invalid() {
        let f = Finished::<u32, f32>::try_new(1, 0.1, 3.0, 2).unwrap();
        assert_eq!(f.contribution_weight(), 0.1f32);
        // Through f64: W·J rounded once, 0.1f32 · 3 in f64 then to f32.
        let g = Finished::<u32, f32>::checked(1, f64::from(0.1f32) * 3.0, 1.0, 2).0;
        assert_eq!(g.contribution_weight(), (f64::from(0.1f32) * 3.0) as f32);
        let under = Finished::<u32, f32>::checked(1, 1e-46, 1.0, 2);
        assert!(under.0.is_empty() && under.1.is_none());
        let over = Finished::<u32, f32>::checked(1, 1e39, 1.0, 2);
        assert!(over.0.is_empty());
        assert_eq!(over.1, Some(ReuseError::InvalidContributionWeight));
        let over = Finished::<u32, f32>::checked(1, 1.0, 1e39, 2);
        assert_eq!(over.1, Some(ReuseError::InvalidTarget));
    }

    #[test]
    fn from_reservoir_keeps_w_p_and_m() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        let mut r = Reservoir::new();
        r.push(9u32, 2.0, &mut rng);
        r.push(1u32, 0.0, &mut rng);
        r.push(2u32, f64::NAN, &mut rng);
        let f = Finished::from_reservoir(r.clone(), 4.0, 0);
        assert_eq!(f.sample(), Some(&9));
        assert_eq!(f.contribution_weight(), r.contribution_weight(4.0));
        assert_eq!((f.target(), f.confidence()), (4.0, 3));
        // A target of 0 at the sample leaves nothing to reuse, but M stays;
        // and it is the one empty reservoir, not one that keeps a hidden
        // sample (empty reservoirs compare equal whatever their stand-in).
        let f = Finished::from_reservoir(r.clone(), 0.0, 5);
        assert!(f.is_empty());
        assert_eq!(f.confidence(), 3);
        assert_eq!(f, Finished::empty(4, 3));
        assert_ne!(f, Finished::empty(4, 2));
        for bad in [f64::NAN, -1.0, f64::INFINITY] {
            let f = Finished::from_reservoir(r.clone(), bad, 5);
            assert_eq!((f.is_empty(), f.confidence()), (true, 3));
            let e = Finished::try_from_reservoir(r.clone(), bad, 5);
            assert_eq!(e, Err(ReuseError::InvalidTarget));
        }
        // An empty reservoir, and a W beyond f64::MAX.
        let f = Finished::<u32>::from_reservoir(Reservoir::new(), 1.0, 0);
        assert_eq!((f.is_empty(), f.confidence()), (true, 0));
        let mut r = Reservoir::new();
        r.push(1u32, f64::MAX, &mut rng);
        assert_eq!(
            Finished::try_from_reservoir(r.clone(), 0.5, 0),
            Err(ReuseError::InvalidContributionWeight)
        );
        assert!(Finished::from_reservoir(r, 0.5, 0).is_empty());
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
            let f = Finished::from_slot(&r, slot, f64::from(y), 0);
            assert_eq!(f.sample(), Some(&y));
            assert_eq!(f.contribution_weight(), 15.0 / (5.0 * f64::from(y)));
            assert_eq!((f.target(), f.confidence()), (f64::from(y), 5));
            assert_eq!(Finished::try_from_slot(&r, slot, f64::from(y), 0), Ok(f));
        }
        let empty = MultiReservoir::<u32, 3>::new();
        assert!(Finished::from_slot(&empty, 2, 1.0, 0).is_empty());
        // A target of 0 at a slot's sample gives the one empty reservoir.
        assert_eq!(Finished::from_slot(&r, 0, 0.0, 9), Finished::empty(0, 5));
        assert_eq!(
            Finished::try_from_slot(&r, 0, f64::NAN, 9),
            Err(ReuseError::InvalidTarget)
        );
        assert!(Finished::from_slot(&r, 0, f64::NAN, 9).is_empty());
    }

    #[test]
    #[should_panic(expected = "slot 3")]
    fn a_slot_beyond_k_panics() {
        let _ = Finished::from_slot(&MultiReservoir::<u32, 3>::new(), 3, 1.0, 0);
    }

    #[test]
    fn capping_mapping_and_shifting() {
        let f = Finished::new(2u32, 0.25, 3.0, 100);
        assert_eq!(f.capped(20).confidence(), 20);
        assert_eq!(f.capped(200).confidence(), 100);
        let light = f.map(Light);
        assert_eq!(light.sample(), Some(&Light(2)));
        assert_eq!((light.contribution_weight(), light.target()), (0.25, 3.0));
        let moved = Finished::new(1.25, 0.25, 3.0, 100).shifted(&Double);
        assert_eq!(moved.sample(), Some(&2.5));
        assert_eq!((moved.contribution_weight(), moved.target()), (0.5, 1.5));
        assert_eq!(moved.confidence(), 100);
        // A sample the shift cannot move: empty, confidence kept.
        let lost = Finished::new(-1.0, 0.25, 3.0, 7).shifted(&Double);
        assert_eq!((lost.is_empty(), lost.confidence()), (true, 7));
        assert_eq!(
            Finished::new(-1.0, 0.25, 3.0, 7).try_shifted(&Double),
            Ok(lost)
        );
        for j in [f64::NAN, -1.0, f64::INFINITY] {
            assert!(f.shifted(&Bad(j)).is_empty());
            assert_eq!(f.try_shifted(&Bad(j)), Err(ReuseError::InvalidJacobian));
        }
        assert_eq!(f.try_shifted(&Bad(0.0)), Ok(Finished::empty(2, 100)));
        assert_eq!(
            Finished::new(1u32, f64::MAX, 1.0, 1).try_shifted(&Bad(4.0)),
            Err(ReuseError::InvalidContributionWeight)
        );
        assert_eq!(f.shifted(&Identity), f);
        let empty = Finished::<u32>::empty(4, 4).shifted(&Bad(3.0));
        assert_eq!((empty.is_empty(), empty.confidence()), (true, 4));
    }
}
