//! The running weight sum: compensated, and scaled so it cannot overflow;
//! and the walk over a slice of weights by blocks.

use core::ops::ControlFlow;

use crate::float::{frexp, ldexp};
use crate::math;
use crate::weight::Weight;

/// The largest scaled sum kept before rescaling: 2⁹⁶⁰. A threshold `S / u`
/// with `u ≥ 2⁻⁵³` is then at most 2¹⁰¹³, and adding any finite weight
/// cannot overflow.
pub(crate) const LIMIT: f64 = f64::from_bits((1023 + 960) << 52);

/// The factor of one rescaling step, 2⁻⁶⁴.
const STEP: f64 = f64::from_bits((1023 - 64) << 52);

/// A sum of non-negative weights, `(hi + lo) · 2^exponent`.
///
/// # Algorithm
///
/// Neumaier's (1974) compensated summation keeps the rounding error of each
/// addition in `lo`: adding `w` to `hi` gives `t = fl(hi + w)`, and the lost
/// part `(larger − t) + smaller` is exact and is added to `lo`. One weight of 1
/// followed by 10⁷ weights of 1e-16 then sums to 1 + 1e-9 where plain
/// addition keeps 1.
///
/// The sum is stored scaled by `scale = 2^−exponent`: weights are
/// multiplied by `scale` (exact), and when the scaled sum would pass
/// [`LIMIT`] the owner rescales by 2⁻⁶⁴ (exact), with its thresholds. The
/// true sum may exceed `f64::MAX`; only reading it as one `f64` overflows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct WeightSum {
    hi: f64,
    lo: f64,
    scale: f64,
}

impl WeightSum {
    pub(crate) const ZERO: WeightSum = WeightSum {
        hi: 0.0,
        lo: 0.0,
        scale: 1.0,
    };

    /// The factor weights are multiplied by before they are added.
    #[inline]
    pub(crate) fn scale(&self) -> f64 {
        self.scale
    }

    /// The sum with `scaled` (a weight times [`scale`](Self::scale)) added,
    /// not yet stored.
    #[inline]
    pub(crate) fn plus(&self, scaled: f64) -> WeightSum {
        // Neumaier: the rounding error of hi + w is exactly
        // (larger − t) + smaller. Written as compares and selects (weights
        // are never NaN here), they compile to max/min instructions.
        let t = self.hi + scaled;
        let (big, small) = if self.hi > scaled {
            (self.hi, scaled)
        } else {
            (scaled, self.hi)
        };
        WeightSum {
            hi: t,
            lo: self.lo + ((big - t) + small),
            scale: self.scale,
        }
    }

    /// `hi` alone: for a sum built by [`plus`](Self::plus) from
    /// [`ZERO`](Self::ZERO), the plain running sum `fl(fl(w₀ + w₁) + …)`.
    #[inline]
    pub(crate) fn plain(&self) -> f64 {
        self.hi
    }

    /// The scaled sum `hi + lo`.
    #[inline]
    pub(crate) fn scaled(&self) -> f64 {
        self.hi + self.lo
    }

    /// The power of two the scaled sum is multiplied by.
    #[inline]
    pub(crate) fn exponent(&self) -> i32 {
        if self.scale == 1.0 {
            0
        } else {
            -(frexp(self.scale).1 - 1)
        }
    }

    /// The sum as one `f64`: `+inf` only when it exceeds `f64::MAX`.
    pub(crate) fn value(&self) -> f64 {
        ldexp(self.scaled(), self.exponent())
    }

    /// The natural logarithm of the sum, finite even when the sum is not
    /// representable; `-inf` for an empty sum.
    pub(crate) fn ln(&self) -> f64 {
        math::ln(self.scaled()) + f64::from(self.exponent()) * core::f64::consts::LN_2
    }

    /// Divides the scaled sum by 2⁶⁴ (exact) and returns the factor, 2⁻⁶⁴,
    /// by which the owner must scale its thresholds too.
    pub(crate) fn rescale(&mut self) -> f64 {
        self.hi *= STEP;
        self.lo *= STEP;
        self.scale *= STEP;
        STEP
    }

    /// `x · 2^(from − to)`: a value scaled for exponent `from` rescaled
    /// for exponent `to`.
    pub(crate) fn convert(x: f64, from: i32, to: i32) -> f64 {
        ldexp(x, from - to)
    }

    /// Adds `other`, rescaling whichever has the smaller exponent; returns
    /// the factor applied to `self`'s own scaled values (1 when none).
    pub(crate) fn absorb(&mut self, other: WeightSum) -> f64 {
        let (mine, theirs) = (self.exponent(), other.exponent());
        let mut factor = 1.0;
        if theirs > mine {
            factor = ldexp(1.0, mine - theirs);
            self.hi *= factor;
            self.lo *= factor;
            self.scale = other.scale;
        }
        let to = self.exponent();
        let hi = Self::convert(other.hi, theirs, to);
        let lo = Self::convert(other.lo, theirs, to);
        *self = self.plus(hi);
        self.lo += lo;
        while self.scaled() > LIMIT {
            factor *= self.rescale();
        }
        factor
    }

    /// The scaled sum of `other`, expressed in `self`'s scale.
    pub(crate) fn scaled_in(&self, other: &WeightSum) -> f64 {
        Self::convert(other.scaled(), other.exponent(), self.exponent())
    }

    /// `hi`, `lo` and `scale`, as stored.
    #[cfg(feature = "serde")]
    pub(crate) fn parts(&self) -> (f64, f64, f64) {
        (self.hi, self.lo, self.scale)
    }

    /// The sum from stored parts, checked as the sum keeps them: `hi`
    /// finite and not negative; a compensation `lo` no larger than `hi`
    /// (it collects rounding errors of additions below `hi`, so `hi + lo`
    /// is not negative); `hi + lo` at most LIMIT, where the sum rescales;
    /// and a scale 2^(−64 n), a power of the rescaling step in the normal
    /// range (so that `exponent` reads it exactly).
    #[cfg(feature = "serde")]
    pub(crate) fn from_parts(hi: f64, lo: f64, scale: f64) -> Result<WeightSum, &'static str> {
        // `hi` alone may pass LIMIT by rounding, where `hi + lo` does not.
        if !(hi >= 0.0 && hi.is_finite()) {
            return Err("sum.hi: negative or not finite");
        }
        if !(lo.abs() <= hi) {
            return Err("sum.lo: larger than sum.hi, or not finite");
        }
        if !(hi + lo <= LIMIT) {
            return Err("sum: beyond 2^960 (the sum rescales before that)");
        }
        let mut step = 1.0;
        while step > scale && step >= f64::MIN_POSITIVE {
            step *= STEP;
        }
        if step != scale || !(scale >= f64::MIN_POSITIVE) {
            return Err("sum.scale: not 2^(-64 n) in the normal range");
        }
        Ok(WeightSum { hi, lo, scale })
    }
}

/// Weights per block of the slice APIs.
pub(crate) const BLOCK: usize = 16;

/// The sum of a block of weights if every one is valid, else NaN or +inf.
///
/// Eight independent partial sums and sign flags, which the compiler turns
/// into vector adds and compares: about one instruction per weight. A NaN
/// or +inf weight makes the sum NaN or +inf; a negative one sets its lane's
/// flag (−0.0 is not below 0). The flags are or-ed, not searched, so that
/// the block costs no branch per weight. The order of the additions
/// differs from a running sum's, by rounding only.
#[inline]
pub(crate) fn block_sum<W: Weight>(block: &[W; BLOCK]) -> f64 {
    let mut sums = [0.0; 8];
    let mut negative = [false; 8];
    for chunk in block.chunks_exact(8) {
        for j in 0..8 {
            let w = chunk[j].to_f64();
            sums[j] += w;
            negative[j] |= w < 0.0;
        }
    }
    let total =
        ((sums[0] + sums[1]) + (sums[2] + sums[3])) + ((sums[4] + sums[5]) + (sums[6] + sums[7]));
    if negative.iter().fold(false, |a, &n| a | n) {
        f64::NAN
    } else {
        total
    }
}

/// A pass over a slice of weights by blocks of [`BLOCK`], for [`walk`]:
/// the one loop of every pass over weights in memory (the reservoirs'
/// `extend`, the two-pass path's sum and its selection).
///
/// The methods are inlined into the loop (`#[inline(always)]` on each
/// implementation), so that the pass's state stays in registers.
pub(crate) trait Walk<W: Weight> {
    /// What the pass stops with when it stops early.
    type Stop;

    /// Takes a whole block of valid weights of finite sum `total` as one
    /// addition when no decision can lie inside it; returns whether it
    /// did. A refused block goes to [`each`](Self::each).
    fn whole(&mut self, total: f64) -> bool;

    /// Takes `weights`, whose first has index `first` in the slice, one by
    /// one: a block that [`whole`](Self::whole) refused (`total` its sum),
    /// a block with an invalid weight or an infinite sum, or the tail of
    /// fewer than [`BLOCK`] weights (`total` `None`). Breaking stops the
    /// pass.
    fn each(&mut self, first: usize, weights: &[W], total: Option<f64>) -> ControlFlow<Self::Stop>;
}

/// Walks `weights` by blocks of [`BLOCK`]: each whole block is summed at
/// once by [`block_sum`] and, when its weights are valid and its sum
/// finite, offered to [`Walk::whole`]; every other block, and the tail, go
/// to [`Walk::each`]. Returns where the pass stopped, if it did.
///
/// The blocks cost about one instruction per weight (vector adds and
/// minima) and one call of `whole`; only the blocks `each` takes are
/// walked weight by weight.
#[inline(always)]
pub(crate) fn walk<W: Weight, P: Walk<W>>(pass: &mut P, weights: &[W]) -> ControlFlow<P::Stop> {
    let mut blocks = weights.chunks_exact(BLOCK).enumerate();
    let tail = weights.len() - weights.len() % BLOCK;
    loop {
        // The inner loop runs the blocks `whole` takes, the common case: it
        // changes only what `whole` changes, so the rest of the pass's
        // state stays out of its registers.
        let (b, block, total) = loop {
            let Some((b, block)) = blocks.next() else {
                return pass.each(tail, &weights[tail..], None);
            };
            let block: &[W; BLOCK] = block.try_into().expect("chunks_exact gives whole blocks");
            let total = block_sum(block);
            // NaN (an invalid weight) and +inf fail `< inf`: weight by
            // weight.
            if !(total < f64::INFINITY) || !pass.whole(total) {
                break (b, block, total);
            }
        };
        // Each call knows whether it has a total, so that `each` is
        // inlined with its branch on `total` resolved.
        if !(total < f64::INFINITY) {
            pass.each(b * BLOCK, block, None)?;
        } else {
            pass.each(b * BLOCK, block, Some(total))?;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sum_of(weights: impl IntoIterator<Item = f64>) -> WeightSum {
        let mut s = WeightSum::ZERO;
        for w in weights {
            let mut next = s.plus(w * s.scale());
            while next.scaled() > LIMIT {
                s.rescale();
                next = s.plus(w * s.scale());
            }
            s = next;
        }
        s
    }

    #[test]
    fn compensation_keeps_tiny_addends() {
        let weights = core::iter::once(1.0).chain(core::iter::repeat_n(1e-16, 10_000_000));
        let s = sum_of(weights);
        assert!(
            (s.value() - (1.0 + 1e-9)).abs() < 1e-12 * (1.0 + 1e-9),
            "{}",
            s.value()
        );
        let naive: f64 = core::iter::once(1.0)
            .chain(core::iter::repeat_n(1e-16, 10_000_000))
            .sum();
        assert_eq!(naive, 1.0, "plain addition loses every 1e-16");
    }

    #[test]
    fn huge_sums_do_not_overflow() {
        let s = sum_of([f64::MAX; 4]);
        assert_eq!(s.value(), f64::INFINITY, "the true sum exceeds f64::MAX");
        assert!((s.ln() - (f64::MAX.ln() + 4f64.ln())).abs() < 1e-12);
        assert!(s.scaled().is_finite() && s.scaled() <= LIMIT);
        let s = sum_of([f64::MAX / 4.0; 3]);
        assert_eq!(s.value(), 0.75 * f64::MAX);
        assert!(s.exponent() > 0);
    }

    #[test]
    fn block_sum_flags_invalid_weights() {
        let mut block = [1.0; BLOCK];
        assert_eq!(block_sum(&block), BLOCK as f64);
        block[3] = -0.0;
        assert_eq!(block_sum(&block), BLOCK as f64 - 1.0);
        for bad in [f64::NAN, f64::INFINITY, -1.0, -5e-324, f64::NEG_INFINITY] {
            let mut b = [1.0; BLOCK];
            b[BLOCK - 1] = bad;
            assert!(!(block_sum(&b) < f64::INFINITY), "{bad}");
        }
        assert_eq!(block_sum(&[f64::MAX; BLOCK]), f64::INFINITY);
        // Negative weights in two lanes, and twice in one lane: the flags
        // are or-ed, so no pair of them cancels.
        for (i, j) in [(0, 1), (2, 7), (3, 3 + 8), (0, BLOCK - 1)] {
            let mut b = [1.0; BLOCK];
            (b[i], b[j]) = (-1.0, -2.0);
            assert!(!(block_sum(&b) < f64::INFINITY), "{i} {j}");
        }
    }

    #[test]
    fn exponent_tracks_the_scale() {
        let mut s = WeightSum::ZERO;
        assert_eq!(s.exponent(), 0);
        assert_eq!(s.ln(), f64::NEG_INFINITY);
        s.rescale();
        assert_eq!(s.exponent(), 64);
        s.rescale();
        assert_eq!(s.exponent(), 128);
    }

    #[test]
    fn absorb_aligns_scales() {
        let mut small = sum_of([1.0, 2.0]);
        let big = sum_of([f64::MAX, f64::MAX]);
        let factor = small.absorb(big);
        assert!(factor < 1.0);
        assert!((small.ln() - (f64::MAX.ln() + 2f64.ln())).abs() < 1e-12);
        let mut big = sum_of([f64::MAX, f64::MAX]);
        assert_eq!(big.absorb(sum_of([3.0])), 1.0);
        let mut a = sum_of([1.5]);
        a.absorb(sum_of([2.5]));
        assert_eq!(a.value(), 4.0);
        assert_eq!(a.scaled_in(&sum_of([7.0])), 7.0);
    }
}
