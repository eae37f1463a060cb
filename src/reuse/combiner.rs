//! The incremental combiner: reuse one neighbour at a time.

use rand::Rng;

use super::finished::saturate;
use super::selection::Selection;
use super::weights::share;
use super::{Combined, Finished, ReuseWeights, Shift, strict};
use crate::error::ReuseError;
use crate::weight::{Weight, is_valid_weight};

/// Combines finished reservoirs into one for this domain one neighbour at
/// a time, as RTXDI's `RTXDI_CombineDIReservoirs` does: start from the
/// canonical reservoir (this domain's own), [`add`](Self::add) each
/// neighbour with its shift and the targets its weighting needs, and
/// [`finish`](Self::finish) into a finished reservoir with its
/// probability and cost ([`Combined`]). Memory is O(1) whatever the number
/// of neighbours.
///
/// The weightings that stream are [`ReuseWeights::Constant`] and
/// [`ReuseWeights::Pairwise`]: each needs, per neighbour, only that
/// neighbour's and this domain's targets. [`ReuseWeights::Z`] needs every
/// domain's target at the *selected* sample and
/// [`ReuseWeights::Balance`] every domain's target at every sample; both
/// are served by the slice form, [`Reuse::combine`](super::Reuse::combine),
/// and [`Combiner::new`] returns `None` for them.
///
/// # Algorithm
///
/// Generalised RIS (Lin et al. 2022, eq. 8 and 11; Bitterli et al. 2020,
/// Alg. 4). Neighbour n brings `(y_n, W_n, p̂_n(y_n), M_n)` in its own
/// domain. Its sample moves here by the [`Shift`] T, `x_n = T(y_n)`, with
/// `W'_n = W_n · |∂T/∂y|` and its target carried here,
/// `p̂'_n = p̂_n(y_n) / |∂T/∂y|` (no evaluation: it travels in the
/// [`Finished`]); `here(x_n)` is this domain's target p̂ at it. Its
/// resampling weight is `w_n = m_n · p̂(x_n) · W'_n`, offered to a reservoir
/// at once. The canonical input c enters last, at finish, when its MIS
/// weight is complete. With `M_Σ = M_c + Σ_n M_n`:
///
/// - constant: `m_n = M_n`, and W is divided by `M_Σ` at finish;
/// - pairwise: `m_n = (M_n/M_Σ) · (M_Σ − M_c) p̂'_n / ((M_Σ − M_c) p̂'_n + M_c p̂(x_n))`,
///   and `m_c = M_c/M_Σ + Σ_n (M_n/M_Σ) · M_c p̂(y_c) / (M_c p̂(y_c) + (M_Σ − M_c) q_n)`
///   with `q_n = there(T⁻¹(y_c)) · |∂T⁻¹/∂x|`, the neighbour's target at
///   the canonical sample carried into its domain (0 where T⁻¹ has no
///   image). Pairwise needs `M_Σ − M_c`, the neighbours' total
///   confidence, inside every ratio, so it is given at start and checked
///   at finish.
///
/// Then `W = Σw / (p̂(y) · D)` with D = M_Σ (constant) or 1 (pairwise), of
/// confidence `min(M_Σ, cap)`. The weights are kept as mantissa and
/// exponent, so that products beyond `f64`'s range select as exactly as
/// ordinary ones; W is computed in `f64` and rounded to `F` once.
///
/// Bad values: a target, Jacobian or carried W that is NaN, negative or
/// infinite counts as 0 and in [`Combined::invalid`], and its sample is
/// never selected; so does a result's W beyond `F`'s range, or one that
/// rounds to 0 in `F`, which leaves the result empty. The `try_` methods
/// return the [`ReuseError`] instead.
///
/// # Performance
///
/// Target evaluations: `here` once per neighbour whose sample the shift
/// moves (`s'`); with pairwise MIS and a canonical sample, `there` once per
/// neighbour of positive confidence (`k − 1`). The neighbours' own targets
/// travel in their [`Finished`]. Random numbers: those of a
/// [`Reservoir`](crate::Reservoir), about `ln s` for `s` samples, or one
/// caller uniform per call of the `_with_uniform` methods. No allocation.
///
/// # Example
///
/// ```
/// use rand::SeedableRng;
/// use ris::reuse::{Combiner, Finished, Identity};
///
/// let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(5);
/// // Targets of three pixels over four light indices; pixel 2 cannot see
/// // light 3.
/// let target = |pixel: usize, light: &u32| [[1.0, 2.0, 3.0, 4.0],
///                                           [2.0, 2.0, 2.0, 2.0],
///                                           [4.0, 3.0, 2.0, 0.0]][pixel][*light as usize];
/// // Each pixel's own finished reservoir carries its target at its sample.
/// let own = Finished::new(3u32, 0.4, target(0, &3), 8);
/// let neighbours = [(1, Finished::new(1u32, 0.5, target(1, &1), 8)),
///                   (2, Finished::new(0u32, 0.3, target(2, &0), 8))];
/// let mut combiner = Combiner::pairwise(own, 16).with_cap(64);
/// for (pixel, reservoir) in neighbours {
///     let here = |y: &u32| target(0, y);
///     let there = |y: &u32| target(pixel, y);
///     combiner.add(reservoir, &Identity, here, there, &mut rng);
/// }
/// let combined = combiner.finish(&mut rng);
/// let y = combined.reservoir.sample().unwrap();
/// assert_eq!(combined.reservoir.target(), target(0, y));
/// assert_eq!(combined.reservoir.confidence(), 24);
/// // One per neighbour's sample, one per neighbour at the canonical's.
/// assert_eq!(combined.evaluations, 4);
/// ```
///
/// # Errors
///
/// [`try_add`](Self::try_add) returns [`ReuseError::InvalidTarget`],
/// [`ReuseError::InvalidJacobian`] or
/// [`ReuseError::InvalidContributionWeight`] for a bad value and leaves
/// the combiner unchanged; [`try_finish`](Self::try_finish) returns
/// [`ReuseError::ConfidenceMismatch`] when pairwise neighbours' confidences
/// do not sum to the total given at start,
/// [`ReuseError::CanonicalWithoutConfidence`] for pairwise MIS with a
/// canonical input of confidence 0, and
/// [`ReuseError::InvalidContributionWeight`] when the result's W exceeds
/// `F`'s range.
///
/// # Panics
///
/// [`finish`](Self::finish) panics where `try_finish` returns
/// `ConfidenceMismatch` or `CanonicalWithoutConfidence`: a combination set
/// up wrongly, whose weights are wrong. The `_with_uniform` methods panic
/// for a uniform outside [0, 1), as
/// [`Reservoir::push_with_uniform`](crate::Reservoir::push_with_uniform).
#[derive(Debug, Clone)]
pub struct Combiner<T, F: Weight = f64> {
    weights: ReuseWeights,
    canonical: Finished<T, F>,
    /// The neighbours' total confidence given at start (pairwise).
    declared: u64,
    /// The neighbours' confidences added so far.
    added: u64,
    /// Neighbours added so far.
    neighbours: usize,
    cap: u32,
    /// Pairwise: `Σ_n (M_n/M_Σ) · share_c(n)` of the canonical so far.
    canonical_share: f64,
    /// Samples offered: `None` stands for the canonical's own, which the
    /// combiner keeps (as the stand-in of an empty result).
    selection: Selection<Option<T>>,
    evaluations: u64,
    invalid: u32,
}

/// What one neighbour brings, computed before anything is changed.
struct Added<T> {
    offer: Option<(T, (f64, f64, f64))>,
    share: f64,
    evaluations: u64,
    invalid: u32,
    error: Option<ReuseError>,
}

impl<T> Added<T> {
    /// `x` when it is a valid value, else 0, counted, with `error`.
    fn valid(&mut self, x: f64, error: ReuseError) -> f64 {
        if is_valid_weight(x) {
            x + 0.0
        } else {
            self.invalid += 1;
            self.error.get_or_insert(error);
            0.0
        }
    }
}

impl<T, F: Weight> Combiner<T, F> {
    /// A combiner with constant MIS weights ([`ReuseWeights::Constant`]),
    /// starting from `canonical`, this domain's own reservoir.
    pub fn constant(canonical: Finished<T, F>) -> Self {
        Self::start(ReuseWeights::Constant, canonical, 0)
    }

    /// A combiner with pairwise MIS weights ([`ReuseWeights::Pairwise`]),
    /// starting from `canonical`; `neighbours_confidence` is the sum of
    /// the confidences of the neighbours that will be added (`M_Σ − M_c`).
    pub fn pairwise(canonical: Finished<T, F>, neighbours_confidence: u64) -> Self {
        Self::start(ReuseWeights::Pairwise, canonical, neighbours_confidence)
    }

    /// A combiner with `weights` when they stream (constant and pairwise;
    /// `neighbours_confidence` is used by pairwise only), else `None`.
    pub fn new(
        weights: ReuseWeights,
        canonical: Finished<T, F>,
        neighbours_confidence: u64,
    ) -> Option<Self> {
        weights
            .streams()
            .then(|| Self::start(weights, canonical, neighbours_confidence))
    }

    fn start(weights: ReuseWeights, canonical: Finished<T, F>, declared: u64) -> Self {
        Combiner {
            weights,
            canonical,
            declared,
            added: 0,
            neighbours: 0,
            cap: u32::MAX,
            canonical_share: 0.0,
            selection: Selection::new(),
            evaluations: 0,
            invalid: 0,
        }
    }

    /// The same combiner with the result's confidence capped at `cap`.
    /// Cap a temporal input itself with [`Finished::capped`] before adding
    /// it, so that its weight against the fresh input is bounded.
    pub fn with_cap(self, cap: u32) -> Self {
        Combiner { cap, ..self }
    }

    /// The MIS weights.
    pub fn weights(&self) -> ReuseWeights {
        self.weights
    }

    /// `M_Σ` as the weights use it: the canonical's confidence and the
    /// neighbours' (given at start for pairwise, added so far otherwise).
    fn total(&self) -> f64 {
        let neighbours = match self.weights {
            ReuseWeights::Pairwise => self.declared,
            _ => self.added,
        };
        f64::from(self.canonical.confidence()) + neighbours as f64
    }

    /// What `neighbour` brings; nothing of `self` changes.
    fn weigh<S, H, N>(&self, neighbour: &Finished<T, F>, shift: &S, here: H, there: N) -> Added<T>
    where
        S: Shift<T> + ?Sized,
        H: FnOnce(&T) -> f64,
        N: FnOnce(&T) -> f64,
    {
        let mut a = Added {
            offer: None,
            share: 0.0,
            evaluations: 0,
            invalid: 0,
            error: None,
        };
        let m_n = f64::from(neighbour.confidence());
        if neighbour.confidence() == 0 {
            return a;
        }
        let pairwise = self.weights == ReuseWeights::Pairwise;
        let (m_c, total) = (f64::from(self.canonical.confidence()), self.total());
        let rest = total - m_c;
        let g_c = self.canonical.target().to_f64();
        // M_n / M_Σ, the same quotient in both of pairwise's weights.
        let fraction = m_n / total;
        if let (true, Some(y_c)) = (pairwise, self.canonical.sample()) {
            // q_n: the neighbour's target at the canonical sample, carried
            // into its domain; 0 where the inverse has no image.
            let q = match shift.inverse(y_c) {
                Some((back, jacobian)) => {
                    let jacobian = a.valid(jacobian, ReuseError::InvalidJacobian);
                    a.evaluations += 1;
                    let t = a.valid(there(&back), ReuseError::InvalidTarget);
                    a.valid(t * jacobian, ReuseError::InvalidTarget)
                }
                None => 0.0,
            };
            a.share = fraction * share(m_c, g_c, rest, q);
        }
        let Some(y) = neighbour.sample() else {
            return a;
        };
        let Some((moved, jacobian)) = shift.shift(y) else {
            return a;
        };
        let jacobian = a.valid(jacobian, ReuseError::InvalidJacobian);
        if !(jacobian > 0.0) {
            return a;
        }
        let w = neighbour.contribution_weight().to_f64() * jacobian;
        let w = a.valid(w, ReuseError::InvalidContributionWeight);
        // p̂_n / |J|; a shift of Jacobian 1 (a translation, the identity)
        // leaves it as it is, exactly, without the division.
        let own = match jacobian == 1.0 {
            true => neighbour.target().to_f64(),
            false => neighbour.target().to_f64() / jacobian,
        };
        let own = a.valid(own, ReuseError::InvalidTarget);
        a.evaluations += 1;
        let g = a.valid(here(&moved), ReuseError::InvalidTarget);
        let mis = match self.weights {
            // M_n here; the 1/M_Σ comes with W.
            ReuseWeights::Constant => m_n,
            _ => fraction * share(rest, own, m_c, g),
        };
        a.offer = Some((moved, (mis, g, w)));
        a
    }

    /// Commits what a neighbour of confidence `confidence` brought,
    /// offering its sample by `offer`.
    fn commit(
        &mut self,
        a: Added<T>,
        confidence: u32,
        offer: impl FnOnce(&mut Selection<Option<T>>, Option<T>, (f64, f64, f64), usize),
    ) {
        self.neighbours += 1;
        self.added += u64::from(confidence);
        self.canonical_share += a.share;
        self.evaluations += a.evaluations;
        self.invalid += a.invalid;
        if let Some((sample, weight)) = a.offer {
            offer(&mut self.selection, Some(sample), weight, self.neighbours);
        }
    }

    /// Weighs `neighbour` and, unless `strict` meets a bad value (an
    /// error, leaving the combiner unchanged), commits it, offering its
    /// sample by `offer`.
    fn add_by<S, H, N>(
        &mut self,
        neighbour: Finished<T, F>,
        (shift, here, there): (&S, H, N),
        strict: bool,
        offer: impl FnOnce(&mut Selection<Option<T>>, Option<T>, (f64, f64, f64), usize),
    ) -> Result<(), ReuseError>
    where
        S: Shift<T> + ?Sized,
        H: FnOnce(&T) -> f64,
        N: FnOnce(&T) -> f64,
    {
        let a = self.weigh(&neighbour, shift, here, there);
        if let (true, Some(e)) = (strict, a.error) {
            return Err(e);
        }
        self.commit(a, neighbour.confidence(), offer);
        Ok(())
    }

    /// Adds `neighbour`, a finished reservoir of another domain, moved
    /// here by `shift`: `here(x)` is this domain's target at its shifted
    /// sample x, and `there(y)` the neighbour domain's target at a sample
    /// y of its own (pairwise MIS calls it at the canonical sample moved
    /// there by the inverse shift; constant MIS never). Draws from `rng`.
    pub fn add<S, H, N, R>(
        &mut self,
        neighbour: Finished<T, F>,
        shift: &S,
        here: H,
        there: N,
        rng: &mut R,
    ) where
        S: Shift<T> + ?Sized,
        H: FnOnce(&T) -> f64,
        N: FnOnce(&T) -> f64,
        R: Rng + ?Sized,
    {
        let offer = |s: &mut Selection<_>, y, w, i| s.offer(y, w, i, rng);
        // Not strict: never an error.
        let _ = self.add_by(neighbour, (shift, here, there), false, offer);
    }

    /// [`add`](Self::add), or the first bad value, leaving the combiner
    /// unchanged.
    ///
    /// # Errors
    ///
    /// As stated on the type.
    pub fn try_add<S, H, N, R>(
        &mut self,
        neighbour: Finished<T, F>,
        shift: &S,
        here: H,
        there: N,
        rng: &mut R,
    ) -> Result<(), ReuseError>
    where
        S: Shift<T> + ?Sized,
        H: FnOnce(&T) -> f64,
        N: FnOnce(&T) -> f64,
        R: Rng + ?Sized,
    {
        let offer = |s: &mut Selection<_>, y, w, i| s.offer(y, w, i, rng);
        self.add_by(neighbour, (shift, here, there), true, offer)
    }

    /// [`add`](Self::add), deciding the selection by the caller's uniform
    /// `u` in [0, 1), one per call, as
    /// [`Reservoir::push_with_uniform`](crate::Reservoir::push_with_uniform).
    pub fn add_with_uniform<S, H, N>(
        &mut self,
        neighbour: Finished<T, F>,
        shift: &S,
        here: H,
        there: N,
        u: f64,
    ) where
        S: Shift<T> + ?Sized,
        H: FnOnce(&T) -> f64,
        N: FnOnce(&T) -> f64,
    {
        let offer = uniform_offer(u);
        let _ = self.add_by(neighbour, (shift, here, there), false, offer);
    }

    /// [`add_with_uniform`](Self::add_with_uniform), or the first bad
    /// value, leaving the combiner unchanged.
    ///
    /// # Errors
    ///
    /// As stated on the type.
    pub fn try_add_with_uniform<S, H, N>(
        &mut self,
        neighbour: Finished<T, F>,
        shift: &S,
        here: H,
        there: N,
        u: f64,
    ) -> Result<(), ReuseError>
    where
        S: Shift<T> + ?Sized,
        H: FnOnce(&T) -> f64,
        N: FnOnce(&T) -> f64,
    {
        self.add_by(neighbour, (shift, here, there), true, uniform_offer(u))
    }

    /// The canonical input's resampling weight, `(m_c, p̂(y_c), W_c)`.
    fn canonical_weight(&self) -> (f64, f64, f64) {
        let m_c = f64::from(self.canonical.confidence());
        let mis = match self.weights {
            ReuseWeights::Constant => m_c,
            _ => m_c / self.total() + self.canonical_share,
        };
        let (g, w) = (
            self.canonical.target(),
            self.canonical.contribution_weight(),
        );
        (mis, g.to_f64(), w.to_f64())
    }

    /// The setup's error, if any: pairwise confidences that do not add up,
    /// or a pairwise canonical of confidence 0.
    fn setup_error(&self) -> Option<ReuseError> {
        if self.weights != ReuseWeights::Pairwise {
            None
        } else if self.canonical.confidence() == 0 {
            Some(ReuseError::CanonicalWithoutConfidence)
        } else if self.added != self.declared {
            Some(ReuseError::ConfidenceMismatch)
        } else {
            None
        }
    }

    /// Offers the canonical by `offer` and closes the combination, with
    /// the error of a result's W beyond `F`'s range.
    fn close(
        mut self,
        offer: impl FnOnce(&mut Selection<Option<T>>, (f64, f64, f64)),
    ) -> (Combined<T, F>, Option<ReuseError>) {
        let weight = self.canonical_weight();
        offer(&mut self.selection, weight);
        let total = self.total();
        let confidence = self.canonical.confidence() as u64 + self.added;
        let confidence = saturate(confidence.min(u64::from(self.cap)));
        let divisor = match self.weights {
            ReuseWeights::Constant => total,
            _ => 1.0,
        };
        let canonical = self.canonical;
        let sample = |chosen: Option<Option<T>>| match chosen {
            Some(Some(y)) => y,
            _ => canonical.into_stored(),
        };
        let report = (self.evaluations, self.invalid);
        self.selection
            .finish()
            .into_combined(sample, divisor, confidence, report)
    }

    /// Panics for a combination set up wrongly.
    fn assert_setup(&self) {
        if let Some(e) = self.setup_error() {
            panic!("a pairwise combination set up wrongly: {e}");
        }
    }

    /// Adds the canonical input and finishes the combination (see the
    /// type's docs), drawing from `rng`.
    ///
    /// # Panics
    ///
    /// As stated on the type.
    pub fn finish<R: Rng + ?Sized>(self, rng: &mut R) -> Combined<T, F> {
        self.assert_setup();
        self.finish_parts(rng).0
    }

    /// The combination finished by `rng`, with the error of a W beyond
    /// `F`'s range; the setup is not checked.
    pub(super) fn finish_parts<R: Rng + ?Sized>(
        self,
        rng: &mut R,
    ) -> (Combined<T, F>, Option<ReuseError>) {
        self.close(|s, w| s.offer(None, w, 0, rng))
    }

    /// [`finish`](Self::finish), or the reason the combination or its
    /// result is invalid.
    ///
    /// # Errors
    ///
    /// As stated on the type.
    pub fn try_finish<R: Rng + ?Sized>(self, rng: &mut R) -> Result<Combined<T, F>, ReuseError> {
        self.setup_error().map_or(Ok(()), Err)?;
        strict(self.finish_parts(rng))
    }

    /// [`finish`](Self::finish), deciding by the caller's uniform `u` in
    /// [0, 1).
    ///
    /// # Panics
    ///
    /// As stated on the type.
    pub fn finish_with_uniform(self, u: f64) -> Combined<T, F> {
        let offer = uniform_offer(u);
        self.assert_setup();
        self.close(|s, w| offer(s, None, w, 0)).0
    }

    /// [`finish_with_uniform`](Self::finish_with_uniform), or the reason
    /// the combination or its result is invalid.
    ///
    /// # Errors
    ///
    /// As stated on the type.
    pub fn try_finish_with_uniform(self, u: f64) -> Result<Combined<T, F>, ReuseError> {
        let offer = uniform_offer(u);
        self.setup_error().map_or(Ok(()), Err)?;
        strict(self.close(|s, w| offer(s, None, w, 0)))
    }
}

/// Offers by the caller's uniform `u`, checked at once.
///
/// # Panics
///
/// When `u` is not in [0, 1): a uniform out of range is a bug of the
/// caller's sampler, and would bias every choice.
fn uniform_offer<S>(u: f64) -> impl FnOnce(&mut Selection<S>, S, (f64, f64, f64), usize) {
    assert!((0.0..1.0).contains(&u), "a uniform in [0, 1), not {u}");
    move |s, y, w, i| s.offer_with_uniform(y, w, i, u)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reuse::Identity;
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    fn rng() -> Xoshiro256PlusPlus {
        Xoshiro256PlusPlus::seed_from_u64(0xc0b)
    }

    /// A shift by `offset` lights with Jacobian `j`, or none past 9.
    struct Offset(u32, f64);

    impl Shift<u32> for Offset {
        fn shift(&self, y: &u32) -> Option<(u32, f64)> {
            (*y < 10).then_some((y + self.0, self.1))
        }
        fn inverse(&self, x: &u32) -> Option<(u32, f64)> {
            x.checked_sub(self.0).map(|y| (y, 1.0 / self.1))
        }
    }

    #[test]
    fn uniforms_decide_each_add_and_the_canonical_last() {
        // Constant: w_n = M_n · p̂(x_n) · W'_n; here p̂ ≡ 1, so the weights
        // are 2·1·0.5 = 1 (neighbour 1), 1·1·3 = 3 (neighbour 2) and, at
        // finish, 4·1·0.25 = 1 (canonical): Σw = 5.
        let one = |_: &u32| 1.0;
        for (u, selected) in [
            ([0.5, 0.9, 0.9], 1),
            ([0.5, 0.7, 0.9], 2),
            ([0.5, 0.7, 0.1], 0),
        ] {
            let mut c = Combiner::constant(Finished::new(0u32, 0.25, 1.0, 4));
            c.add_with_uniform(Finished::new(1, 0.5, 1.0, 2), &Identity, one, one, u[0]);
            c.add_with_uniform(Finished::new(2, 3.0, 1.0, 1), &Identity, one, one, u[1]);
            let out = c.finish_with_uniform(u[2]);
            // 0.9 · 4 > 3 keeps neighbour 1, 0.7 · 4 ≤ 3 takes neighbour 2;
            // 0.9 · 5 > 1 keeps either, 0.1 · 5 ≤ 1 takes the canonical.
            assert_eq!(out.selected, Some(selected), "{u:?}");
            assert_eq!(out.reservoir.sample(), Some(&(selected as u32)));
            let p = [1.0, 1.0, 3.0][selected] / 5.0;
            assert!((out.sample_probability - p).abs() < 1e-15);
            // W = Σw / (p̂(y) · M_Σ) = 5 / 7.
            assert_eq!(out.reservoir.contribution_weight(), 5.0 / 7.0);
            assert_eq!((out.reservoir.confidence(), out.evaluations), (7, 2));
            assert!((out.log_weight_sum() - 5f64.ln()).abs() < 1e-15);
        }
    }

    #[test]
    #[should_panic(expected = "a uniform in [0, 1)")]
    fn a_uniform_out_of_range_panics() {
        let mut c = Combiner::constant(Finished::new(0u32, 0.25, 1.0, 4));
        let one = |_: &u32| 1.0;
        c.add_with_uniform(Finished::new(1, 0.5, 1.0, 2), &Identity, one, one, 1.0);
    }

    #[test]
    #[should_panic(expected = "a uniform in [0, 1)")]
    fn a_finishing_uniform_out_of_range_panics() {
        Combiner::constant(Finished::new(0u32, 0.25, 1.0, 4)).finish_with_uniform(f64::NAN);
    }

    #[test]
    fn a_shift_moves_w_and_the_travelling_target() {
        // Neighbour (y = 2, W = 0.5, p̂ = 4, M = 3) moved by +5 with |J| = 2:
        // x = 7, W' = 1, p̂' = 2. Pairwise, canonical (y_c = 6, W = 1,
        // p̂ = 1, M = 1), here ≡ 2, and `there` at T⁻¹(6) = 1 gives 3, so
        // q = 3 · 1/2. M_Σ = 4, rest = 3:
        // m_n = 3/4 · 3·2 / (3·2 + 1·2) = 9/16,
        // m_c = 1/4 + 3/4 · 1·1 / (1·1 + 3·1.5) = 1/4 + 3/22.
        let here = |_: &u32| 2.0;
        let there = |y: &u32| if *y == 1 { 3.0 } else { f64::NAN };
        let mut c = Combiner::pairwise(Finished::new(6u32, 1.0, 1.0, 1), 3);
        c.add_with_uniform(
            Finished::new(2, 0.5, 4.0, 3),
            &Offset(5, 2.0),
            here,
            there,
            0.5,
        );
        let (w_n, w_c) = (9.0 / 16.0 * 2.0 * 1.0, (0.25 + 3.0 / 22.0) * 1.0 * 1.0);
        for (u, selected) in [(0.99, 1), (0.01, 0)] {
            let out = c.clone().finish_with_uniform(u);
            assert_eq!(out.selected, Some(selected));
            let g: f64 = [1.0, 2.0][selected];
            let w = out.reservoir.contribution_weight();
            assert!((w / ((w_n + w_c) / g) - 1.0).abs() < 1e-15, "{w}");
            assert_eq!(out.reservoir.target(), g);
            assert_eq!((out.evaluations, out.invalid), (2, 0));
        }
    }

    #[test]
    fn bad_values_count_as_zero_and_try_add_refuses_them() {
        let good = |_: &u32| 1.0;
        // The count: both Jacobians where NaN or negative (the inverse's
        // is 1/J), the shift's alone where infinite (the inverse's is 0).
        for (shift, here, error, count) in [
            (Offset(0, f64::NAN), 1.0, ReuseError::InvalidJacobian, 2),
            (Offset(0, -1.0), 1.0, ReuseError::InvalidJacobian, 2),
            (
                Offset(0, f64::INFINITY),
                1.0,
                ReuseError::InvalidJacobian,
                1,
            ),
            (Offset(0, 1.0), f64::NAN, ReuseError::InvalidTarget, 1),
            (Offset(0, 1.0), -1.0, ReuseError::InvalidTarget, 1),
            (
                Offset(0, 1e300),
                1.0,
                ReuseError::InvalidContributionWeight,
                1,
            ),
        ] {
            let canonical = Finished::new(0u32, 0.5, 1.0, 2);
            let neighbour = Finished::new(1u32, 1e10, 1.0, 2);
            let mut c = Combiner::pairwise(canonical, 2);
            let before = format!("{c:?}");
            let r = c.try_add(neighbour, &shift, |_: &u32| here, good, &mut rng());
            assert_eq!(r, Err(error), "{}", shift.1);
            assert_eq!(format!("{c:?}"), before, "try_add left it unchanged");
            c.add(neighbour, &shift, |_: &u32| here, good, &mut rng());
            let out = c.finish(&mut rng());
            assert_eq!(out.selected, Some(0), "{}", shift.1);
            assert_eq!(out.invalid, count, "{}", shift.1);
        }
        // A Jacobian of 0: the shifted W is 0, nothing to offer, nothing
        // invalid, and `here` is not called.
        let mut c = Combiner::constant(Finished::new(0u32, 0.5, 1.0, 2));
        let never = |_: &u32| -> f64 { unreachable!("no sample to weigh") };
        c.add(
            Finished::new(1u32, 1.0, 1.0, 2),
            &Offset(0, 0.0),
            never,
            good,
            &mut rng(),
        );
        let out = c.finish(&mut rng());
        assert_eq!(
            (out.selected, out.invalid, out.evaluations),
            (Some(0), 0, 0)
        );
        // A neighbour's target that is bad at the canonical's sample.
        let mut c = Combiner::pairwise(Finished::new(0u32, 0.5, 1.0, 2), 2);
        let neighbour = Finished::new(1u32, 1.0, 1.0, 2);
        let r = c.try_add(neighbour, &Identity, good, |_: &u32| f64::NAN, &mut rng());
        assert_eq!(r, Err(ReuseError::InvalidTarget));
        assert!(
            c.try_add(neighbour, &Identity, good, good, &mut rng())
                .is_ok()
        );
        assert_eq!(c.try_finish(&mut rng()).map(|c| c.invalid), Ok(0));
    }

    #[test]
    fn pairwise_confidences_must_add_up() {
        let one = |_: &u32| 1.0;
        let canonical = Finished::new(0u32, 0.5, 1.0, 2);
        let mut c = Combiner::pairwise(canonical, 5);
        c.add(
            Finished::new(1, 1.0, 1.0, 3),
            &Identity,
            one,
            one,
            &mut rng(),
        );
        assert_eq!(
            c.clone().try_finish(&mut rng()),
            Err(ReuseError::ConfidenceMismatch)
        );
        c.add(Finished::empty(9, 2), &Identity, one, one, &mut rng());
        let out = c.try_finish(&mut rng()).unwrap();
        assert_eq!(out.reservoir.confidence(), 7);
        let lone = Combiner::pairwise(Finished::new(0u32, 0.5, 1.0, 0), 0);
        assert_eq!(
            lone.try_finish(&mut rng()),
            Err(ReuseError::CanonicalWithoutConfidence)
        );
        // Constant needs no total.
        let c = Combiner::constant(Finished::new(0u32, 0.5, 1.0, 0));
        assert!(c.try_finish(&mut rng()).unwrap().reservoir.is_empty());
    }

    #[test]
    #[should_panic(expected = "set up wrongly")]
    fn finish_panics_on_confidences_that_do_not_add_up() {
        Combiner::pairwise(Finished::new(0u32, 0.5, 1.0, 2), 1).finish(&mut rng());
    }

    #[test]
    #[should_panic(expected = "set up wrongly")]
    fn finish_with_uniform_panics_on_confidences_that_do_not_add_up() {
        Combiner::pairwise(Finished::new(0u32, 0.5, 1.0, 2), 1).finish_with_uniform(0.5);
    }

    #[test]
    fn only_constant_and_pairwise_stream() {
        let f = Finished::new(0u32, 0.5, 1.0, 2);
        for weights in ReuseWeights::ALL {
            let c = Combiner::new(weights, f, 0);
            assert_eq!(c.is_some(), weights.streams());
            if let Some(c) = c {
                assert_eq!(c.weights(), weights);
            }
        }
    }

    #[test]
    fn a_result_lost_in_f32_is_counted_and_empty() {
        // The canonical (W = 1e-37, p̂ = 1, M = 1), taken by the uniform 0,
        // against a neighbour of confidence u32::MAX: W ≈ 1e-37 / 2³² in
        // f64, which rounds to 0 in f32; the stand-in is the sample.
        let canonical = Finished::<u32, f32>::new(3, 1e-37, 1.0, 1);
        let one = |_: &u32| 1.0;
        let mut c = Combiner::constant(canonical).with_cap(1);
        let far = Finished::new(4, 1e-40, 1.0, u32::MAX);
        c.add(far, &Identity, |_: &u32| 1e-30, one, &mut rng());
        let out = c.try_finish_with_uniform(0.0).unwrap();
        assert_eq!((out.selected, out.reservoir.is_empty()), (Some(0), true));
        assert_eq!((out.invalid, out.reservoir.confidence()), (1, 1));
        assert_eq!(*out.reservoir.stored(), 3);
        // Beyond f32::MAX it is an error for try_finish: the canonical,
        // taken by the uniform 0, has W = (1e30 + 1e-30) / (1e-30 · 2).
        let canonical = Finished::<u32, f32>::new(3, 1.0, 1e-30, 1);
        let mut c = Combiner::constant(canonical);
        let neighbour = Finished::new(4, 1e30, 1.0, 1);
        c.try_add_with_uniform(neighbour, &Identity, one, one, 0.5)
            .unwrap();
        assert_eq!(
            c.clone().try_finish_with_uniform(0.0),
            Err(ReuseError::InvalidContributionWeight)
        );
        let out = c.clone().finish_with_uniform(0.0);
        assert_eq!((out.selected, out.reservoir.is_empty()), (Some(0), true));
        assert_eq!((out.invalid, *out.reservoir.stored()), (1, 3));
        let out = c.try_finish_with_uniform(0.9).unwrap();
        assert_eq!(out.reservoir.contribution_weight(), 5e29);
        let mut c = Combiner::constant(canonical);
        let r = c.try_add_with_uniform(neighbour, &Identity, |_: &u32| -1.0, one, 0.5);
        assert_eq!(r, Err(ReuseError::InvalidTarget));
    }
}
