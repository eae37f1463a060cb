//! The one policy for an invalid resampling weight.
//!
//! A candidate is *valid* when its density `p` is positive and finite and
//! its resampling weight `w = g/p` is finite and non-negative (`-0.0`
//! included). Every other candidate is *invalid*: it counts in
//! [`Estimate::invalid`](crate::Estimate::invalid) and weighs 0, so it is
//! never selected. Every estimator of the crate decides validity here; the
//! reservoirs apply [`is_valid_weight`] to the weights they are handed.

/// A resampling weight in the caller's precision: `f64`, or `f32` as
/// renderers keep their weights and targets (pbrt-v4's `Float`, RTXDI's
/// `float`).
///
/// # Algorithm
///
/// Every weight is widened to `f64` on entry, exactly (each `f32` is an
/// `f64`), and the reservoirs accumulate in `f64` whatever the input
/// precision: a compensated, scaled running sum (Neumaier 1974), so that
/// the law of `f32` weights is the exact law of those `f32` values, with
/// no `f32` rounding of the running sum. An `f32` weight therefore selects
/// exactly as the same value as `f64` does, bit for bit
/// (`tests/f32_weights.rs`), and every law test of the `f64` path holds
/// for it. `f32::MAX` sums and `f32` subnormals are ordinary `f64` values.
/// The policy for bad values is the same: NaN, negative and infinite
/// `f32` weights are invalid.
///
/// # Performance
///
/// One conversion per weight (`cvtss2sd`, or nothing for `f64`); the state
/// of a reservoir is the same whatever the precision.
///
/// # Example
///
/// ```
/// use rand::SeedableRng;
///
/// let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
/// let mut reservoir = ris::Reservoir::new();
/// for (light, w) in [(0u32, 0.5f32), (1, 1.5), (2, f32::NAN)] {
///     reservoir.push(light, w, &mut rng);
/// }
/// assert_eq!((reservoir.weight_sum(), reservoir.invalid()), (2.0, 1));
/// ```
pub trait Weight: Copy + PartialEq + core::fmt::Debug + sealed::Sealed {
    /// Zero in this precision.
    const ZERO: Self;

    /// The weight as an `f64`, exactly.
    fn to_f64(self) -> f64;

    /// `x` rounded to this precision, to nearest: exact for `f64`; for
    /// `f32` a value beyond `f32::MAX` becomes `+inf` and one below half
    /// the smallest `f32` subnormal becomes 0.
    fn from_f64(x: f64) -> Self;
}

impl Weight for f64 {
    const ZERO: f64 = 0.0;

    #[inline(always)]
    fn to_f64(self) -> f64 {
        self
    }

    #[inline(always)]
    fn from_f64(x: f64) -> f64 {
        x
    }
}

impl Weight for f32 {
    const ZERO: f32 = 0.0;

    #[inline(always)]
    fn to_f64(self) -> f64 {
        f64::from(self)
    }

    #[inline(always)]
    fn from_f64(x: f64) -> f32 {
        // `as` rounds to nearest, ties to even, and saturates to ±inf.
        x as f32
    }
}

mod sealed {
    /// The precisions the reservoirs take: the trait is sealed so that its
    /// one method can grow without breaking an implementation elsewhere.
    pub trait Sealed {}
    impl Sealed for f64 {}
    impl Sealed for f32 {}
}

/// Whether `p` is a density a candidate may carry: positive and finite.
#[cfg(any(feature = "estimators", test))]
#[inline]
pub(crate) fn is_valid_density(pdf: f64) -> bool {
    // The positive finite values are exactly the bit patterns 1 to
    // bits(inf) − 1, which one subtraction maps to 0 to bits(inf) − 2;
    // +0 wraps to 2⁶⁴ − 1, and +inf, the NaNs, −0 and the negatives land
    // at bits(inf) − 1 or above. One integer compare, where
    // `p > 0 && p < inf` compiled to a class test of about ten
    // instructions, on the path of every candidate.
    pdf.to_bits().wrapping_sub(1) < f64::INFINITY.to_bits() - 1
}

/// Whether `w` is a valid weight: finite and `>= 0`, `-0.0` included.
#[inline]
pub(crate) fn is_valid_weight(w: f64) -> bool {
    // Adding +0.0 turns −0.0 into +0.0 and leaves everything else as it
    // is; then the valid weights are exactly the bit patterns of +0.0 up
    // to f64::MAX, below those of +inf, while NaN and the negatives (sign
    // bit set) lie above. One integer compare, where two float compares
    // are rewritten by the compiler into a longer class test.
    (w + 0.0).to_bits() < f64::INFINITY.to_bits()
}

/// The resampling weight `w = g/p` of a candidate, or NaN (an invalid
/// weight) when `p` is not a valid density (positive and finite): a NaN
/// or negative `g` already makes `g/p` invalid, and a weight must never
/// be made valid by two wrong signs. The estimators weigh every candidate
/// by it; a caller that draws its own candidates (the Python bindings, in
/// batches) uses it to apply the same policy.
///
/// # Example
///
/// ```
/// use ris::resampling_weight;
///
/// assert_eq!(resampling_weight(1.0, 0.5), 2.0);
/// assert!(resampling_weight(-1.0, -1.0).is_nan());
/// assert!(resampling_weight(1.0, 0.0).is_nan());
/// ```
#[cfg(any(feature = "estimators", test))]
#[inline]
pub fn resampling_weight(target: f64, pdf: f64) -> f64 {
    if is_valid_density(pdf) {
        target / pdf
    } else {
        f64::NAN
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::WeightError;

    #[test]
    fn a_density_is_positive_and_finite() {
        for pdf in [5e-324, f64::MIN_POSITIVE, 0.5, 1.0, f64::MAX] {
            assert!(is_valid_density(pdf), "{pdf:e}");
        }
        let nan_bits = [f64::NAN, -f64::NAN, f64::from_bits(0x7ff0_0000_0000_0001)];
        for pdf in [
            0.0,
            -0.0,
            -5e-324,
            -1.0,
            f64::MIN,
            f64::INFINITY,
            -f64::INFINITY,
        ]
        .into_iter()
        .chain(nan_bits)
        {
            assert!(!is_valid_density(pdf), "{pdf:e} ({:#x})", pdf.to_bits());
        }
    }

    #[test]
    fn resampling_weight_rejects_wrong_signs() {
        assert_eq!(resampling_weight(1.0, 0.5), 2.0);
        assert_eq!(resampling_weight(0.0, 0.5), 0.0);
        assert!(resampling_weight(-1.0, -1.0).is_nan());
        assert!(resampling_weight(f64::NAN, 1.0).is_nan());
        assert!(resampling_weight(1.0, 0.0).is_nan());
        assert!(resampling_weight(0.0, 0.0).is_nan());
        assert!(resampling_weight(1.0, f64::INFINITY).is_nan());
        assert!(resampling_weight(1.0, f64::NAN).is_nan());
    }

    #[test]
    fn is_valid_matches_check() {
        for w in [
            0.0,
            -0.0,
            1.0,
            -1.0,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            5e-324,
        ] {
            assert_eq!(is_valid_weight(w), WeightError::check(w).is_ok(), "{w}");
        }
    }
}
