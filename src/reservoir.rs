//! One weighted draw from a stream: the single-sample reservoir.

use rand::Rng;

use crate::error::WeightError;
use crate::multi::{Cell, Draws};
use crate::weight::Weight;

/// One weighted draw from a stream of candidates, in O(1) memory.
///
/// After candidates `x₁ … x_M` with weights `w₁ … w_M` have been pushed, the
/// selected sample is `x_i` with probability `w_i / Σw`, exactly as if the
/// whole stream had been stored and resampled by its CDF. Together with the
/// weight sum and the candidate count, this is everything resampled
/// importance sampling needs: [`contribution_weight`](Self::contribution_weight)
/// gives the unbiased contribution weight `W = Σw / (M · g(y))`.
///
/// # Algorithm
///
/// Weighted reservoir sampling (Chao 1982) keeps the `i`-th candidate with
/// probability `w_i / S_i`, where `S_i = w₁ + … + w_i` is the running sum.
/// The telescoping product `(w_i/S_i) · Π_{j>i} (1 − w_j/S_j) = w_i / S_M`
/// gives the law `w_i / Σw`.
///
/// Chao's rule flips one coin per candidate. This type draws one uniform per
/// *acceptance* instead, in the manner of the jumps of Efraimidis & Spirakis
/// (2006): after accepting at running sum `S`, it draws `u ∈ (0, 1]` and
/// accepts next the first candidate whose running sum exceeds `S / u`. Both
/// rules have the same law, because the chance that Chao's rule accepts
/// nothing between running sums `S_a` and `S_b` is
/// `Π (1 − w_j/S_j) = Π S_{j−1}/S_j = S_a / S_b`, and that is
/// `P(u ≤ S_a / S_b) = P(S_b ≤ S_a / u)`. Given that the next acceptance is
/// at candidate `j`, both rules pick it with the same conditional
/// probability, so the two processes are equal in law.
///
/// The uniform is `u = (⌊x / 2¹¹⌋ + 1) · 2⁻⁵³` for one `x = next_u64()`:
/// 53 random bits, never 0, so any acceptance probability down to 2⁻⁵³ is
/// honoured. The acceptance `s > S/u` is decided exactly, as `s·u > S`
/// with an exact product, so no rounding of `S/u` moves it.
///
/// The running sum is compensated (Neumaier 1974), so a long stream of
/// small weights after a large one is not lost, and kept scaled by a power
/// of two, so that weights near `f64::MAX` neither overflow it nor bias the
/// selection: [`weight_sum`](Self::weight_sum) is `+inf` only when the true
/// sum exceeds `f64::MAX`, and [`log_weight_sum`](Self::log_weight_sum)
/// reads it in any case.
///
/// [`merge`](Self::merge) combines two reservoirs over disjoint streams
/// (Bitterli et al. 2020, Alg. 4 with the other reservoir's weight sum as
/// its weight).
///
/// A short slice given to [`extend`](Self::extend) of an empty reservoir
/// is resolved by the CDF method over the slice (the first running sum to
/// reach `u·Σ`, decided exactly). The jump rule is memoryless (from any
/// running sum S it accepts nothing up to S_b with probability S/S_b), so a
/// fresh threshold drawn after the slice continues the same law.
///
/// The jump rule is WRSWR-SKIP's shared threshold for one slot (the
/// largest of one uniform is the uniform), so this type is the K = 1 case
/// of the one engine behind [`MultiReservoir`](crate::MultiReservoir) and
/// [`DynMultiReservoir`](crate::DynMultiReservoir): for the same seed and
/// calls, `MultiReservoir<T, 1>` selects the same samples with the same
/// random numbers (`tests/dyn_multi.rs`). The engine keeps the weight of
/// the selected sample; the sample itself is built here once the engine
/// has taken it, so it need not be `Clone`.
///
/// # Performance
///
/// - `push` costs one validity check, one multiply, a compensated add (four
///   flops) and one compare. An acceptance adds an exact product compare, a
///   division and one random `u64`.
/// - The expected number of acceptances, hence of random numbers, is about
///   `ln M` for `M` candidates of comparable weight (`Σ_i w_i / S_i`).
/// - [`extend`](Self::extend) of 2 to 512 weights into a reservoir with no
///   weight yet makes two passes (the second stops at the choice) and
///   draws one random number; the next acceptance's uniform is drawn only
///   when a later candidate reaches the threshold.
/// - Memory is the sample plus nine machine words, independent of `M`.
///   Nothing allocates.
///
/// # Example
///
/// ```
/// use rand::SeedableRng;
/// use rand_xoshiro::Xoshiro256PlusPlus;
/// use ris::Reservoir;
///
/// let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
/// let mut reservoir = Reservoir::new();
/// for (x, w) in [("a", 1.0), ("b", 0.0), ("c", 3.0)] {
///     reservoir.push(x, w, &mut rng);
/// }
/// // "a" has probability 1/4 and "c" 3/4; "b" is never selected.
/// assert!(matches!(reservoir.sample(), Some(&"a") | Some(&"c")));
/// assert_eq!(reservoir.weight_sum(), 4.0);
/// assert_eq!(reservoir.candidates(), 3);
/// // With the target g at the sample, W = Σw / (M · g(y)).
/// let g = if reservoir.sample() == Some(&"a") { 1.0 } else { 3.0 };
/// assert_eq!(reservoir.contribution_weight(g), 4.0 / (3.0 * g));
/// ```
///
/// # Serialisation
///
/// With the `serde` feature a reservoir is `Serialize` and `Deserialize`
/// whenever `T` is (`Clone` is not needed): its sample and the sample's
/// weight, the weight sum as kept (compensated and scaled), what decides
/// the next candidate and the counts. Read back, it equals the one
/// written and continues with the same numbers from the same stream, in a
/// format that keeps `f64` bit for bit (`serde_json` with
/// `float_roundtrip`; postcard, where a `Reservoir<u32>` takes 55 bytes).
/// Reading refuses a state the library could not have made (a negative
/// or non-finite weight or sum, a scale that is not 2^(−64 n), a root
/// outside (0, 1], more invalid candidates than candidates, a sample
/// without weight, …) with a message naming the field.
///
/// ```
/// # #[cfg(feature = "serde")] {
/// # use rand::SeedableRng;
/// # let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(5);
/// let mut reservoir = ris::Reservoir::new();
/// reservoir.push(1u32, 1.0, &mut rng);
/// reservoir.push(2, 3.0, &mut rng);
/// let text = serde_json::to_string(&reservoir).unwrap();
/// let mut back: ris::Reservoir<u32> = serde_json::from_str(&text).unwrap();
/// assert_eq!(back, reservoir);
/// // Equal streams keep them equal.
/// let mut same = rng.clone();
/// reservoir.push(3, 2.0, &mut rng);
/// back.push(3, 2.0, &mut same);
/// assert_eq!(back, reservoir);
/// // More invalid candidates than candidates: refused.
/// let bad = text.replace("\"invalid\":0", "\"invalid\":9");
/// let error = serde_json::from_str::<ris::Reservoir<u32>>(&bad).unwrap_err();
/// assert!(error.to_string().contains("invalid"));
/// # }
/// ```
///
/// # Errors
///
/// [`try_push`](Self::try_push) returns a [`WeightError`] for a NaN,
/// negative or infinite weight and leaves the reservoir unchanged.
/// [`push`](Self::push) instead treats such a weight as 0, counts it in
/// [`invalid`](Self::invalid) and in [`candidates`](Self::candidates), and
/// never selects it: dropping the candidate from `M` would bias the
/// estimate, and counting it keeps the problem visible.
///
/// # Panics
///
/// [`extend`](Self::extend) panics when its samples and weights differ in
/// length. Nothing else panics.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Deserialize),
    serde(
        try_from = "crate::stored::reservoir::Stored<T>",
        bound = "T: serde::Deserialize<'de>"
    )
)]
pub struct Reservoir<T> {
    pub(crate) sample: Option<T>,
    /// The engine of [`MultiReservoir`](crate::MultiReservoir) with one
    /// slot, which keeps the weight of the sample; the sample is built
    /// here, once the engine has taken it, so that it need not be `Clone`.
    pub(crate) draws: Draws<[Cell<(), ()>; 1]>,
}

impl<T> Default for Reservoir<T> {
    fn default() -> Self {
        Self::new()
    }
}

impl<T> Reservoir<T> {
    /// An empty reservoir: no sample, weight sum 0, no candidates.
    pub const fn new() -> Self {
        Reservoir {
            sample: None,
            draws: Draws::with_slots([Cell::ONE]),
        }
    }

    /// Offers `sample` with resampling weight `weight`; returns true when it
    /// became the selected sample.
    ///
    /// A NaN, negative or infinite weight counts as weight 0 and in
    /// [`invalid`](Self::invalid).
    #[inline]
    pub fn push<W: Weight, R: Rng + ?Sized>(&mut self, sample: T, weight: W, rng: &mut R) -> bool {
        self.push_with(|| sample, weight, rng)
    }

    /// Like [`push`](Self::push), but builds the sample only if it is
    /// selected: `make` runs once per acceptance and never for a rejected
    /// candidate.
    ///
    /// ```
    /// # use rand::SeedableRng;
    /// # let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
    /// let mut reservoir = ris::Reservoir::new();
    /// let mut built = 0;
    /// for i in 0..100 {
    ///     reservoir.push_with(|| { built += 1; vec![i; 16] }, 1.0, &mut rng);
    /// }
    /// assert!(built >= 1 && built < 100);
    /// ```
    #[inline]
    pub fn push_with<F, W, R>(&mut self, make: F, weight: W, rng: &mut R) -> bool
    where
        F: FnOnce() -> T,
        W: Weight,
        R: Rng + ?Sized,
    {
        let taken = self.draws.push_by(|| (), weight, rng);
        if taken {
            self.sample = Some(make());
        }
        taken
    }

    /// Offers `sample` with weight `weight`, decided by the caller's own
    /// uniform `u` in [0, 1): the candidate is taken when `u · Σw ≤ w` (Σw
    /// including `w`), which a uniform `u` does with probability `w / Σw`.
    /// Returns whether it was taken.
    ///
    /// This is the pushing of RTXDI's `RTXDI_StreamSample` and pbrt-v4's
    /// `WeightedReservoirSampler::Add`: one uniform per call, whatever the
    /// weights, so a renderer with its own sampler (low-discrepancy, blue
    /// noise, or a keyed stream per pixel) decides every choice. The law is
    /// that of [`push`](Self::push) when the uniforms are independent and
    /// uniform; `tests/caller_uniforms.rs` checks it by chi-square, mixed
    /// with `push`, `extend` and merges. K draws driven by the caller's
    /// uniforms are K reservoirs, one uniform each per candidate: K
    /// independent draws with replacement.
    ///
    /// # Algorithm
    ///
    /// Chao's (1982) rule, one coin per candidate: taking candidate i with
    /// probability `w_i / S_i` leaves it selected at the end with
    /// probability `(w_i/S_i) · Π_{j>i} (1 − w_j/S_j) = w_i / S_M`. The
    /// compare `u · S ≤ w` is decided exactly (an exact product), so the
    /// rounding of `u · S` never moves it, and a zero weight is never taken.
    /// The reservoir's own jump rule is memoryless in the running sum, so
    /// it resumes afresh from Σw at the next [`push`](Self::push).
    ///
    /// # Performance
    ///
    /// One validity check, a compensated add, a multiply and an exact
    /// compare per call; no random numbers of the reservoir's own.
    ///
    /// # Example
    ///
    /// ```
    /// let mut reservoir = ris::Reservoir::new();
    /// // The caller's uniforms, for example from a blue-noise texture.
    /// let uniforms = [0.9, 0.3, 0.6];
    /// for (i, (w, u)) in [1.0, 1.0, 2.0].into_iter().zip(uniforms).enumerate() {
    ///     reservoir.push_with_uniform(i, w, u);
    /// }
    /// // The first is always taken; the second when 0.3·2 ≤ 1; the third
    /// // when 0.6·4 ≤ 2, which fails.
    /// assert_eq!(reservoir.sample(), Some(&1));
    /// assert_eq!(reservoir.weight_sum(), 4.0);
    /// ```
    ///
    /// # Panics
    ///
    /// When `u` is not in [0, 1) (NaN included): a uniform out of range is
    /// a bug of the caller's sampler, and would bias every choice.
    #[inline]
    pub fn push_with_uniform<W: Weight>(&mut self, sample: T, weight: W, u: f64) -> bool {
        assert!((0.0..1.0).contains(&u), "a uniform in [0, 1), not {u}");
        let taken = self.draws.push_with_uniform(|| (), weight.to_f64(), u);
        if taken {
            self.sample = Some(sample);
        }
        taken
    }

    /// Merges `other`, a reservoir over a disjoint stream, deciding by the
    /// caller's uniform `u` in [0, 1): `other`'s sample is taken when
    /// `u · (Σw_self + Σw_other) ≤ Σw_other` exactly (never when `other`
    /// has no weight), probability `Σw_other / Σw` for a uniform `u`. The
    /// counts add, as in [`merge`](Self::merge); no random number of the
    /// reservoir's own is drawn. This is RTXDI's `RTXDI_CombineDIReservoirs`
    /// step with the other reservoir's weight sum as its weight.
    ///
    /// ```
    /// let (mut left, mut right) = (ris::Reservoir::new(), ris::Reservoir::new());
    /// left.push_with_uniform("a", 1.0, 0.5);
    /// right.push_with_uniform("b", 3.0, 0.5);
    /// left.merge_with_uniform(right, 0.7); // 0.7·4 ≤ 3: "b"
    /// assert_eq!(left.sample(), Some(&"b"));
    /// assert_eq!((left.candidates(), left.weight_sum()), (2, 4.0));
    /// ```
    ///
    /// # Panics
    ///
    /// When `u` is not in [0, 1).
    pub fn merge_with_uniform(&mut self, other: Reservoir<T>, u: f64) {
        assert!((0.0..1.0).contains(&u), "a uniform in [0, 1), not {u}");
        if self.draws.merge_with_uniform(other.draws, u) {
            self.sample = other.sample;
        }
    }

    /// Pushes `samples[i]` with weight `weights[i]` for every `i`, in order;
    /// the selected one is cloned. Returns whether any was selected.
    ///
    /// The law is that of pushing them one by one. A slice of 2 to 512
    /// weights into a reservoir that holds no weight yet is summed in one
    /// pass and resolved in a second: the index whose interval of running
    /// sums holds `u·Σ` is the choice (probability `w_i / Σ`), and the jump
    /// rule starts afresh at Σ. That costs one random number, where the
    /// jump rule pays about `ln M` acceptances, each a division, a random
    /// number and a mispredicted branch. Otherwise the jump rule runs: whole blocks of 16 weights whose sum cannot reach the next
    /// acceptance are summed at once (with vector instructions, and
    /// validated as a block) and skipped; only a block that may cross is
    /// pushed weight by weight. So on long streams this runs at about the
    /// speed of summing the weights, about twice as fast as
    /// [`push`](Self::push) in a loop. Use it whenever the weights of a
    /// batch of candidates are in memory; use `push` when they are computed
    /// one at a time. The running sums are added in a different order from
    /// `push`'s, so the two agree in law, not bit for bit.
    ///
    /// ```
    /// # use rand::SeedableRng;
    /// # let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
    /// let weights: Vec<f64> = (0..10_000).map(|i| (i % 7) as f64).collect();
    /// let samples: Vec<u32> = (0..10_000).collect();
    /// let mut reservoir = ris::Reservoir::new();
    /// reservoir.extend(&samples, &weights, &mut rng);
    /// assert_eq!(reservoir.candidates(), 10_000);
    /// assert!(reservoir.sample().is_some_and(|&i| i % 7 != 0));
    /// ```
    ///
    /// # Panics
    ///
    /// When `samples` and `weights` differ in length.
    pub fn extend<W: Weight, R: Rng + ?Sized>(
        &mut self,
        samples: &[T],
        weights: &[W],
        rng: &mut R,
    ) -> bool
    where
        T: Clone,
    {
        assert_eq!(samples.len(), weights.len(), "one weight per sample");
        self.extend_with(weights, |i| samples[i].clone(), rng)
    }

    /// Like [`extend`](Self::extend), but builds only the selected sample,
    /// by calling `make(i)` with its index in `weights`.
    #[inline]
    pub fn extend_with<F, W, R>(&mut self, weights: &[W], mut make: F, rng: &mut R) -> bool
    where
        F: FnMut(usize) -> T,
        W: Weight,
        R: Rng + ?Sized,
    {
        // The engine reports each taken index; only the last, the
        // selection, is built.
        let mut selected = None;
        let taken = self.draws.extend_by(weights, |i| selected = Some(i), rng);
        if let Some(i) = selected {
            self.sample = Some(make(i));
        }
        taken
    }

    /// Like [`push`](Self::push), but rejects an invalid weight.
    ///
    /// # Errors
    ///
    /// Returns the [`WeightError`] for a NaN, negative or infinite weight,
    /// and leaves the reservoir exactly as it was, counts included.
    pub fn try_push<W: Weight, R: Rng + ?Sized>(
        &mut self,
        sample: T,
        weight: W,
        rng: &mut R,
    ) -> Result<bool, WeightError> {
        WeightError::check(weight.to_f64())?;
        Ok(self.push(sample, weight, rng))
    }

    /// Merges `other`, a reservoir over a disjoint stream, into this one.
    ///
    /// The result has the law of one reservoir over both streams: it keeps
    /// `other`'s sample with probability `Σw_other / (Σw_self + Σw_other)`,
    /// adds the candidate and invalid counts, and draws a fresh threshold.
    /// It draws two random numbers when the merged weight sum is positive.
    ///
    /// ```
    /// # use rand::SeedableRng;
    /// # let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(2);
    /// let (mut left, mut right) = (ris::Reservoir::new(), ris::Reservoir::new());
    /// left.push(1, 1.0, &mut rng);
    /// right.push(2, 3.0, &mut rng);
    /// right.push(3, f64::NAN, &mut rng);
    /// left.merge(right, &mut rng);
    /// assert_eq!((left.candidates(), left.invalid(), left.weight_sum()), (3, 1, 4.0));
    /// ```
    pub fn merge<R: Rng + ?Sized>(&mut self, other: Reservoir<T>, rng: &mut R) {
        if self.draws.merge(other.draws, rng) {
            self.sample = other.sample;
        }
    }

    /// The selected sample, or `None` if no candidate had a positive weight.
    #[inline]
    pub fn sample(&self) -> Option<&T> {
        self.sample.as_ref()
    }

    /// Consumes the reservoir and returns its selected sample.
    #[inline]
    pub fn into_sample(self) -> Option<T> {
        self.sample
    }

    /// Σw, the sum of all valid weights pushed (invalid weights count as 0).
    ///
    /// The sum is kept scaled by a power of two, so it never overflows
    /// internally; this is `+inf` only when the true sum exceeds
    /// `f64::MAX`. [`log_weight_sum`](Self::log_weight_sum) reads it in any
    /// case.
    #[inline]
    pub fn weight_sum(&self) -> f64 {
        self.draws.sum.value()
    }

    /// `ln Σw`, finite whenever some weight was positive, even when Σw
    /// exceeds `f64::MAX`; `-inf` when no weight was positive.
    ///
    /// ```
    /// # use rand::SeedableRng;
    /// # let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
    /// let mut r = ris::Reservoir::new();
    /// for i in 0..4 {
    ///     r.push(i, f64::MAX, &mut rng);
    /// }
    /// assert_eq!(r.weight_sum(), f64::INFINITY);
    /// assert!((r.log_weight_sum() - (f64::MAX.ln() + 4f64.ln())).abs() < 1e-12);
    /// ```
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

    /// `w_y / Σw`, the probability with which the selected sample was chosen
    /// among the candidates, or 0 when there is no sample.
    pub fn sample_probability(&self) -> f64 {
        if self.sample.is_some() {
            self.draws.probability(self.draws.slots[0].weight)
        } else {
            0.0
        }
    }

    /// The unbiased contribution weight `W = Σw / (M · g(y))`, given the
    /// target `g(y)` at the selected sample.
    ///
    /// `f(y) · W` is the RIS estimate of `∫ f`. It is 0 when there is no
    /// sample or when `target_at_sample` is not positive (or NaN).
    pub fn contribution_weight(&self, target_at_sample: f64) -> f64 {
        if self.sample.is_none() {
            return 0.0;
        }
        self.draws.contribution_weight(target_at_sample)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    fn rng() -> Xoshiro256PlusPlus {
        Xoshiro256PlusPlus::seed_from_u64(0x5eed)
    }

    #[test]
    fn size_is_independent_of_the_stream() {
        assert!(core::mem::size_of::<Reservoir<f64>>() <= 96);
    }

    #[test]
    fn new_and_default_are_empty() {
        const EMPTY: Reservoir<u8> = Reservoir::new();
        for r in [EMPTY, Reservoir::default()] {
            assert_eq!(r.sample(), None);
            assert_eq!(r.weight_sum(), 0.0);
            assert_eq!(r.candidates(), 0);
            assert_eq!(r.invalid(), 0);
            assert_eq!(r.sample_probability(), 0.0);
            assert_eq!(r.contribution_weight(1.0), 0.0);
            assert_eq!(r.into_sample(), None);
        }
    }

    #[test]
    fn first_positive_weight_is_always_taken() {
        let mut rng = rng();
        let mut r = Reservoir::new();
        assert!(!r.push(0, 0.0, &mut rng));
        assert!(r.push(1, 1e-300, &mut rng));
        assert_eq!(r.sample(), Some(&1));
        assert_eq!(r.sample_probability(), 1.0);
    }

    #[test]
    fn push_reports_acceptance() {
        let mut rng = rng();
        let mut r = Reservoir::new();
        for i in 0..1000 {
            let taken = r.push(i, 1.0, &mut rng);
            assert_eq!(taken, r.sample() == Some(&i));
        }
        assert_eq!(r.candidates(), 1000);
        assert_eq!(r.weight_sum(), 1000.0);
        assert_eq!(r.sample_probability(), 1e-3);
    }

    #[test]
    fn invalid_weights_count_as_zero() {
        let mut rng = rng();
        let mut r = Reservoir::new();
        for (i, w) in [f64::NAN, -1.0, f64::INFINITY, f64::NEG_INFINITY, -0.0, 0.0]
            .into_iter()
            .enumerate()
        {
            assert!(!r.push(i, w, &mut rng));
        }
        assert_eq!(r.sample(), None);
        assert_eq!(r.candidates(), 6);
        assert_eq!(r.invalid(), 4);
        assert_eq!(r.weight_sum(), 0.0);
        assert!(r.push(9, 2.0, &mut rng));
        assert_eq!(r.weight_sum(), 2.0);
        // M counts the invalid candidates: W = 2 / (7 · 1).
        assert_eq!(r.contribution_weight(1.0), 2.0 / 7.0);
    }

    #[test]
    fn try_push_leaves_state_unchanged_on_error() {
        let mut rng = rng();
        let mut r = Reservoir::new();
        r.push(1, 2.0, &mut rng);
        r.push(2, f64::NAN, &mut rng);
        let before = r.clone();
        let rng_before = rng.clone();
        assert_eq!(
            r.try_push(3, f64::NAN, &mut rng),
            Err(WeightError::NotANumber)
        );
        assert_eq!(r.try_push(3, -2.0, &mut rng), Err(WeightError::Negative));
        assert_eq!(
            r.try_push(3, f64::INFINITY, &mut rng),
            Err(WeightError::Infinite)
        );
        assert_eq!(r, before);
        assert_eq!(rng, rng_before, "no random number is drawn on error");
        assert!(r.try_push(4, 0.0, &mut rng).is_ok());
        assert_eq!(r.candidates(), 3);
    }

    #[test]
    fn push_with_builds_only_accepted_samples() {
        let mut rng = rng();
        let mut r = Reservoir::new();
        let (mut built, mut accepted) = (0, 0);
        for i in 0..10_000 {
            let w = if i % 3 == 0 { 0.0 } else { 1.0 };
            if r.push_with(
                || {
                    built += 1;
                    i
                },
                w,
                &mut rng,
            ) {
                accepted += 1;
            }
        }
        assert_eq!(built, accepted);
        // About ln(6667) ≈ 8.8 acceptances, far below one per candidate.
        assert!(accepted < 60, "{accepted}");
    }

    #[test]
    fn merge_adds_counts_and_sums() {
        let mut rng = rng();
        let mut a = Reservoir::new();
        let mut b = Reservoir::new();
        a.push('a', 1.0, &mut rng);
        a.push('x', -1.0, &mut rng);
        b.push('b', 2.0, &mut rng);
        b.push('y', f64::NAN, &mut rng);
        b.push('z', f64::INFINITY, &mut rng);
        a.merge(b, &mut rng);
        assert_eq!(a.candidates(), 5);
        assert_eq!(a.invalid(), 3);
        assert_eq!(a.weight_sum(), 3.0);
        let p = a.sample_probability();
        match a.sample() {
            Some('a') => assert_eq!(p, 1.0 / 3.0),
            Some('b') => assert_eq!(p, 2.0 / 3.0),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn merge_with_empty_sides() {
        let mut rng = rng();
        let mut a: Reservoir<u8> = Reservoir::new();
        a.merge(Reservoir::new(), &mut rng);
        assert_eq!(a.sample(), None);
        let mut b = Reservoir::new();
        b.push(5, 1.0, &mut rng);
        a.merge(b.clone(), &mut rng);
        assert_eq!(a.sample(), Some(&5));
        b.merge(Reservoir::new(), &mut rng);
        assert_eq!(b.sample(), Some(&5));
        assert_eq!(b.weight_sum(), 1.0);
    }

    #[test]
    fn merge_law_matches_weight_sums() {
        // Σw 1 against 3: the right side is kept with probability 3/4. Over
        // n = 40 000 merges the count has sd √(n·3/16) ≈ 86.6; 6 sd bounds a
        // false alarm at 2e-9.
        let mut rng = rng();
        let n = 40_000;
        let mut right = 0;
        for _ in 0..n {
            let mut a = Reservoir::new();
            let mut b = Reservoir::new();
            a.push(false, 1.0, &mut rng);
            b.push(true, 3.0, &mut rng);
            a.merge(b, &mut rng);
            right += usize::from(*a.sample().unwrap());
        }
        let expected = 0.75 * n as f64;
        assert!((right as f64 - expected).abs() < 6.0 * 86.6, "{right}");
    }

    #[test]
    fn merged_reservoir_keeps_streaming_correctly() {
        // After a merge the fresh threshold must still give the law w/Σw to
        // later candidates: push one candidate of weight 2 after merging two
        // of weight 1; it is selected with probability 1/2 (sd of the count
        // √(n/4) = 100 over n = 40 000; 6 sd bounds a false alarm at 2e-9).
        let mut rng = rng();
        let n = 40_000;
        let mut last = 0;
        for _ in 0..n {
            let mut a = Reservoir::new();
            let mut b = Reservoir::new();
            a.push(0, 1.0, &mut rng);
            b.push(1, 1.0, &mut rng);
            a.merge(b, &mut rng);
            a.push(2, 2.0, &mut rng);
            last += usize::from(a.sample() == Some(&2));
        }
        assert!((last as f64 - 0.5 * n as f64).abs() < 600.0, "{last}");
    }

    #[test]
    fn merging_empty_keeps_a_subnormal_sample() {
        // Found by the `reservoir_ops` fuzzer: with Σw = 9 · 2⁻¹⁰⁷⁴, u·Σw
        // could round to 0 ≤ 0 and replace the sample by the empty side's.
        let mut rng = rng();
        let mut r = Reservoir::new();
        r.push(1, f64::from_bits(9), &mut rng);
        for _ in 0..10_000 {
            r.merge(Reservoir::new(), &mut rng);
            assert_eq!(r.sample(), Some(&1));
        }
        let mut empty = Reservoir::new();
        empty.merge(r, &mut rng);
        assert_eq!(empty.sample(), Some(&1));
    }

    #[test]
    fn contribution_weight_rules() {
        let mut rng = rng();
        let mut r = Reservoir::new();
        r.push(0.5, 2.0, &mut rng);
        r.push(0.7, 0.0, &mut rng);
        assert_eq!(r.contribution_weight(4.0), 2.0 / (2.0 * 4.0));
        assert_eq!(r.contribution_weight(0.0), 0.0);
        assert_eq!(r.contribution_weight(-1.0), 0.0);
        assert_eq!(r.contribution_weight(f64::NAN), 0.0);
    }

    #[test]
    fn into_sample_returns_the_selection() {
        let mut rng = rng();
        let mut r = Reservoir::new();
        r.push(String::from("only"), 1.0, &mut rng);
        assert_eq!(r.into_sample().as_deref(), Some("only"));
    }

    #[test]
    fn extend_counts_like_pushes() {
        let mut rng = rng();
        let mut weights: Vec<f64> = (0..100).map(|i| (i % 5) as f64).collect();
        weights[17] = f64::NAN;
        weights[50] = -1.0;
        weights[99] = f64::INFINITY;
        let samples: Vec<usize> = (0..100).collect();
        let mut r = Reservoir::new();
        assert!(r.extend(&samples, &weights, &mut rng));
        assert_eq!((r.candidates(), r.invalid()), (100, 3));
        let valid: f64 = weights.iter().filter(|w| w.is_finite() && **w >= 0.0).sum();
        assert_eq!(r.weight_sum(), valid);
        let i = *r.sample().unwrap();
        assert!(weights[i] > 0.0 && weights[i].is_finite());
        assert_eq!(r.sample_probability(), weights[i] / valid);
        // An empty or all-zero slice changes nothing but the counts.
        let before = r.sample().copied();
        assert!(!r.extend(&[], &[0.0f64; 0], &mut rng));
        assert!(!r.extend_with(&[0.0; 40], |_| 0, &mut rng));
        assert_eq!((r.sample().copied(), r.candidates()), (before, 140));
    }

    #[test]
    #[should_panic(expected = "one weight per sample")]
    fn extend_checks_lengths() {
        Reservoir::new().extend(&[1, 2], &[1.0], &mut rng());
    }

    #[test]
    fn one_random_number_per_acceptance() {
        struct Counting(Xoshiro256PlusPlus, u32);
        impl rand::TryRng for Counting {
            type Error = core::convert::Infallible;
            fn try_next_u32(&mut self) -> Result<u32, Self::Error> {
                self.1 += 1;
                Ok(self.0.next_u32())
            }
            fn try_next_u64(&mut self) -> Result<u64, Self::Error> {
                self.1 += 1;
                Ok(self.0.next_u64())
            }
            fn try_fill_bytes(&mut self, dst: &mut [u8]) -> Result<(), Self::Error> {
                self.0.fill_bytes(dst);
                Ok(())
            }
        }
        let mut rng = Counting(rng(), 0);
        let mut r = Reservoir::new();
        let mut accepted = 0;
        for i in 0..100_000 {
            accepted += u32::from(r.push(i, 1.0, &mut rng));
        }
        assert_eq!(rng.1, accepted);
    }
}
