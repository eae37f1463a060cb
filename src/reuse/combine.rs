//! The slice form of reuse: every input at once, under any weighting.

use alloc::vec::Vec;
use core::cell::RefCell;

use rand::Rng;

use super::selection::Selection;
use super::weights::valid_target;
use super::{Combined, Combiner, Finished, Identity, ReuseWeights, strict};
use crate::error::ReuseError;
use crate::weight::Weight;

/// Combines finished reservoirs from other domains into one for this
/// domain, all at once: generalised RIS over their samples (ReSTIR's
/// spatial and temporal reuse), under any of the four [`ReuseWeights`].
///
/// # Algorithm
///
/// Input i brings `(y_i, W_i, p̂_i(y_i), M_i)`, its sample already
/// expressed in this domain ([`Finished::shifted`]). Its resampling weight
/// is `w_i = m_i(y_i) · p̂(y_i) · W_i`, with `p̂` this domain's target (the
/// canonical input's) and `m_i` the MIS weights of [`ReuseWeights`]; one
/// input is selected with probability `w_i / Σw`, and the result is
/// `W = Σw / p̂(y)` (divided by ΣM for [`ReuseWeights::Constant`] and by Z
/// for [`ReuseWeights::Z`]), of confidence `ΣM_i` under the M-cap
/// (Lin et al. 2022, eq. 8 and 11; Bitterli et al. 2020, Alg. 4 and 6).
///
/// Constant and pairwise weights stream: for them this is a
/// [`Combiner`] started from the canonical input, with every other input
/// added in order by the [`Identity`] shift (the canonical's weight enters
/// last). Z and balance, which need every domain's target at the selected
/// or at every sample, are computed here.
///
/// `target(j, y)` is the target of input j's domain at y, carried back into
/// that domain by the caller (a neighbour pixel's target at the same light
/// point, or the previous frame's target before the light moved), with the
/// Jacobian of that map folded in; `target(canonical, y)` is this domain's.
/// An input's target at its own sample is the one it carries and is not
/// asked for. A target that is NaN, negative or infinite counts in
/// [`Combined::invalid`] and as 0: its sample is never selected, and it
/// gives no MIS weight.
///
/// The weights are products of three factors that may overflow `f64`
/// (`W` and `p̂` near `f64::MAX`) or underflow it (subnormal targets), so
/// they are kept as mantissa and exponent and scaled by a common power of
/// two before the reservoir sees them; `W` is formed from the same parts.
/// It is finite whenever its true value is, and 0 for an empty result.
///
/// # Performance
///
/// The target evaluations of the weighting ([`ReuseWeights`]); the
/// reservoir's random numbers, about `ln s` for `s` inputs with a sample.
/// Memory: the balance heuristic's buffer of k entries, kept by the
/// `Reuse` for the next call, so that a renderer that keeps one `Reuse`
/// per thread allocates nothing per pixel.
///
/// # Example
///
/// ```
/// use rand::SeedableRng;
/// use ris::reuse::{Finished, Reuse, ReuseWeights};
///
/// let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(5);
/// // Targets of three pixels over four light indices; pixel 2 cannot see
/// // light 3.
/// let target = |pixel: usize, light: &u32| [[1.0, 2.0, 3.0, 4.0],
///                                           [2.0, 2.0, 2.0, 2.0],
///                                           [4.0, 3.0, 2.0, 0.0]][pixel][*light as usize];
/// let inputs = [
///     Finished::new(3u32, 0.4, target(0, &3), 8), // this pixel's own, canonical
///     Finished::new(1u32, 0.5, target(1, &1), 8),
///     Finished::new(0u32, 0.3, target(2, &0), 8),
/// ];
/// let mut reuse = Reuse::new(ReuseWeights::Balance).with_cap(64);
/// let combined = reuse.combine(&inputs, 0, target, &mut rng);
/// let y = combined.reservoir.sample().unwrap();
/// assert_eq!(combined.reservoir.target(), target(0, y));
/// assert_eq!(combined.reservoir.confidence(), 24);
/// // k − 1 = 2 per sample: O(k²).
/// assert_eq!(combined.evaluations, 6);
/// ```
///
/// # Errors
///
/// [`try_combine`](Self::try_combine) returns [`ReuseError::NoCanonical`]
/// when `canonical` is not an input's index,
/// [`ReuseError::CanonicalWithoutConfidence`] for pairwise weights with a
/// canonical input of confidence 0, and
/// [`ReuseError::InvalidContributionWeight`] when the result's W exceeds
/// `F`'s range.
///
/// # Panics
///
/// [`combine`](Self::combine) panics where `try_combine` returns
/// `NoCanonical` or `CanonicalWithoutConfidence`; a W beyond `F`'s range
/// empties its result instead, counted in [`Combined::invalid`].
#[derive(Debug, Clone)]
pub struct Reuse {
    weights: ReuseWeights,
    cap: u32,
    /// The domains' targets at one sample, for the balance heuristic.
    values: Vec<f64>,
}

impl Reuse {
    /// A combiner with the MIS weights `weights` and no M-cap.
    pub fn new(weights: ReuseWeights) -> Reuse {
        Reuse {
            weights,
            cap: u32::MAX,
            values: Vec::new(),
        }
    }

    /// The same combiner with the result's confidence capped at `cap`.
    /// Cap a temporal input itself with [`Finished::capped`] before
    /// combining, so that its weight against the fresh input is bounded.
    pub fn with_cap(self, cap: u32) -> Reuse {
        Reuse { cap, ..self }
    }

    /// The MIS weights.
    pub fn weights(&self) -> ReuseWeights {
        self.weights
    }

    /// Combines `inputs` into one finished reservoir for the domain of
    /// `inputs[canonical]`, calling `target(j, y)` for the targets (see
    /// the type's docs).
    ///
    /// # Panics
    ///
    /// As stated on the type.
    pub fn combine<T, F, G, R>(
        &mut self,
        inputs: &[Finished<T, F>],
        canonical: usize,
        target: G,
        rng: &mut R,
    ) -> Combined<T, F>
    where
        T: Clone,
        F: Weight,
        G: FnMut(usize, &T) -> f64,
        R: Rng + ?Sized,
    {
        match self.combined(inputs, canonical, target, rng) {
            Ok((c, _)) => c,
            Err(e) => panic!("a combination set up wrongly: {e}"),
        }
    }

    /// [`combine`](Self::combine), or the reason the combination or its
    /// result is invalid.
    ///
    /// # Errors
    ///
    /// As stated on the type.
    pub fn try_combine<T, F, G, R>(
        &mut self,
        inputs: &[Finished<T, F>],
        canonical: usize,
        target: G,
        rng: &mut R,
    ) -> Result<Combined<T, F>, ReuseError>
    where
        T: Clone,
        F: Weight,
        G: FnMut(usize, &T) -> f64,
        R: Rng + ?Sized,
    {
        strict(self.combined(inputs, canonical, target, rng)?)
    }

    /// The combination, with the error of a W beyond `F`'s range; the
    /// errors of the setup.
    fn combined<T, F, G, R>(
        &mut self,
        inputs: &[Finished<T, F>],
        canonical: usize,
        target: G,
        rng: &mut R,
    ) -> Result<(Combined<T, F>, Option<ReuseError>), ReuseError>
    where
        T: Clone,
        F: Weight,
        G: FnMut(usize, &T) -> f64,
        R: Rng + ?Sized,
    {
        let Some(own) = inputs.get(canonical) else {
            return Err(ReuseError::NoCanonical);
        };
        if self.weights == ReuseWeights::Pairwise && own.confidence() == 0 {
            return Err(ReuseError::CanonicalWithoutConfidence);
        }
        let others: u64 = (inputs.iter().enumerate())
            .filter(|&(i, _)| i != canonical)
            .map(|(_, f)| u64::from(f.confidence()))
            .sum();
        if let Some(mut combiner) = Combiner::new(self.weights, own.clone(), others) {
            combiner = combiner.with_cap(self.cap);
            // Both targets of an add call the one `target`, never at once.
            let target = RefCell::new(target);
            for (j, input) in inputs.iter().enumerate().filter(|&(j, _)| j != canonical) {
                let here = |y: &T| (target.borrow_mut())(canonical, y);
                let there = |y: &T| (target.borrow_mut())(j, y);
                combiner.add(input.clone(), &Identity, here, there, rng);
            }
            let (mut c, e) = combiner.finish_parts(rng);
            // The combiner's n-th neighbour is input n − 1, or n after the
            // canonical.
            c.selected = c.selected.map(|n| match n {
                0 => canonical,
                n if n <= canonical => n - 1,
                n => n,
            });
            return Ok((c, e));
        }
        Ok(self.not_streaming(inputs, canonical, target, rng))
    }

    /// Z and balance: every input's weight, then W.
    fn not_streaming<T, F, G, R>(
        &mut self,
        inputs: &[Finished<T, F>],
        canonical: usize,
        mut target: G,
        rng: &mut R,
    ) -> (Combined<T, F>, Option<ReuseError>)
    where
        T: Clone,
        F: Weight,
        G: FnMut(usize, &T) -> f64,
        R: Rng + ?Sized,
    {
        let total: u64 = inputs.iter().map(|i| u64::from(i.confidence())).sum();
        // The inputs whose domains weigh in: positive confidence, or the
        // canonical, whose target is this domain's.
        let active = |j: usize| j == canonical || inputs[j].confidence() > 0;
        let (mut evaluations, mut invalid) = (0u64, 0u32);
        let mut eval = |j: usize, y: &T, invalid: &mut u32| {
            evaluations += 1;
            valid_target(target(j, y), invalid)
        };
        let mut selection = Selection::new();
        for (i, input) in inputs.iter().enumerate() {
            let Some(y) = input.sample() else { continue };
            if input.confidence() == 0 {
                continue;
            }
            let m_i = f64::from(input.confidence());
            let own = input.target().to_f64();
            let g = match i {
                _ if i == canonical => own,
                _ => eval(canonical, y, &mut invalid),
            };
            let mis = match self.weights {
                // M_i here; the 1/Z comes with W.
                ReuseWeights::Z => m_i,
                _ => {
                    // Balance: m_i = M_i p̂_i(y) / Σ_j M_j p̂_j(y), scaled
                    // by the largest p̂_j(y) so that nothing overflows.
                    self.values.clear();
                    for j in 0..inputs.len() {
                        let v = match j {
                            _ if j == canonical => g,
                            _ if j == i => own,
                            _ if !active(j) => 0.0,
                            _ => eval(j, y, &mut invalid),
                        };
                        self.values.push(v);
                    }
                    let top = self.values.iter().fold(0.0, |a: f64, &b| a.max(b));
                    let denominator: f64 = (self.values.iter().zip(inputs))
                        .map(|(&v, input)| f64::from(input.confidence()) * (v / top))
                        .sum();
                    m_i * (self.values[i] / top) / denominator
                }
            };
            let w = input.contribution_weight().to_f64();
            selection.offer(i, (mis, g, w), i, rng);
        }
        let selected = selection.finish();
        let divisor = match (self.weights, &selected.chosen) {
            (ReuseWeights::Z, &Some((s, _))) => {
                // Z: the confidence of the domains that could have produced
                // y; the canonical's target at y is the positive p̂(y).
                let y = inputs[s].stored();
                let mut z = f64::from(inputs[canonical].confidence());
                for (j, input) in inputs.iter().enumerate() {
                    if j != canonical && input.confidence() > 0 && eval(j, y, &mut invalid) > 0.0 {
                        z += f64::from(input.confidence());
                    }
                }
                z
            }
            _ => 1.0,
        };
        let confidence = u32::try_from(total.min(u64::from(self.cap))).unwrap_or(u32::MAX);
        let sample = |s: Option<usize>| inputs[s.unwrap_or(canonical)].stored().clone();
        selected.into_combined(sample, divisor, confidence, (evaluations, invalid))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use alloc::vec;
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    fn rng() -> Xoshiro256PlusPlus {
        Xoshiro256PlusPlus::seed_from_u64(0x7e5)
    }

    /// Domain j's target at light y: positive but where `(j + y) % 4 == 3`.
    fn target(j: usize, y: &u32) -> f64 {
        if (j + *y as usize) % 4 == 3 {
            0.0
        } else {
            1.0 + (j as f64) * 0.5 + f64::from(*y)
        }
    }

    /// Input `j`'s finished reservoir of sample y, carrying its domain's
    /// target at y.
    fn at(j: usize, y: u32, w: f64, m: u32) -> Finished<u32> {
        Finished::new(y, w, target(j, &y), m)
    }

    /// The documented count: s samples, s' of them neighbours', k active
    /// inputs (the canonical always).
    fn expected_evaluations(
        weights: ReuseWeights,
        inputs: &[Finished<u32>],
        canonical: usize,
        selected: Option<usize>,
    ) -> u64 {
        let with_sample = |i: &Finished<u32>| !i.is_empty() && i.confidence() > 0;
        let s = inputs.iter().filter(|i| with_sample(i)).count() as u64;
        let k = (inputs.iter().enumerate())
            .filter(|&(j, i)| j == canonical || i.confidence() > 0)
            .count() as u64;
        let own = with_sample(&inputs[canonical]);
        let s_n = s - u64::from(own);
        match (weights, selected) {
            (ReuseWeights::Constant, _) => s_n,
            (ReuseWeights::Z, None) => s_n,
            (ReuseWeights::Z, Some(_)) => s_n + k - 1,
            (ReuseWeights::Balance, _) => s * (k - 1),
            _ => s_n + if own { k - 1 } else { 0 },
        }
    }

    #[test]
    fn target_evaluations_are_as_documented() {
        let sets: [Vec<Finished<u32>>; 4] = [
            vec![at(0, 0, 0.5, 4)],
            vec![at(0, 0, 0.5, 4), at(1, 1, 0.2, 2), at(2, 2, 0.1, 8)],
            // An empty neighbour that still has confidence, one of
            // confidence 0, and an empty canonical.
            vec![
                Finished::empty(0, 3),
                at(1, 1, 0.2, 2),
                Finished::empty(0, 5),
                at(3, 2, 0.9, 0),
                at(4, 3, 0.4, 1),
            ],
            vec![at(0, 1, 0.3, 1), Finished::empty(0, 0), at(2, 0, 0.0, 2)],
        ];
        let mut rng = rng();
        for weights in ReuseWeights::ALL {
            for inputs in &sets {
                for canonical in 0..inputs.len() {
                    let mut reuse = Reuse::new(weights);
                    let mut calls = 0;
                    let counted = |j: usize, y: &u32| {
                        calls += 1;
                        target(j, y)
                    };
                    let Ok(c) = reuse.try_combine(inputs, canonical, counted, &mut rng) else {
                        assert_eq!(weights, ReuseWeights::Pairwise);
                        assert_eq!(inputs[canonical].confidence(), 0);
                        continue;
                    };
                    let expected = expected_evaluations(weights, inputs, canonical, c.selected);
                    assert_eq!(c.evaluations, calls, "{weights:?} {inputs:?} {canonical}");
                    assert_eq!(calls, expected, "{weights:?} {inputs:?} {canonical}");
                }
            }
        }
    }

    #[test]
    fn the_canonical_alone_keeps_its_w() {
        // One input: every m_c is 1 (ΣM = Z = M_c), so W = m·p̂·W/p̂ = W.
        for weights in ReuseWeights::ALL {
            for (y, w) in [(0u32, 0.37), (1, 1e300), (2, 3e-310)] {
                let inputs = [at(0, y, w, 7)];
                let c = Reuse::new(weights).combine(&inputs, 0, target, &mut rng());
                let rel = c.reservoir.contribution_weight() / w - 1.0;
                assert!(rel.abs() < 1e-15, "{weights:?} {w}: {rel}");
                assert_eq!(c.reservoir.sample(), Some(&y));
                assert_eq!((c.selected, c.sample_probability), (Some(0), 1.0));
                assert_eq!(c.reservoir.target(), target(0, &y));
                assert_eq!(c.evaluations, 0, "its target travels");
            }
        }
    }

    #[test]
    fn empty_zero_and_invalid_inputs_are_never_selected() {
        // Light 3 has target 0 in domain 0; NaN, negative and infinite
        // targets come from a target function that returns them for
        // lights 4 to 6 (whose own targets, travelling, are valid).
        let bad = |j: usize, y: &u32| match y {
            4 => f64::NAN,
            5 => -2.0,
            6 => f64::INFINITY,
            _ => target(j, y),
        };
        let inputs = [
            at(0, 0, 0.0, 4),
            Finished::empty(0, 9),
            at(2, 3, 1.0, 2),
            Finished::new(4, 1.0, 1.0, 2),
            Finished::new(5, 1.0, 1.0, 2),
            Finished::new(6, 1.0, 1.0, 2),
            at(6, 2, 0.25, 0),
            at(7, 1, 0.5, 3),
        ];
        for weights in ReuseWeights::ALL {
            let mut reuse = Reuse::new(weights).with_cap(20);
            let mut stream = rng();
            for _ in 0..200 {
                let c = reuse.combine(&inputs, 0, bad, &mut stream);
                assert_eq!(c.selected, Some(7), "{weights:?}");
                assert_eq!(c.reservoir.sample(), Some(&1));
                assert_eq!(c.reservoir.confidence(), 20);
                assert!(c.invalid >= 3, "{weights:?}: {}", c.invalid);
                assert!(c.reservoir.contribution_weight().is_finite());
            }
            let nothing = [Finished::empty(8u32, 3), at(1, 4, 1.0, 1)];
            let c = reuse.combine(&nothing, 0, bad, &mut rng());
            assert!(c.reservoir.is_empty());
            assert_eq!(c.reservoir.confidence(), 4);
            // The canonical's stand-in is kept.
            assert_eq!(*c.reservoir.stored(), 8);
            assert_eq!((c.selected, c.reservoir.target()), (None, 0.0));
            assert_eq!(c.log_weight_sum(), f64::NEG_INFINITY);
        }
    }

    #[test]
    fn weights_near_the_limits_give_the_exact_w() {
        // Two inputs of one domain (same target): for constant, Z and
        // balance weights, W = (M₁p̂₁W₁ + M₂p̂₂W₂) / (ΣM · p̂(y)) in exact arithmetic; here
        // the weights' products pass f64::MAX or fall below its subnormals.
        let same = |_: usize, y: &u32| if *y == 0 { 4.0 } else { 2.0 };
        let tiny = |_: usize, y: &u32| if *y == 0 { 5e-324 } else { 1e-320 };
        for (t, w0, w1) in [
            (
                &same as &dyn Fn(usize, &u32) -> f64,
                f64::MAX,
                f64::MAX / 2.0,
            ),
            (&tiny, 1e-10, 3e-10),
            (&tiny, f64::MAX, f64::MAX),
        ] {
            for weights in [
                ReuseWeights::Constant,
                ReuseWeights::Z,
                ReuseWeights::Balance,
            ] {
                let inputs = [
                    Finished::new(0, w0, t(0, &0), 1),
                    Finished::new(1, w1, t(1, &1), 3),
                ];
                let c = Reuse::new(weights).combine(&inputs, 0, t, &mut rng());
                let (g0, g1) = (t(0, &0), t(0, &1));
                let y = *c.reservoir.sample().unwrap();
                let g = if y == 0 { g0 } else { g1 };
                // In logs, exact enough to 1e-12.
                let l0 = g0.ln() + w0.ln();
                let l1 = 3f64.ln() + g1.ln() + w1.ln();
                let top = l0.max(l1);
                let log_sum = top + ((l0 - top).exp() + (l1 - top).exp()).ln();
                let expected = log_sum - 4f64.ln() - g.ln();
                let got = c.reservoir.contribution_weight().ln();
                assert!(
                    (got - expected).abs() < 1e-12,
                    "{weights:?}: {got} vs {expected}"
                );
                // Σw carries M_i for constant and Z, M_i/ΣM for the others.
                let log_weights = match weights {
                    ReuseWeights::Z | ReuseWeights::Constant => log_sum,
                    _ => log_sum - 4f64.ln(),
                };
                assert!((c.log_weight_sum() - log_weights).abs() < 1e-12);
            }
        }
        // A true W beyond f64::MAX is counted and empties the result (an
        // error from try_combine), not a silent +inf: with constant
        // weights, selecting input 0 (probability 1/4) gives
        // W = (p̂₀W₀ + p̂₁W₁) / (2 p̂₀) = 2·f64::MAX.
        let g = |_: usize, y: &u32| if *y == 0 { 1e-300 } else { 1.0 };
        let inputs = [
            Finished::new(0u32, f64::MAX, 1e-300, 1),
            Finished::new(1u32, 3e-300 * f64::MAX, 1.0, 1),
        ];
        for weights in [ReuseWeights::Constant, ReuseWeights::Z] {
            let mut reuse = Reuse::new(weights);
            let mut rng = rng();
            let mut errors = 0;
            for _ in 0..64 {
                let plain = reuse.combine(&inputs, 0, g, &mut rng.clone());
                match reuse.try_combine(&inputs, 0, g, &mut rng) {
                    Ok(c) => {
                        assert_eq!((c.selected, plain), (Some(1), c));
                        let w = c.reservoir.contribution_weight();
                        let exact = (1e-300 * f64::MAX + 3e-300 * f64::MAX) / 2.0;
                        assert!((w / exact - 1.0).abs() < 1e-12, "{w} vs {exact}");
                    }
                    Err(e) => {
                        assert_eq!(e, ReuseError::InvalidContributionWeight);
                        assert_eq!((plain.selected, plain.invalid), (Some(0), 1));
                        assert!(plain.reservoir.is_empty());
                        errors += 1;
                    }
                }
            }
            // P(no error in 64) = (3/4)^64 ≈ 1e-8.
            assert!(errors > 0);
        }
    }

    #[test]
    fn a_weight_of_zero_leaves_the_scale_to_the_others() {
        // Input 0 brings W = 1e300 at a light that this domain's target
        // (canonical 1) gives 0. It may not set the common power of two:
        // the canonical's weight, about 2^-995, would fall 2^1990 below
        // it, to nothing.
        let t = |j: usize, y: &u32| match (j, *y) {
            (1, 0) => 0.0,
            _ => 1.0,
        };
        for weights in ReuseWeights::ALL {
            let inputs = [
                Finished::new(0, 1e300, 1.0, 1),
                Finished::new(1, 1e-300, 1.0, 1),
            ];
            let c = Reuse::new(weights).combine(&inputs, 1, t, &mut rng());
            assert_eq!(c.selected, Some(1), "{weights:?}");
            assert!(c.reservoir.contribution_weight() > 0.0, "{weights:?}");
        }
    }

    #[test]
    fn a_sample_no_domain_could_produce_is_selected_but_empty() {
        // 1/Z with a canonical of confidence 0: the neighbour's sample has
        // a positive target here, but the target function gives none in
        // its own domain, against the target it carries; Z = 0. The
        // selection stands, and nothing is reused (no W of 0/0).
        let contradicting = |j: usize, _: &u32| if j == 0 { 2.0 } else { 0.0 };
        let inputs = [Finished::empty(7, 0), Finished::new(3, 0.5, 1.0, 4)];
        let c = Reuse::new(ReuseWeights::Z)
            .with_cap(3)
            .try_combine(&inputs, 0, contradicting, &mut rng())
            .unwrap();
        assert_eq!((c.selected, c.sample_probability), (Some(1), 1.0));
        assert!(c.reservoir.is_empty());
        assert_eq!((c.reservoir.confidence(), c.invalid), (3, 0));
        assert_eq!(c.reservoir.target(), 0.0);
        assert!((c.log_weight_sum() - (4.0f64 * 2.0 * 0.5).ln()).abs() < 1e-15);
    }

    #[test]
    fn errors_are_typed() {
        let inputs = [at(0, 0, 1.0, 0), at(1, 1, 1.0, 2)];
        for weights in ReuseWeights::ALL {
            let mut reuse = Reuse::new(weights);
            assert_eq!(
                reuse.try_combine(&inputs, 2, target, &mut rng()),
                Err(ReuseError::NoCanonical)
            );
            let c = reuse.try_combine(&inputs, 0, target, &mut rng());
            if weights == ReuseWeights::Pairwise {
                assert_eq!(c, Err(ReuseError::CanonicalWithoutConfidence));
            } else {
                assert_eq!(c.unwrap().selected, Some(1));
            }
        }
        assert_eq!(Reuse::new(ReuseWeights::Z).weights(), ReuseWeights::Z);
    }

    #[test]
    #[should_panic(expected = "canonical input's index")]
    fn a_canonical_out_of_range_panics() {
        let inputs = [at(0, 0, 1.0, 1)];
        Reuse::new(ReuseWeights::Constant).combine(&inputs, 1, target, &mut rng());
    }

    #[test]
    #[should_panic(expected = "confidence at least 1")]
    fn a_pairwise_canonical_without_confidence_panics() {
        let inputs = [at(0, 0, 1.0, 0), at(1, 1, 1.0, 1)];
        Reuse::new(ReuseWeights::Pairwise).combine(&inputs, 0, target, &mut rng());
    }

    #[test]
    fn f32_results_round_once() {
        // The same inputs in f32 and f64 select alike (same weights once
        // widened), and the f32 W is the f64 one rounded.
        let wide = [at(0, 0, 0.75, 3), at(1, 1, 0.5, 2), at(2, 2, 0.25, 4)];
        let narrow: Vec<Finished<u32, f32>> = (wide.iter())
            .map(|f| {
                let w = f.contribution_weight() as f32;
                Finished::new(*f.stored(), w, f.target() as f32, f.confidence())
            })
            .collect();
        let wide: Vec<Finished<u32>> = (narrow.iter())
            .map(|f| {
                let (w, g) = (f.contribution_weight(), f.target());
                Finished::new(*f.stored(), f64::from(w), f64::from(g), f.confidence())
            })
            .collect();
        for weights in ReuseWeights::ALL {
            for seed in 0..16 {
                let mut a = Xoshiro256PlusPlus::seed_from_u64(seed);
                let mut b = a.clone();
                let c64 = Reuse::new(weights).combine(&wide, 1, target, &mut a);
                let c32 = Reuse::new(weights).combine(&narrow, 1, target, &mut b);
                assert_eq!(c64.selected, c32.selected);
                let w = c64.reservoir.contribution_weight() as f32;
                assert_eq!(c32.reservoir.contribution_weight(), w, "{weights:?}");
            }
        }
    }
}
