//! The selection of a reuse: a reservoir over weights held as mantissa and
//! exponent, one at a time.

use rand::Rng;

use super::{Combined, Finished};
use crate::Reservoir;
use crate::error::ReuseError;
use crate::float::{SAFE_HIGH, SAFE_LOW, ldexp, scaled_product, scaled_quotient};
use crate::sum::WeightSum;
use crate::weight::Weight;

/// How far above the anchor a weight may lie before the reservoir is
/// re-anchored: 2⁵¹², so that a pushed weight and the running sum of any
/// realistic count of them stay far from `f64::MAX`.
const HEADROOM: i32 = 512;

/// One weighted selection among the inputs of a reuse, offered one at a
/// time: the resampling weights `w_i = m_i · p̂(y_i) · W_i` may pass
/// `f64::MAX` or fall below its subnormals, so each comes as mantissa and
/// exponent ([`scaled_product`]), and the reservoir sees it scaled by
/// `2^-anchor`, with the anchor the exponent of the first positive weight
/// (scaling by a power of two changes no decision of the reservoir). A
/// weight more than 2⁵¹² above the anchor re-anchors at its own exponent:
/// the reservoir so far is pushed into a fresh one as one candidate of its
/// total weight, which is a merge (Bitterli et al. 2020, Alg. 4) and keeps
/// the law; a total that falls below the subnormals there had probability
/// below 2⁻¹⁰⁷⁴ against the new weight.
#[derive(Debug, Clone)]
pub(super) struct Selection<S> {
    reservoir: Reservoir<S>,
    /// The exponent of the weights' common scale; `None` before the
    /// first positive weight.
    anchor: Option<i32>,
    /// The selected input's weight (mantissa, exponent) and target.
    chosen: Option<Chosen>,
}

/// `(m · g · w, e)` in plain arithmetic where it rounds as
/// [`scaled_product`]'s mantissas do, with `e` its exponent (the sum of
/// the factors' `frexp` exponents); `None` elsewhere. For normal factors
/// whose products `m · g` and `m · g · w` lie within 2^±1000, each product
/// rounds as its mantissas' does, scaled by a power of two; and a normal
/// factor's `frexp` exponent is its biased exponent less 1022.
fn plain_product(m: f64, g: f64, w: f64) -> Option<(f64, i32)> {
    let normal = |x: f64| (f64::MIN_POSITIVE..=f64::MAX).contains(&x);
    if !(normal(m) && normal(g) && normal(w)) {
        return None;
    }
    let mg = m * g;
    let product = mg * w;
    let safe = |x: f64| (SAFE_LOW..=SAFE_HIGH).contains(&x);
    if !(safe(mg) && safe(product)) {
        return None;
    }
    let biased = |x: f64| ((x.to_bits() >> 52) & 0x7ff) as i32;
    Some((product, biased(m) + biased(g) + biased(w) - 3 * 1022))
}

/// What the selection keeps of the selected input besides its sample.
#[derive(Debug, Clone, Copy)]
pub(super) struct Chosen {
    /// The weight is `mantissa · 2^exponent` (the mantissa need not lie
    /// in [0.5, 1)).
    mantissa: f64,
    exponent: i32,
    /// This domain's target at the selected sample.
    pub(super) target: f64,
    /// Which input it was.
    pub(super) input: usize,
}

/// The outcome of a selection.
#[derive(Debug)]
pub(super) struct Selected<S> {
    /// The sample and what was kept of it; `None` when no weight was
    /// positive.
    pub(super) chosen: Option<(S, Chosen)>,
    /// `w_y / Σw`; 0 when nothing was selected.
    pub(super) probability: f64,
    /// Σw as the reservoir summed it, scaled by `2^-anchor`: its
    /// logarithm is taken only when asked ([`LogWeightSum`]).
    pub(super) log_weight_sum: LogWeightSum,
    /// `Σw / (p̂(y) · divisor)` is [`Selected::contribution_weight`].
    sum: f64,
    anchor: i32,
}

impl<S> Selected<S> {
    /// `W = Σw / (p̂(y) · divisor)`, finite whenever its true value is; 0
    /// when nothing was selected.
    pub(super) fn contribution_weight(&self, divisor: f64) -> f64 {
        match &self.chosen {
            Some((_, c)) => scaled_quotient(self.sum, self.anchor, c.target, divisor),
            None => 0.0,
        }
    }

    /// The report of a combination of confidence `confidence` whose W is
    /// divided by `divisor`: the result's sample is `sample(selected)`,
    /// its stand-in when nothing was selected; with the error of a W
    /// beyond `F`'s range. A W lost in `F` (beyond its range, or rounded
    /// to 0) empties the result and is counted in `invalid`. A divisor of
    /// 0 (1/Z where no domain could have produced y: target functions
    /// that contradict the targets the inputs carry) leaves nothing to
    /// reuse, but the selection stands.
    pub(super) fn into_combined<T, F: Weight>(
        self,
        sample: impl FnOnce(Option<S>) -> T,
        divisor: f64,
        confidence: u32,
        (evaluations, invalid): (u64, u32),
    ) -> (Combined<T, F>, Option<ReuseError>) {
        let w = self.contribution_weight(divisor);
        let (reservoir, error, input) = match self.chosen {
            Some((s, chosen)) if !(divisor > 0.0) => (
                Finished::empty(sample(Some(s)), confidence),
                None,
                Some(chosen.input),
            ),
            Some((s, chosen)) => {
                let (f, e) = Finished::checked(sample(Some(s)), w, chosen.target, confidence);
                (f, e, Some(chosen.input))
            }
            None => (Finished::empty(sample(None), confidence), None, None),
        };
        let lost = input.is_some() && reservoir.is_empty() && divisor > 0.0;
        let combined = Combined {
            reservoir,
            selected: input,
            sample_probability: self.probability,
            log_weight_sum: self.log_weight_sum,
            evaluations,
            invalid: invalid + u32::from(lost),
        };
        (combined, error)
    }
}

/// `ln Σw` of a selection, computed when read: Σw is kept as the
/// reservoir's [`WeightSum`] scaled by `2^-anchor`, so that the logarithm,
/// `ln(Σw · 2^-anchor) + anchor · ln 2`, costs nothing in a combination
/// whose caller never reads it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct LogWeightSum {
    sum: WeightSum,
    anchor: i32,
}

impl LogWeightSum {
    /// `ln Σw`, finite even when Σw exceeds `f64::MAX`; `-inf` when no
    /// weight was positive.
    pub(super) fn value(&self) -> f64 {
        self.sum.ln() + f64::from(self.anchor) * core::f64::consts::LN_2
    }
}

impl<S> Selection<S> {
    pub(super) const fn new() -> Self {
        Selection {
            reservoir: Reservoir::new(),
            anchor: None,
            chosen: None,
        }
    }

    /// The weight `m · g · w` as the reservoir takes it, re-anchoring
    /// first when it lies too far above the anchor; `None` for a weight
    /// that is not positive.
    fn scaled(&mut self, m: f64, g: f64, w: f64) -> Option<(f64, Chosen)> {
        if !(m > 0.0 && g > 0.0 && w > 0.0) {
            return None;
        }
        let plain = plain_product(m, g, w);
        let (mantissa, exponent) = match plain {
            Some((_, exponent)) => (0.0, exponent),
            None => scaled_product(m, g, w),
        };
        let anchor = *self.anchor.get_or_insert(exponent);
        if exponent - anchor > HEADROOM {
            let before = core::mem::take(&mut self.reservoir);
            let total = ldexp(before.weight_sum(), anchor - exponent);
            if let Some(sample) = before.into_sample() {
                // The first positive weight of a fresh reservoir is taken
                // whatever the uniform: no random number is drawn.
                if !self.reservoir.push_with_uniform(sample, total, 0.0) {
                    self.chosen = None;
                }
            }
            self.anchor = Some(exponent);
        }
        let anchor = self.anchor.unwrap_or(exponent);
        if let (Some((product, _)), true) = (plain, (-1023..=1022).contains(&anchor)) {
            // product · 2^-anchor in one correctly rounded step, as ldexp
            // rounds mantissa · 2^(exponent − anchor), the same number.
            let chosen = Chosen {
                mantissa: product,
                exponent: 0,
                target: g,
                input: 0,
            };
            return Some((ldexp(product, -anchor), chosen));
        }
        let (mantissa, exponent) = match plain {
            Some(_) => scaled_product(m, g, w),
            None => (mantissa, exponent),
        };
        let chosen = Chosen {
            mantissa,
            exponent,
            target: g,
            input: 0,
        };
        Some((ldexp(mantissa, exponent - anchor), chosen))
    }

    /// Offers input `input`'s sample with weight `m · g · w` (its MIS
    /// factor, this domain's target at it and its W), drawing from `rng`.
    pub(super) fn offer<R: Rng + ?Sized>(
        &mut self,
        sample: S,
        (m, g, w): (f64, f64, f64),
        input: usize,
        rng: &mut R,
    ) {
        if let Some((weight, chosen)) = self.scaled(m, g, w)
            && self.reservoir.push(sample, weight, rng)
        {
            self.chosen = Some(Chosen { input, ..chosen });
        }
    }

    /// [`offer`](Self::offer), deciding by the caller's uniform `u` in
    /// [0, 1) ([`Reservoir::push_with_uniform`]).
    pub(super) fn offer_with_uniform(
        &mut self,
        sample: S,
        (m, g, w): (f64, f64, f64),
        input: usize,
        u: f64,
    ) {
        if let Some((weight, chosen)) = self.scaled(m, g, w)
            && self.reservoir.push_with_uniform(sample, weight, u)
        {
            self.chosen = Some(Chosen { input, ..chosen });
        }
    }

    /// The selected sample, its probability and Σw, whose `ln` is taken
    /// only when asked.
    pub(super) fn finish(self) -> Selected<S> {
        let anchor = self.anchor.unwrap_or(0);
        let sum = self.reservoir.weight_sum();
        let log_weight_sum = LogWeightSum {
            sum: self.reservoir.draws.sum,
            anchor,
        };
        let chosen = match (self.reservoir.into_sample(), self.chosen) {
            (Some(sample), Some(chosen)) => Some((sample, chosen)),
            _ => None,
        };
        let probability = match &chosen {
            // w_y / Σw at the common anchor, at most 1.
            Some((_, c)) => scaled_quotient(c.mantissa, c.exponent - anchor, sum, 1.0).min(1.0),
            None => 0.0,
        };
        Selected {
            chosen,
            probability,
            log_weight_sum,
            sum,
            anchor,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    #[test]
    fn weights_beyond_any_f64_select_by_their_ratio() {
        // 2^-1000, then twice 2^750 · 2^750 = 2^1500, beyond f64::MAX: the
        // second re-anchors, where the first's total, 2^-2500 of it, is 0.
        let big = 2f64.powi(750);
        let mut s = Selection::new();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        s.offer(0u8, (1.0, 2f64.powi(-1000), 1.0), 0, &mut rng);
        s.offer(1u8, (1.0, big, big), 1, &mut rng);
        s.offer(2u8, (1.0, big, big), 2, &mut rng);
        let out = s.finish();
        let (sample, chosen) = out.chosen.unwrap();
        assert!(sample == 1 || sample == 2);
        assert_eq!(chosen.input, usize::from(sample));
        assert_eq!(out.probability, 0.5);
        let expected = 2f64.ln() + 1500.0 * 2f64.ln();
        assert!((out.log_weight_sum.value() - expected).abs() < 1e-12);
        // W = 2 · 2^1500 / (2^750 · 1) = 2^751.
        assert_eq!(out.contribution_weight(1.0), 2f64.powi(751));
    }

    #[test]
    fn a_re_anchored_total_competes_with_its_weight() {
        // Two weights 2^600 apart: the first is kept as the total of the
        // re-anchored reservoir, with probability 1/(1 + 2^600) ≈ 0; a
        // third weight equal to the first total's, after, shares evenly.
        let mut s = Selection::new();
        let u = [0.0, 0.5, 0.4];
        // 1 = 0.125 · 2^3 and 2^600 = 0.125 · 2^603 as scaled products.
        s.offer_with_uniform(0u8, (1.0, 1.0, 1.0), 0, u[0]);
        assert_eq!(s.anchor, Some(3));
        s.offer_with_uniform(1u8, (1.0, 2f64.powi(600), 1.0), 1, u[1]);
        assert_eq!(s.anchor, Some(603));
        s.offer_with_uniform(2u8, (1.0, 2f64.powi(600), 1.0), 2, u[2]);
        let out = s.finish();
        // u = 0.4: 0.4 · (2^600 + 1 + 2^600) ≤ 2^600, so input 2.
        assert_eq!(out.chosen.unwrap().1.input, 2);
        assert!((out.probability - 0.5).abs() < 1e-15);
    }

    #[test]
    fn plain_products_are_bit_identical_to_the_mantissas() {
        use rand::RngExt;
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(25);
        let (mut cases, mut plain) = (0, 0);
        for i in 0..100_000 {
            let mut value = |k: usize| crate::float::any_positive(&mut rng, i + k);
            let (m, g, w) = (value(0), value(1), value(2));
            let (mantissa, exponent) = scaled_product(m, g, w);
            if let Some((product, e)) = plain_product(m, g, w) {
                assert_eq!(e, exponent, "{m} {g} {w}");
                assert_eq!(product.to_bits(), ldexp(mantissa, exponent).to_bits());
                // And so the weight at any anchor the plain path serves.
                let anchor = rng.random_range(-1023..=1022);
                let weight = ldexp(mantissa, exponent - anchor);
                assert_eq!(ldexp(product, -anchor).to_bits(), weight.to_bits());
                plain += 1;
            }
            cases += 1;
        }
        assert_eq!(cases, 100_000);
        assert!(plain > 10_000 && plain < 90_000, "{plain}");
    }

    #[test]
    fn both_paths_select_alike() {
        // The same weights offered by the plain path (anchor in range)
        // and, scaled by 2^±1100, by the mantissas: the same choices and
        // probability.
        let weights = [(2.0, 0.3, 1.5), (1.0, 7.0, 0.25), (0.5, 0.5, 3.0)];
        let uniforms = [0.0, 0.6, 0.2];
        // 2^±1100 as two factors 2^±550, each finite.
        for half in [1.0, 2f64.powi(550), 2f64.powi(-550)] {
            let mut s = Selection::new();
            for (i, ((m, g, w), u)) in weights.iter().zip(uniforms).enumerate() {
                let weight = (m * half, *g, w * half);
                assert_eq!(
                    plain_product(weight.0, weight.1, weight.2).is_some(),
                    half == 1.0
                );
                s.offer_with_uniform(i as u8, weight, i, u);
            }
            let scale = half * half;
            let out = s.finish();
            let (sample, chosen) = out.chosen.unwrap();
            assert_eq!((sample, chosen.input), (2, 2), "{scale}");
            // w_2 = 0.75 of Σw = 0.9 + 1.75 + 0.75 = 3.4.
            assert_eq!(out.probability, 0.75 / 3.4, "{scale}");
        }
    }

    #[test]
    fn nothing_positive_selects_nothing() {
        let mut s = Selection::<u8>::new();
        s.offer_with_uniform(0, (0.0, 1.0, 1.0), 0, 0.5);
        s.offer_with_uniform(1, (1.0, 0.0, 1.0), 1, 0.5);
        s.offer_with_uniform(2, (1.0, 1.0, 0.0), 2, 0.5);
        let out = s.finish();
        assert!(out.chosen.is_none());
        assert_eq!(
            (out.probability, out.log_weight_sum.value()),
            (0.0, f64::NEG_INFINITY)
        );
        assert_eq!(out.contribution_weight(1.0), 0.0);
    }
}
