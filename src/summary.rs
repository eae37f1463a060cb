//! What estimates report: one estimate, and the summary of a batch.

use crate::value::{Value, zero};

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
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Estimate<V = f64> {
    /// The estimate of `∫ f`: an `f64`, or a [`Value`] of the problem's
    /// (RGB, `[f64; N]`).
    pub value: V,
    /// Candidates whose resampling weight was NaN, negative or infinite (a
    /// target that is NaN or negative, or a density that is not positive);
    /// they count as weight 0.
    pub invalid: u64,
    /// Candidates where `g = 0` but `f ≠ 0` (some component of `f`, for a
    /// vector), when [`Ris::check_support`](crate::Ris::check_support) is
    /// on; otherwise 0.
    pub support_violations: u64,
}

impl<V: Value> Default for Estimate<V> {
    /// The estimate 0, with nothing counted.
    fn default() -> Self {
        Estimate {
            value: zero(),
            invalid: 0,
            support_violations: 0,
        }
    }
}

/// The summary of a batch of N independent estimates.
///
/// For a vector value (RGB, `[f64; N]`) the mean, the variance and the
/// standard error are per component: component `c` of each is what a
/// scalar problem whose integrand is component `c` of this one would
/// report from the same estimates. The one reduction is
/// [`deviation`](Self::deviation), the largest over the components.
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
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[non_exhaustive]
pub struct Summary<V = f64> {
    /// The mean of the N estimates: the batch's estimate of `∫ f`.
    pub mean: V,
    /// The sample variance of one estimate (divisor N − 1), per component;
    /// `None` for N = 1, where it is undefined.
    pub variance: Option<V>,
    /// The standard error of the mean, `√(variance / N)` per component;
    /// `None` for N = 1.
    pub std_error: Option<V>,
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

impl<V: Value> Summary<V> {
    /// Nanoseconds of wall time per candidate drawn.
    pub fn ns_per_candidate(&self) -> f64 {
        self.seconds * 1e9 / self.candidates_drawn as f64
    }

    /// `|mean − exact| / std_error`, the error in standard errors, and for
    /// a vector value the largest over its components; `None` when the
    /// standard error is undefined (N = 1) or zero in some component. A NaN
    /// in any component makes it NaN.
    ///
    /// A test of all N components at once at a false-alarm rate `α` bounds
    /// this by the two-sided normal quantile of `α / N` (Bonferroni).
    ///
    /// # Example
    ///
    /// ```
    /// use ris::{problems::book::Book, Estimator, Ris};
    ///
    /// let s = Ris::new(8, 1)?.run(&Book::new(), 10_000, 3)?;
    /// let sigma = s.std_error.unwrap();
    /// assert!((s.deviation(s.mean + 2.0 * sigma).unwrap() - 2.0).abs() < 1e-9);
    /// # Ok::<(), ris::ParamError>(())
    /// ```
    pub fn deviation(&self, exact: V) -> Option<f64> {
        let sigma = self.std_error?;
        (0..V::COMPONENTS).try_fold(0.0f64, |largest, c| {
            let s = sigma.component(c);
            let d = (self.mean.component(c) - exact.component(c)).abs() / s;
            // `f64::max` would drop a NaN; a NaN deviation must stay one.
            (s > 0.0).then_some(if d > largest || d.is_nan() {
                d
            } else {
                largest
            })
        })
    }
}
