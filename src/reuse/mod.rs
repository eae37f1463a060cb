//! Reuse of finished reservoirs across domains (pixels, frames): ReSTIR's
//! spatial and temporal reuse, as generalised RIS.
//!
//! - [`Finished`]: a reservoir's sample, its contribution weight W and its
//!   confidence M, in 16 bytes for a `u32` sample;
//! - [`Reuse`]: combines finished reservoirs from several domains into one
//!   for this domain, with one of four [`ReuseWeights`];
//! - [`Combined`]: the result, with its probability and its cost.
//!
//! The library holds no geometry: the caller moves samples between domains
//! (a shift map, with [`Finished::shifted`]) and evaluates each domain's
//! target where the weights need it.

use alloc::vec::Vec;
mod finished;
mod weights;

use rand::Rng;

use crate::Reservoir;
use crate::error::ReuseError;
use crate::float::{ldexp, scaled_product, scaled_quotient};

pub use finished::Finished;
pub use weights::ReuseWeights;
use weights::{share, valid_target};

/// Combines finished reservoirs from other domains into one for this
/// domain: generalised RIS over their samples (ReSTIR's spatial and
/// temporal reuse).
///
/// # Algorithm
///
/// Input i brings `(y_i, W_i, M_i)`, its sample already expressed in this
/// domain. Its resampling weight is `w_i = m_i(y_i) · p̂(y_i) · W_i`, with
/// `p̂` this domain's target (the canonical input's) and `m_i` the MIS
/// weights of [`ReuseWeights`]; one input is selected with probability
/// `w_i / Σw` by a [`Reservoir`], and the result is
/// `W = Σw / p̂(y)` (divided by ΣM for [`ReuseWeights::Constant`] and by Z
/// for [`ReuseWeights::Z`]), of confidence `ΣM_i` under the M-cap
/// (Lin et al. 2022, eq. 8 and 11; Bitterli et al. 2020, Alg. 4 and 6).
///
/// `target(j, y)` is the target of input j's domain at y, carried back into
/// that domain by the caller (a neighbour pixel's target at the same light
/// point, or the previous frame's target before the light moved), with the
/// Jacobian of that map folded in; `target(canonical, y)` is this domain's.
/// A target that is NaN, negative or infinite counts in
/// [`Combined::invalid`] and as 0: its sample is never selected, and it
/// gives no MIS weight.
///
/// The weights are products of three factors that may overflow `f64`
/// (`W` and `p̂` near `f64::MAX`) or underflow it (subnormal targets), so
/// they are kept as mantissa and exponent, scaled by a common power of two
/// before the reservoir sees them; `W` is formed from the same parts, as
/// [`Reservoir::contribution_weight`] does. It is finite whenever its true
/// value is, and 0 for an empty result.
///
/// # Performance
///
/// Per input one product; the target evaluations of the weighting
/// ([`ReuseWeights`]: `s` to `s · k`); the reservoir's random numbers,
/// about `ln s` for `s` inputs with a sample. Memory: two buffers of k
/// entries each, kept by the `Reuse` for the next call, so that a renderer
/// that keeps one `Reuse` per thread allocates nothing per pixel.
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
///     Finished::new(3u32, 0.4, 8)?, // this pixel's own, canonical
///     Finished::new(1u32, 0.5, 8)?,
///     Finished::new(0u32, 0.3, 8)?,
/// ];
/// let mut reuse = Reuse::new(ReuseWeights::Pairwise).with_cap(64);
/// let combined = reuse.combine(&inputs, 0, target, &mut rng)?;
/// let y = combined.reservoir.sample().unwrap();
/// assert_eq!(combined.target_at_sample, target(0, y));
/// assert_eq!(combined.reservoir.confidence(), 24);
/// // 2 per neighbour, 3 for the canonical sample: O(k).
/// assert_eq!(combined.evaluations, 7);
/// # Ok::<(), ris::ReuseError>(())
/// ```
///
/// # Errors
///
/// [`combine`](Self::combine) returns [`ReuseError::NoCanonical`] when
/// `canonical` is not an input's index,
/// [`ReuseError::CanonicalWithoutConfidence`] for pairwise weights with a
/// canonical input of confidence 0, and
/// [`ReuseError::InvalidContributionWeight`] when the result's W exceeds
/// `f64::MAX`.
#[derive(Debug, Clone)]
pub struct Reuse {
    weights: ReuseWeights,
    cap: u32,
    /// Per input with a positive weight: its index, its weight's mantissa
    /// and exponent, and `p̂(y_i)`.
    entries: Vec<Entry>,
    /// The domains' targets at one sample, for the balance heuristic.
    values: Vec<f64>,
}

#[derive(Debug, Clone, Copy)]
struct Entry {
    input: usize,
    mantissa: f64,
    exponent: i32,
    target: f64,
}

/// The result of [`Reuse::combine`]: the finished reservoir for this
/// domain, paired with its probability and what it cost.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct Combined<T> {
    /// The sample selected, its W, and the confidence `min(ΣM_i, cap)`.
    pub reservoir: Finished<T>,
    /// `p̂(y)`, this domain's target at the selected sample; 0 when empty.
    pub target_at_sample: f64,
    /// Which input's sample was selected; `None` when no input had a
    /// positive weight. The result may still be empty after a selection:
    /// when W underflows to 0, or when no domain of Z can produce y.
    pub selected: Option<usize>,
    /// `w_y / Σw`, the probability with which it was selected; 0 when
    /// empty.
    pub sample_probability: f64,
    /// `ln Σw`, finite even when Σw exceeds `f64::MAX`; `-inf` when no
    /// input had a positive weight.
    pub log_weight_sum: f64,
    /// Calls of the target function.
    pub evaluations: u64,
    /// Target values that were NaN, negative or infinite.
    pub invalid: u32,
}

impl Reuse {
    /// A combiner with the MIS weights `weights` and no M-cap.
    pub fn new(weights: ReuseWeights) -> Reuse {
        Reuse {
            weights,
            cap: u32::MAX,
            entries: Vec::new(),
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
    /// # Errors
    ///
    /// As stated on the type.
    pub fn combine<T, F, R>(
        &mut self,
        inputs: &[Finished<T>],
        canonical: usize,
        mut target: F,
        rng: &mut R,
    ) -> Result<Combined<T>, ReuseError>
    where
        T: Clone + Default,
        F: FnMut(usize, &T) -> f64,
        R: Rng + ?Sized,
    {
        let Some(own) = inputs.get(canonical) else {
            return Err(ReuseError::NoCanonical);
        };
        let m_c = f64::from(own.confidence());
        if self.weights == ReuseWeights::Pairwise && own.confidence() == 0 {
            return Err(ReuseError::CanonicalWithoutConfidence);
        }
        let total: u64 = inputs.iter().map(|i| u64::from(i.confidence())).sum();
        let m_total = total as f64;
        // The inputs whose domains weigh in: positive confidence, or the
        // canonical, whose target is this domain's.
        let active = |j: usize| j == canonical || inputs[j].confidence() > 0;
        let (mut evaluations, mut invalid) = (0u64, 0u32);
        let mut eval = |j: usize, y: &T, invalid: &mut u32| {
            evaluations += 1;
            valid_target(target(j, y), invalid)
        };
        self.entries.clear();
        for (i, input) in inputs.iter().enumerate() {
            let Some(y) = input.sample() else { continue };
            if input.confidence() == 0 {
                continue;
            }
            let m_i = f64::from(input.confidence());
            let g = eval(canonical, y, &mut invalid);
            let mis = match self.weights {
                // M_i here; the 1/ΣM or 1/Z comes with W.
                ReuseWeights::Constant | ReuseWeights::Z => m_i,
                ReuseWeights::Balance => {
                    // m_i = M_i p̂_i(y) / Σ_j M_j p̂_j(y), scaled by the
                    // largest p̂_j(y) so that nothing overflows.
                    self.values.clear();
                    for j in 0..inputs.len() {
                        let v = match j {
                            _ if j == canonical => g,
                            _ if !active(j) => 0.0,
                            _ => eval(j, y, &mut invalid),
                        };
                        self.values.push(v);
                    }
                    let top = self.values.iter().fold(0.0, |a: f64, &b| a.max(b));
                    let denominator: f64 = (self.values.iter().zip(inputs))
                        .map(|(&v, input)| f64::from(input.confidence()) * (v / top))
                        .sum();
                    let numerator = m_i * (self.values[i] / top);
                    if numerator > 0.0 {
                        numerator / denominator
                    } else {
                        0.0
                    }
                }
                ReuseWeights::Pairwise if i == canonical => {
                    let rest = m_total - m_c;
                    let mut m = m_c / m_total;
                    for (n, neighbour) in inputs.iter().enumerate() {
                        if n != canonical && neighbour.confidence() > 0 {
                            let p_n = eval(n, y, &mut invalid);
                            let m_n = f64::from(neighbour.confidence());
                            m += m_n / m_total * share(m_c, g, rest, p_n);
                        }
                    }
                    m
                }
                ReuseWeights::Pairwise => {
                    let p_i = eval(i, y, &mut invalid);
                    m_i / m_total * share(m_total - m_c, p_i, m_c, g)
                }
            };
            if g > 0.0 && mis > 0.0 {
                let (mantissa, exponent) = scaled_product(mis, g, input.contribution_weight());
                self.entries.push(Entry {
                    input: i,
                    mantissa,
                    exponent,
                    target: g,
                });
            }
        }
        // One power of two for all: the largest weight becomes [1/8, 1).
        let top = self.entries.iter().map(|e| e.exponent).max().unwrap_or(0);
        let mut reservoir = Reservoir::new();
        for (slot, e) in self.entries.iter().enumerate() {
            reservoir.push(slot, ldexp(e.mantissa, e.exponent - top), rng);
        }
        let log_weight_sum = reservoir.log_weight_sum() + f64::from(top) * core::f64::consts::LN_2;
        let confidence = u32::try_from(total.min(u64::from(self.cap))).unwrap_or(u32::MAX);
        let empty = |evaluations, invalid| Combined {
            reservoir: Finished::empty(confidence),
            target_at_sample: 0.0,
            selected: None,
            sample_probability: 0.0,
            log_weight_sum,
            evaluations,
            invalid,
        };
        let Some(&slot) = reservoir.sample() else {
            return Ok(empty(evaluations, invalid));
        };
        let chosen = self.entries[slot];
        let y = inputs[chosen.input]
            .sample()
            .expect("only inputs with a sample have entries");
        let divisor = match self.weights {
            ReuseWeights::Constant => m_total,
            ReuseWeights::Z => {
                // Z: the confidence of the domains that could have produced
                // y; the canonical's target at y is the positive p̂(y).
                let mut z = m_c;
                for (j, input) in inputs.iter().enumerate() {
                    if j != canonical && input.confidence() > 0 && eval(j, y, &mut invalid) > 0.0 {
                        z += f64::from(input.confidence());
                    }
                }
                z
            }
            ReuseWeights::Balance | ReuseWeights::Pairwise => 1.0,
        };
        if !(divisor > 0.0) {
            // No domain could have produced y (targets that contradict
            // themselves): nothing to reuse, but the selection stands.
            return Ok(Combined {
                selected: Some(chosen.input),
                sample_probability: reservoir.sample_probability(),
                ..empty(evaluations, invalid)
            });
        }
        let w = scaled_quotient(reservoir.weight_sum(), top, chosen.target, divisor);
        Ok(Combined {
            reservoir: Finished::new(y.clone(), w, confidence)?,
            target_at_sample: chosen.target,
            selected: Some(chosen.input),
            sample_probability: reservoir.sample_probability(),
            log_weight_sum,
            evaluations,
            invalid,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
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

    fn finished(y: u32, w: f64, m: u32) -> Finished<u32> {
        Finished::new(y, w, m).unwrap()
    }

    /// The documented count: s samples, k active inputs (the canonical
    /// always), s' neighbours with a sample.
    fn expected_evaluations(
        weights: ReuseWeights,
        inputs: &[Finished<u32>],
        canonical: usize,
        selected: bool,
    ) -> u64 {
        let with_sample = |i: &Finished<u32>| !i.is_empty() && i.confidence() > 0;
        let s = inputs.iter().filter(|i| with_sample(i)).count() as u64;
        let k = (inputs.iter().enumerate())
            .filter(|&(j, i)| j == canonical || i.confidence() > 0)
            .count() as u64;
        let own = with_sample(&inputs[canonical]);
        let s_n = s - u64::from(own);
        match weights {
            ReuseWeights::Constant => s,
            ReuseWeights::Z => s + if selected { k - 1 } else { 0 },
            ReuseWeights::Balance => s * k,
            ReuseWeights::Pairwise => 2 * s_n + if own { k } else { 0 },
        }
    }

    #[test]
    fn target_evaluations_are_as_documented() {
        let sets: [Vec<Finished<u32>>; 4] = [
            vec![finished(0, 0.5, 4)],
            vec![
                finished(0, 0.5, 4),
                finished(1, 0.2, 2),
                finished(2, 0.1, 8),
            ],
            // An empty neighbour that still has confidence, one of
            // confidence 0, and an empty canonical.
            vec![
                Finished::empty(3),
                finished(1, 0.2, 2),
                Finished::empty(5),
                finished(2, 0.9, 0),
                finished(3, 0.4, 1),
            ],
            vec![finished(1, 0.3, 1), Finished::empty(0), finished(0, 0.0, 2)],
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
                    let Ok(c) = reuse.combine(inputs, canonical, counted, &mut rng) else {
                        assert_eq!(weights, ReuseWeights::Pairwise);
                        assert_eq!(inputs[canonical].confidence(), 0);
                        continue;
                    };
                    let expected =
                        expected_evaluations(weights, inputs, canonical, c.selected.is_some());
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
                let inputs = [finished(y, w, 7)];
                let c = Reuse::new(weights)
                    .combine(&inputs, 0, target, &mut rng())
                    .unwrap();
                let rel = c.reservoir.contribution_weight() / w - 1.0;
                assert!(rel.abs() < 1e-15, "{weights:?} {w}: {rel}");
                assert_eq!(c.reservoir.sample(), Some(&y));
                assert_eq!((c.selected, c.sample_probability), (Some(0), 1.0));
                assert_eq!(c.target_at_sample, target(0, &y));
            }
        }
    }

    #[test]
    fn empty_zero_and_invalid_inputs_are_never_selected() {
        // Light 3 has target 0 in domain 0; NaN and negative targets come
        // from a target function that returns them for lights 4 and 5.
        let bad = |j: usize, y: &u32| match y {
            4 => f64::NAN,
            5 => -2.0,
            6 => f64::INFINITY,
            _ => target(j, y),
        };
        let inputs = [
            finished(0, 0.0, 4),
            Finished::empty(9),
            finished(3, 1.0, 2),
            finished(4, 1.0, 2),
            finished(5, 1.0, 2),
            finished(6, 1.0, 2),
            finished(2, 0.25, 0),
            finished(1, 0.5, 3),
        ];
        for weights in ReuseWeights::ALL {
            let mut reuse = Reuse::new(weights).with_cap(20);
            let mut stream = rng();
            for _ in 0..200 {
                let c = reuse.combine(&inputs, 0, bad, &mut stream);
                let Ok(c) = c else {
                    // Pairwise needs confidence, and input 0 has 4.
                    panic!("{weights:?}: {c:?}");
                };
                assert_eq!(c.selected, Some(7), "{weights:?}");
                assert_eq!(c.reservoir.sample(), Some(&1));
                assert_eq!(c.reservoir.confidence(), 20);
                assert!(c.invalid >= 3, "{weights:?}: {}", c.invalid);
                assert!(c.reservoir.contribution_weight().is_finite());
            }
            let nothing = [Finished::<u32>::empty(3), finished(4, 1.0, 1)];
            let c = reuse.combine(&nothing, 0, bad, &mut rng()).unwrap();
            assert!(c.reservoir.is_empty());
            assert_eq!(c.reservoir.confidence(), 4);
            assert_eq!((c.selected, c.target_at_sample), (None, 0.0));
            assert_eq!(c.log_weight_sum, f64::NEG_INFINITY);
        }
    }

    #[test]
    fn weights_near_the_limits_give_the_exact_w() {
        // Two inputs of one domain (same target): for Z and balance,
        // W = (M₁p̂₁W₁ + M₂p̂₂W₂) / (ΣM · p̂(y)) in exact arithmetic; here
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
            for weights in [ReuseWeights::Z, ReuseWeights::Balance] {
                let inputs = [finished(0, w0, 1), finished(1, w1, 3)];
                let c = Reuse::new(weights)
                    .combine(&inputs, 0, t, &mut rng())
                    .unwrap();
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
                // Σw carries M_i for Z, M_i/ΣM for the balance heuristic.
                let log_weights = match weights {
                    ReuseWeights::Z => log_sum,
                    _ => log_sum - 4f64.ln(),
                };
                assert!((c.log_weight_sum - log_weights).abs() < 1e-12);
            }
        }
        // A true W beyond f64::MAX is an error, not a silent +inf: with
        // constant weights, selecting input 0 (probability 1/4) gives
        // W = (p̂₀W₀ + p̂₁W₁) / (2 p̂₀) = 2·f64::MAX.
        let g = |_: usize, y: &u32| if *y == 0 { 1e-300 } else { 1.0 };
        let inputs = [finished(0, f64::MAX, 1), finished(1, 3e-300 * f64::MAX, 1)];
        let mut reuse = Reuse::new(ReuseWeights::Constant);
        let mut rng = rng();
        let mut errors = 0;
        for _ in 0..64 {
            match reuse.combine(&inputs, 0, g, &mut rng) {
                Ok(c) => {
                    assert_eq!(c.selected, Some(1));
                    let w = c.reservoir.contribution_weight();
                    let exact = (1e-300 * f64::MAX + 3e-300 * f64::MAX) / 2.0;
                    assert!((w / exact - 1.0).abs() < 1e-12, "{w} vs {exact}");
                }
                Err(e) => {
                    assert_eq!(e, ReuseError::InvalidContributionWeight);
                    errors += 1;
                }
            }
        }
        // P(no error in 64) = (3/4)^64 ≈ 1e-8.
        assert!(errors > 0);
    }

    #[test]
    fn a_weight_of_zero_leaves_the_scale_to_the_others() {
        // Input 0 brings W = 1e300 at a light that this domain's target
        // (canonical 1) gives 0; for balance and pairwise, input 2 brings
        // one that its own domain gives 0, so that its MIS weight is 0.
        // Neither may set the common power of two: the canonical's weight,
        // about 2^-995, would fall 2^1990 below it, to nothing.
        let t = |j: usize, y: &u32| match (j, *y) {
            (1, 0) | (2, 2) => 0.0,
            _ => 1.0,
        };
        for weights in ReuseWeights::ALL {
            let mut sets = vec![vec![finished(0, 1e300, 1), finished(1, 1e-300, 1)]];
            if matches!(weights, ReuseWeights::Balance | ReuseWeights::Pairwise) {
                sets.push(vec![
                    Finished::empty(1),
                    finished(1, 1e-300, 1),
                    finished(2, 1e300, 1),
                ]);
            }
            for inputs in &sets {
                let c = Reuse::new(weights)
                    .combine(inputs, 1, t, &mut rng())
                    .unwrap();
                assert_eq!(c.selected, Some(1), "{weights:?} {inputs:?}");
                assert!(c.reservoir.contribution_weight() > 0.0, "{weights:?}");
            }
        }
    }

    #[test]
    fn a_sample_no_domain_could_produce_is_selected_but_empty() {
        // 1/Z with a canonical of confidence 0: the neighbour's sample has
        // a positive target here but none in its own domain, so Z = 0. The
        // selection stands, and nothing is reused (no W of 0/0).
        let contradicting = |j: usize, _: &u32| if j == 0 { 2.0 } else { 0.0 };
        let inputs = [Finished::empty(0), finished(3, 0.5, 4)];
        let c = Reuse::new(ReuseWeights::Z)
            .with_cap(3)
            .combine(&inputs, 0, contradicting, &mut rng())
            .unwrap();
        assert_eq!((c.selected, c.sample_probability), (Some(1), 1.0));
        assert!(c.reservoir.is_empty());
        assert_eq!(c.reservoir.confidence(), 3);
        assert_eq!(c.target_at_sample, 0.0);
        assert!((c.log_weight_sum - (4.0f64 * 2.0 * 0.5).ln()).abs() < 1e-15);
    }

    #[test]
    fn errors_are_typed() {
        let inputs = [finished(0, 1.0, 0), finished(1, 1.0, 2)];
        for weights in ReuseWeights::ALL {
            let mut reuse = Reuse::new(weights);
            assert_eq!(
                reuse.combine(&inputs, 2, target, &mut rng()).unwrap_err(),
                ReuseError::NoCanonical
            );
            let c = reuse.combine(&inputs, 0, target, &mut rng());
            if weights == ReuseWeights::Pairwise {
                assert_eq!(c.unwrap_err(), ReuseError::CanonicalWithoutConfidence);
            } else {
                assert_eq!(c.unwrap().selected, Some(1));
            }
        }
        assert_eq!(Reuse::new(ReuseWeights::Z).weights(), ReuseWeights::Z);
    }
}
