//! The one policy for an invalid resampling weight.
//!
//! A candidate is *valid* when its density `p` is positive and finite and
//! its resampling weight `w = g/p` is finite and non-negative (`-0.0`
//! included). Every other candidate is *invalid*: it counts in
//! [`Estimate::invalid`](crate::Estimate::invalid) and weighs 0, so it is
//! never selected. Every estimator of the crate decides validity here; the
//! reservoirs apply [`is_valid_weight`] to the weights they are handed.

/// Whether `p` is a density a candidate may carry: positive and finite.
/// `p > 0.0` is false for NaN too.
#[cfg(any(feature = "estimators", test))]
#[inline]
pub(crate) fn is_valid_density(pdf: f64) -> bool {
    pdf > 0.0 && pdf < f64::INFINITY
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

/// `w = g/p`, or NaN (an invalid weight) when `p` is not a valid density:
/// a NaN or negative `g` already makes `g/p` invalid, and a weight must
/// never be made valid by two wrong signs.
#[cfg(any(feature = "estimators", test))]
#[inline]
pub(crate) fn resampling_weight(target: f64, pdf: f64) -> f64 {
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
