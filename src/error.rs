//! The crate's error types.

use core::fmt;

/// Why a resampling weight was rejected.
///
/// Resampling weights must be finite and non-negative. `-0.0` is a valid
/// zero. The infallible `push` methods treat every rejected weight as weight
/// 0 and count it in `invalid()`; the `try_*` methods and the table
/// constructors return this error instead.
///
/// # Example
///
/// ```
/// use ris::WeightError;
///
/// assert_eq!(WeightError::check(2.0), Ok(2.0));
/// assert_eq!(WeightError::check(-0.0), Ok(-0.0));
/// assert_eq!(WeightError::check(f64::NAN), Err(WeightError::NotANumber));
/// assert_eq!(WeightError::check(-1.0), Err(WeightError::Negative));
/// assert_eq!(WeightError::check(f64::INFINITY), Err(WeightError::Infinite));
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum WeightError {
    /// A weight was NaN.
    NotANumber,
    /// A weight was negative (below `-0.0`).
    Negative,
    /// A weight was `+inf`.
    Infinite,
    /// A table was built from a list with no positive weight (including an
    /// empty list), so there is nothing to sample.
    NoPositiveWeight,
}

impl WeightError {
    /// Returns `w` if it is a valid weight, else the reason it is not.
    ///
    /// # Errors
    ///
    /// [`NotANumber`](Self::NotANumber), [`Negative`](Self::Negative) or
    /// [`Infinite`](Self::Infinite), after the first that applies.
    #[inline]
    pub fn check(w: f64) -> Result<f64, WeightError> {
        // `!(w >= 0.0)` is true for NaN as well as for negative numbers, so a
        // single compare guards the common path; the cause is sorted out only
        // when it fails.
        if !(w >= 0.0) {
            Err(if w.is_nan() {
                WeightError::NotANumber
            } else {
                WeightError::Negative
            })
        } else if w == f64::INFINITY {
            Err(WeightError::Infinite)
        } else {
            Ok(w)
        }
    }
}

/// The weight check the reservoirs share, written once in `weight`.
pub(crate) use crate::weight::is_valid_weight;

impl fmt::Display for WeightError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            WeightError::NotANumber => "weight is NaN",
            WeightError::Negative => "weight is negative",
            WeightError::Infinite => "weight is infinite",
            WeightError::NoPositiveWeight => "no weight is positive",
        })
    }
}

impl core::error::Error for WeightError {}

/// Why an estimator's parameters were rejected.
///
/// # Example
///
/// ```
/// use ris::{ParamError, Ris};
///
/// assert_eq!(Ris::new(0, 1).unwrap_err(), ParamError::ZeroCandidates);
/// assert_eq!(Ris::new(8, 0).unwrap_err(), ParamError::ZeroDraws);
/// ```
#[cfg(feature = "estimators")]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum ParamError {
    /// M, the number of candidates per estimate, was 0.
    ZeroCandidates,
    /// K, the number of draws per candidate set, was 0.
    ZeroDraws,
    /// N, the number of estimates in a batch, was 0.
    ZeroEstimates,
    /// A multiple-source estimator's number of per-source counts differs
    /// from the problem's number of sources.
    SourceCount,
}

#[cfg(feature = "estimators")]
impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            ParamError::ZeroCandidates => "the number of candidates M must be at least 1",
            ParamError::ZeroDraws => "the number of draws K must be at least 1",
            ParamError::ZeroEstimates => "the number of estimates N must be at least 1",
            ParamError::SourceCount => "there must be one candidate count per source",
        })
    }
}

#[cfg(feature = "estimators")]
impl core::error::Error for ParamError {}

/// Why a finished reservoir or a combination of them was rejected, by the
/// `try_` methods of [`reuse`](crate::reuse).
///
/// The plain methods never return it for a bad value: an invalid W,
/// target or Jacobian counts as 0 there, is counted, and is never
/// selected, as an invalid weight is in
/// [`Reservoir::push`](crate::Reservoir::push). A combination set up
/// wrongly (a canonical index out of range, pairwise MIS with confidences
/// that do not add up) panics in the plain methods and is this error in
/// the `try_` ones.
///
/// # Example
///
/// ```
/// use ris::reuse::{Finished, Reuse, ReuseWeights};
/// use ris::ReuseError;
///
/// assert_eq!(
///     Finished::try_new(1u32, f64::NAN, 1.0, 4).unwrap_err(),
///     ReuseError::InvalidContributionWeight
/// );
/// // The plain constructor makes the empty reservoir instead.
/// assert!(Finished::new(1u32, f64::NAN, 1.0, 4).is_empty());
/// let inputs = [Finished::new(1u32, 0.5, 2.0, 4)];
/// let mut rng = <rand_xoshiro::Xoshiro256PlusPlus as rand::SeedableRng>::seed_from_u64(1);
/// let mut reuse = Reuse::new(ReuseWeights::Pairwise);
/// let error = reuse.try_combine(&inputs, 3, |_, _| 1.0, &mut rng).unwrap_err();
/// assert_eq!(error, ReuseError::NoCanonical);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum ReuseError {
    /// A contribution weight W was NaN, negative or infinite, or its true
    /// value exceeds the largest finite value of its precision.
    InvalidContributionWeight,
    /// The index of the canonical input (this domain's own reservoir) is
    /// not an index of the inputs.
    NoCanonical,
    /// Pairwise MIS was asked of a canonical input of confidence 0: the
    /// canonical input must cover this domain's target, so it must stand
    /// for at least one candidate.
    CanonicalWithoutConfidence,
    /// A target value was NaN, negative or infinite.
    InvalidTarget,
    /// A shift's Jacobian was NaN, negative or infinite.
    InvalidJacobian,
    /// The neighbours added to a pairwise combination do not have the
    /// total confidence it was started with.
    ConfidenceMismatch,
}

impl fmt::Display for ReuseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            ReuseError::InvalidContributionWeight => {
                "a contribution weight must be finite and non-negative"
            }
            ReuseError::NoCanonical => "the canonical input's index is out of range",
            ReuseError::CanonicalWithoutConfidence => {
                "pairwise MIS needs a canonical input of confidence at least 1"
            }
            ReuseError::InvalidTarget => "a target value must be finite and non-negative",
            ReuseError::InvalidJacobian => "a Jacobian must be finite and non-negative",
            ReuseError::ConfidenceMismatch => {
                "the neighbours' confidences do not sum to the total the combination started with"
            }
        })
    }
}

impl core::error::Error for ReuseError {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn check_sorts_every_cause() {
        assert_eq!(WeightError::check(0.0), Ok(0.0));
        assert_eq!(WeightError::check(f64::MAX), Ok(f64::MAX));
        assert_eq!(WeightError::check(5e-324), Ok(5e-324));
        assert!(WeightError::check(-0.0).unwrap().is_sign_negative());
        assert_eq!(WeightError::check(-f64::NAN), Err(WeightError::NotANumber));
        assert_eq!(WeightError::check(-5e-324), Err(WeightError::Negative));
        assert_eq!(
            WeightError::check(f64::NEG_INFINITY),
            Err(WeightError::Negative)
        );
        assert_eq!(
            WeightError::check(f64::INFINITY),
            Err(WeightError::Infinite)
        );
    }

    #[test]
    fn messages_are_one_line() {
        for e in [
            WeightError::NotANumber,
            WeightError::Negative,
            WeightError::Infinite,
            WeightError::NoPositiveWeight,
        ] {
            let s = e.to_string();
            assert!(!s.is_empty() && !s.contains('\n'));
        }
        #[cfg(feature = "estimators")]
        for e in [
            ParamError::ZeroCandidates,
            ParamError::ZeroDraws,
            ParamError::ZeroEstimates,
        ] {
            assert!(e.to_string().contains("at least 1"));
        }
        #[cfg(feature = "estimators")]
        assert!(ParamError::SourceCount.to_string().contains("per source"));
        for e in [
            ReuseError::InvalidContributionWeight,
            ReuseError::NoCanonical,
            ReuseError::CanonicalWithoutConfidence,
            ReuseError::InvalidTarget,
            ReuseError::InvalidJacobian,
            ReuseError::ConfidenceMismatch,
        ] {
            let s = e.to_string();
            assert!(!s.is_empty() && !s.contains('\n'));
        }
    }
}
