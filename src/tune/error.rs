//! Why the tuner gave no recommendation.

use core::fmt;

use crate::error::ParamError;

/// Why [`tune`](super::tune) gave no recommendation.
///
/// # Example
///
/// ```
/// use ris::tune::TuneError;
///
/// let error = TuneError::Unreachable { target_error: 1e-300, estimates: f64::INFINITY };
/// assert!(error.to_string().contains("more than 2^64"));
/// assert!(!error.to_string().contains("inf"));
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum TuneError {
    /// The grid of M or K was empty or had a 0 in it.
    Param(ParamError),
    /// The tolerance was not a positive finite number.
    Tolerance(f64),
    /// The budget could not measure the grid's first point or time the
    /// grid in the fewest blocks that give an interval.
    Budget {
        /// The budget, in seconds.
        budget: f64,
        /// About the least budget that would do, in seconds.
        needed: f64,
    },
    /// The standard error asked for needs N = σ²/ε² estimates, more than
    /// fit in a `u64`.
    Unreachable {
        /// ε, the standard error asked for.
        target_error: f64,
        /// σ²/ε² at the upper end of the best variance's interval.
        estimates: f64,
    },
}

impl From<ParamError> for TuneError {
    fn from(error: ParamError) -> TuneError {
        TuneError::Param(error)
    }
}

impl fmt::Display for TuneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TuneError::Param(error) => error.fmt(f),
            TuneError::Tolerance(t) => {
                write!(f, "the tolerance {t:e} is not a positive finite number")
            }
            TuneError::Budget { budget, needed } => write!(
                f,
                "a budget of {budget} s is too small to measure the grid: it needs about {needed:.3} s"
            ),
            TuneError::Unreachable {
                target_error,
                estimates,
            } if estimates.is_finite() => write!(
                f,
                "a standard error of {target_error:e} needs N = σ²/ε² = {estimates:.3e} estimates, more than 2^64"
            ),
            TuneError::Unreachable { target_error, .. } => write!(
                f,
                "a standard error of {target_error:e} needs N = σ²/ε² estimates beyond 1.8e308 (ε² underflows), more than 2^64"
            ),
        }
    }
}

impl std::error::Error for TuneError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            TuneError::Param(error) => Some(error),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_are_one_line_and_name_the_numbers() {
        let cases = [
            (TuneError::Param(ParamError::ZeroDraws), "draws K"),
            (TuneError::Tolerance(f64::NAN), "NaN"),
            (
                TuneError::Budget {
                    budget: 0.001,
                    needed: 0.25,
                },
                "0.250 s",
            ),
            (
                TuneError::Unreachable {
                    target_error: 1e-300,
                    estimates: 1.5e20,
                },
                "1.500e20",
            ),
        ];
        for (error, needle) in cases {
            let text = error.to_string();
            assert!(text.contains(needle) && !text.contains('\n'), "{text}");
        }
    }
}
