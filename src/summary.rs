//! What estimates report: one estimate, and the summary of a batch.

/// The outcome of one estimate.
///
/// # Example
///
/// ```
/// use rand::SeedableRng;
/// use ris::{problems::book::Book, Estimator, Ris, Workspace};
///
/// let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
/// let estimate = Ris::new(8, 1)?.estimate(&Book::new(), &mut Workspace::new(), &mut rng);
/// assert!(estimate.value > 0.0);
/// assert_eq!((estimate.invalid, estimate.support_violations), (0, 0));
/// # Ok::<(), ris::ParamError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Estimate {
    /// The estimate of `∫ f`.
    pub value: f64,
    /// Candidates whose resampling weight was NaN, negative or infinite (a
    /// target that is NaN or negative, or a density that is not positive);
    /// they count as weight 0.
    pub invalid: u64,
    /// Candidates where `g = 0` but `f ≠ 0`, when
    /// [`Ris::check_support`](crate::Ris::check_support) is on; otherwise 0.
    pub support_violations: u64,
}

/// The summary of a batch of N independent estimates.
///
/// # Example
///
/// ```
/// use ris::{problems::book::Book, Estimator, Ris};
///
/// let summary = Ris::new(8, 1)?.run(&Book::new(), 1000, 3)?;
/// assert_eq!((summary.estimates, summary.candidates, summary.draws), (1000, 8, 1));
/// assert_eq!(summary.candidates_drawn, 8000);
/// assert!(summary.variance.unwrap() > 0.0);
/// # Ok::<(), ris::ParamError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct Summary {
    /// The mean of the N estimates: the batch's estimate of `∫ f`.
    pub mean: f64,
    /// The sample variance of one estimate (divisor N − 1); `None` for
    /// N = 1, where it is undefined.
    pub variance: Option<f64>,
    /// The standard error of the mean, `√(variance / N)`; `None` for N = 1.
    pub std_error: Option<f64>,
    /// N, the number of estimates.
    pub estimates: usize,
    /// M, the candidates per estimate.
    pub candidates: usize,
    /// K, the draws per estimate.
    pub draws: usize,
    /// N · M, the candidates drawn in all.
    pub candidates_drawn: u64,
    /// Candidates with an invalid resampling weight, counted as weight 0.
    pub invalid: u64,
    /// Candidates with `g = 0` but `f ≠ 0` (only counted when the estimator
    /// checks its support).
    pub support_violations: u64,
    /// Wall-clock seconds for the whole batch.
    pub seconds: f64,
}

impl Summary {
    /// Nanoseconds of wall time per candidate drawn.
    pub fn ns_per_candidate(&self) -> f64 {
        self.seconds * 1e9 / self.candidates_drawn as f64
    }

    /// `|mean − exact| / std_error`, the error in standard errors; `None`
    /// when the standard error is undefined or zero.
    pub fn deviation(&self, exact: f64) -> Option<f64> {
        self.std_error
            .filter(|&s| s > 0.0)
            .map(|s| (self.mean - exact).abs() / s)
    }
}
