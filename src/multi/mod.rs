//! K independent weighted draws from one pass over one stream.

mod binomial;
mod coins;
mod draws;
mod dynamic;
mod short;
mod threshold;
#[cfg(test)]
mod words;

use rand::Rng;

pub(crate) use draws::{Cell, Draws, Slot};
pub use dynamic::DynMultiReservoir;

use crate::error::WeightError;
use crate::weight::Weight;

/// The methods that [`MultiReservoir`] and [`DynMultiReservoir`] share, on
/// their one field `draws` (one engine, [`Draws`], over an array or a
/// `Vec` of slots).
macro_rules! shared_methods {
    () => {
        /// Offers `sample` with weight `weight` to every slot; returns true when
        /// at least one slot selected it.
        ///
        /// A NaN, negative or infinite weight counts as weight 0 and in
        /// [`invalid`](Self::invalid).
        #[inline]
        pub fn push<W: Weight, R: Rng + ?Sized>(
            &mut self,
            sample: T,
            weight: W,
            rng: &mut R,
        ) -> bool {
            self.draws.push_with(|| sample, weight, rng)
        }

        /// Like [`push`](Self::push), but builds the sample only if some slot
        /// selects it: `make` runs at most once per push, and never when no slot
        /// accepts.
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
        /// cloning the selected ones; returns whether any slot selected one.
        ///
        /// Blocks of 16 weights that cannot reach the smallest threshold are
        /// summed at once and skipped, as in
        /// [`Reservoir::extend`](crate::Reservoir::extend): use it whenever a
        /// batch of weights is in memory.
        ///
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

        /// Like [`extend`](Self::extend), but builds the sample of index `i`
        /// by `make(i)`, once per push that some slot accepts.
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

        /// The K selected samples in slot order: K items when any weight was
        /// positive, none otherwise. Samples may repeat (draws are with
        /// replacement).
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
        /// When `slot` is not below K.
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
    };
}
pub(crate) use shared_methods;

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
/// WRSWR-SKIP (Meligrana & Fazzone, "Weighted Reservoir Sampling With
/// Replacement from Data Streams", WWW 2026, arXiv:2403.20256): the K slots
/// are K independent reservoirs that share one threshold. After a threshold
/// is drawn at running sum `S`, each slot alone keeps its sample up to
/// running sum `x` with probability `S/x`, so no slot is replaced before `x`
/// with probability `(S/x)^K`, and the first crossing is at
/// `T = S · U^(−1/K) = S / V`, with `V = U^(1/K)` distributed as the largest
/// of K uniforms. At the candidate whose running sum `S'` passes `T`, each
/// slot is replaced independently with probability `p = w / S'`, given that
/// one is: the number replaced, `r`, is Binomial(K, p) conditioned on
/// `r ≥ 1`, drawn by inversion of a fresh uniform, with
/// `P(1) = K p (1 − p)^(K−1) / (1 − (1 − p)^K)` (the denominator as
/// `−expm1(K ln1p(−p))`) and `P(i + 1) / P(i) = (K − i)/(i + 1) · p/(1 − p)`,
/// and which `r` slots by a partial Fisher–Yates over a permutation of the
/// slot indices. The sample is built once, cloned into `r − 1` slots and
/// moved into the last; then a fresh threshold is drawn from `S'`.
///
/// A short slice given to [`extend`](Self::extend) before any weight is
/// resolved as the CDF method resolves K draws (Talbot et al. 2005 store
/// the candidates likewise): each slot's own uniform `u` selects the index
/// whose interval of running sums holds `u · Σw`, in one pass over the
/// slice for all K uniforms taken in ascending order (each still bound to
/// its slot, so no slot sees an order statistic). Three more shortcuts
/// keep the same law. For K ≥ 2, the first 2·min(K, 64) candidates, which slots
/// often take, are decided directly by per-slot coins: each slot takes
/// candidate j independently with probability `w_j / S_j`, with no
/// threshold. A crossing where `r ≥ 1` is likely (`K p ≥ 1` for K ≤ 64, or
/// `p > 1/2`) draws its slots by coins too, redrawn until one takes the
/// candidate, which conditions on `r ≥ 1`. And for K ≤ 16, `V` is the
/// largest of K uniforms itself, its bits drawn lazily (for K = 1 one
/// uniform, the jump rule of [`Reservoir`](crate::Reservoir), which is
/// this engine with one slot). A merge keeps the
/// other side's sample in each slot independently, with probability
/// `Σw_other / Σw`, and draws a fresh threshold from the merged sum (given
/// the slots, what follows depends on that sum only; adding the two
/// thresholds, as StreamSampling.jl does, biases the pushes after a merge).
///
/// What is exact and what is rounded:
///
/// - The running sum is compensated and scaled by powers of two, as in
///   [`Reservoir`](crate::Reservoir); the threshold rescales with it,
///   exactly.
/// - A crossing is decided exactly as `x · V > S`. For K ≤ 16, `V` is the
///   largest of K 53-bit uniforms, so the threshold's law is exact on the
///   grid of 2⁻⁵³, and for K = 1 the decisions are those of the jump rule
///   of [`Reservoir`](crate::Reservoir). For K > 16, `V = exp(ln U / K)` is
///   within a relative `η = (1 + 56/K)·2⁻⁵²` of the exact root of the same
///   `U` (`ln` and `exp` within 1 ulp, as `libm`'s are; η is 4.5·2⁻⁵² at
///   K = 16 and at most 7.3·2⁻⁵²): the computed crossing differs from the
///   exact one only when a running sum lies within a relative `η` of the
///   exact threshold, as if the running sums moved by `η`, the kind of
///   error (up to 15 times larger) that holding the sum in one `f64`
///   already makes. A candidate's probability of being the crossing moves
///   by at most about `2Kη·(S/x)^K` against its `K(w/x)·(S/x)^K`, a
///   relative `2η·x/w`: no bias beyond rounding unless `w` is within a few
///   thousand ulps of the running sum's.
/// - Coins are exact for probabilities on the grid of 2⁻⁵³: a slot takes
///   the candidate when `u · S ≤ w` for its own `u ∈ (0, 1]`. So is a
///   merge's choice of side, and the slots chosen (exact uniform integers).
/// - The inversion decides `r = 1` exactly when `u` is below a rigorous
///   lower bound of `P(1)` (by the Bonferroni inequalities, within
///   `O((Kp)³)` of it), which settles all but about `P(r ≥ 2)` of the
///   crossings; past it, the terms are evaluated in floating point, each
///   within a few ulps.
/// - `U` has 53 random bits, so a threshold is at most `S · 2^(53/K)`, as a
///   jump of [`Reservoir`](crate::Reservoir) is at most `S · 2⁵³`.
///
/// # Performance
///
/// - `push` costs one validity check, a compensated add, one multiply and
///   one compare against the one threshold, whatever K is: O(1) for a
///   candidate that no slot takes. [`extend`](Self::extend) sums blocks of
///   16 weights and compares once per block.
/// - [`extend`](Self::extend) of 2 to 1024·K weights into a reservoir that
///   holds no weight yet (K ≤ 64) takes two passes instead: the slice's
///   compensated sum, then K slot-bound uniforms (K random words), ranked
///   by K² branch-free compares, resolved in one more pass over the slice,
///   so O(M + K²) and no crossing; every slot selects index i with
///   probability `w_i / Σw`, independently, as the streaming path does.
/// - A crossing that replaces `r` slots costs O(1 + r): one quotient, one
///   random word for `r` (rarely, about `P(r ≥ 2)`, also a `ln1p`, an
///   `expm1`, an `exp` and up to `r` ratio steps), `r` random indices, one
///   build and `r − 1` clones, and for the next threshold `⌈K/4⌉ + 1`
///   random words (2 ≤ K ≤ 16; one word for K = 1) or one word, a `ln` and
///   an `exp`, and one division for the bound below `S/V` that the pushes
///   compare against. Candidate j
///   crosses with probability `1 − (1 − p_j)^K ≤ K p_j`: about
///   `K ln(M/K)` crossings after the first 2·min(K, 64) candidates of M similar ones.
/// - Each of the first 2·min(K, 64) candidates (K ≥ 2), and a crossing decided by coins,
///   costs `⌈K/4⌉` random words (15 bits per slot, compared four at a
///   time, plus a word for a slot whose 15 bits tie, probability 2⁻¹⁴) and a clone per taker. (For
///   K > 64 a crossing uses coins only when `p > 1/2` or `K p > 64`: O(K),
///   at most `1/p` times the count `r ≈ K p`.)
/// - Memory is K samples plus 2K + 8 machine words. Nothing allocates.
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
/// With the weights in memory, [`extend`](Self::extend) takes them in one
/// call:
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
/// # Serialisation
///
/// With the `serde` feature the reservoir is `Serialize` and
/// `Deserialize` whenever `T` is, as [`Reservoir`](crate::Reservoir) is:
/// its slots (each sample, its weight as pushed and its entry of the
/// slot permutation), the weight sum as kept, what decides the next
/// candidate and the counts; read back, it continues with the same
/// numbers. Besides `Reservoir`'s checks, reading refuses slot entries
/// that are not a permutation, some slots filled and others empty, and a
/// number of slots other than K. The form is that of
/// [`DynMultiReservoir`](crate::DynMultiReservoir), so one K can be read
/// as the other.
///
/// ```
/// # #[cfg(feature = "serde")] {
/// # use rand::SeedableRng;
/// # let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(5);
/// let mut draws = ris::MultiReservoir::<u32, 4>::new();
/// for i in 0..100 {
///     draws.push(i, 1.0, &mut rng);
/// }
/// let text = serde_json::to_string(&draws).unwrap();
/// let back: ris::MultiReservoir<u32, 4> = serde_json::from_str(&text).unwrap();
/// assert_eq!(back, draws);
/// let dynamic: ris::DynMultiReservoir<u32> = serde_json::from_str(&text).unwrap();
/// assert!(dynamic.samples().eq(draws.samples()));
/// let error = serde_json::from_str::<ris::MultiReservoir<u32, 3>>(&text).unwrap_err();
/// assert!(error.to_string().contains("K = 3"));
/// # }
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
/// index is not below K, and [`extend`](Self::extend) when its samples and
/// weights differ in length. `MultiReservoir<T, 0>` does not compile.
/// Nothing else panics.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Deserialize),
    serde(
        try_from = "crate::stored::multi::Stored<T>",
        bound = "T: serde::Deserialize<'de>"
    )
)]
pub struct MultiReservoir<T: Clone, const K: usize> {
    /// The engine over K slots (read and written by `crate::stored`).
    pub(crate) draws: Draws<[Slot<T>; K]>,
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

    shared_methods!();

    /// Merges `other`, a reservoir over a disjoint stream, into this one.
    ///
    /// Each slot independently keeps `other`'s draw with probability
    /// `Σw_other / (Σw_self + Σw_other)` (decided exactly); the counts add,
    /// and a fresh threshold is drawn from the merged sum (never from the
    /// two thresholds, which would bias the pushes that follow). It draws
    /// K + 1 random numbers when the merged sum is positive.
    pub fn merge<R: Rng + ?Sized>(&mut self, other: MultiReservoir<T, K>, rng: &mut R) {
        self.draws.merge(other.draws, rng);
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
}

#[cfg(test)]
mod tests {
    use super::words::Words;
    use super::*;
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    fn rng() -> Xoshiro256PlusPlus {
        Xoshiro256PlusPlus::seed_from_u64(0xabc)
    }

    #[test]
    fn a_merge_draws_a_fresh_threshold_from_the_merged_sum() {
        let mut rng = rng();
        let mut a = MultiReservoir::<u8, 8>::new();
        let mut b = MultiReservoir::<u8, 8>::new();
        a.push(1, 1.0, &mut rng);
        b.push(2, 3.0, &mut rng);
        a.merge(b, &mut Words(vec![]));
        // All words u64::MAX: every slot keeps its own (u = 1 > 3/4), and
        // the root is 1, so the threshold is the merged sum itself.
        assert!(a.samples().all(|&s| s == 1));
        assert_eq!(a.draws.threshold.accepted_sum, 4.0);
        assert_eq!(a.draws.threshold.v, 1.0);
        assert!(!a.draws.threshold.is_direct());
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
        MultiReservoir::<u8, 2>::new().extend(&[1], &[0.0f64; 0], &mut rng());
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
