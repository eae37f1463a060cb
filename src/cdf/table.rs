//! A stored CDF sampled by binary search.

use alloc::vec::Vec;
use rand::Rng;

use super::{last_positive, safe_scale, scaled_target};
use crate::error::WeightError;
use crate::uniform::closed_open;

/// A discrete distribution `w_i / Σw` stored as its cumulative sums, sampled
/// by binary search.
///
/// # Algorithm
///
/// Inverse-CDF sampling (pbrt-v4's `PiecewiseConstant1D`, discrete): store
/// `C_i = w₀ + … + w_i`, draw `u ∈ [0, 1)`, and return the first `i` with
/// `C_i > u · C_{n−1}`. Zero weights repeat the previous sum and are never
/// returned; when rounding leaves no sum above `u·C_{n−1}`, the last
/// positive index is returned, as in [`scan`](super::scan). Weights whose
/// sum would overflow are scaled by an exact power of two first.
///
/// # Performance
///
/// Building costs one pass and M words of memory; each sample costs one
/// random `u64` and a binary search of ⌈log₂ M⌉ steps.
///
/// # Example
///
/// ```
/// use rand::SeedableRng;
/// use ris::cdf::Cdf;
///
/// let cdf = Cdf::new(&[1.0, 0.0, 3.0])?;
/// let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
/// let i = cdf.sample(&mut rng);
/// assert!(i == 0 || i == 2);
/// assert_eq!(cdf.probability(2), 0.75);
/// # Ok::<(), ris::WeightError>(())
/// ```
///
/// # Errors
///
/// [`Cdf::new`] returns the [`WeightError`] of the first invalid weight, or
/// [`WeightError::NoPositiveWeight`] when no weight is positive.
///
/// # Panics
///
/// [`probability`](Self::probability) panics for an index out of range.
/// Sampling never panics.
#[derive(Debug, Clone, PartialEq)]
pub struct Cdf {
    cumulative: Vec<f64>,
    last_positive: usize,
}

impl Cdf {
    /// Builds the table from `weights`.
    ///
    /// # Errors
    ///
    /// See [the type's docs](Self#errors).
    pub fn new(weights: &[f64]) -> Result<Cdf, WeightError> {
        for &w in weights {
            WeightError::check(w)?;
        }
        let last_positive = last_positive(weights).ok_or(WeightError::NoPositiveWeight)?;
        let scale = safe_scale(weights, weights.iter().sum());
        let mut running = 0.0;
        let cumulative = weights
            .iter()
            .map(|&w| {
                running += w * scale;
                running
            })
            .collect();
        Ok(Cdf {
            cumulative,
            last_positive,
        })
    }

    /// The number of weights, M.
    pub fn len(&self) -> usize {
        self.cumulative.len()
    }

    /// Always false: a table holds at least one positive weight.
    pub fn is_empty(&self) -> bool {
        self.cumulative.is_empty()
    }

    /// Draws an index with probability `w_i / Σw`.
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> usize {
        self.sample_at(closed_open(rng))
    }

    /// The index that the uniform `u ∈ [0, 1)` selects: the first with
    /// `C_i > u · Σw`, or the last positive index when there is none. As in
    /// [`scan`](super::scan), `u ≤ 0` and NaN select the first positive
    /// index.
    pub fn sample_at(&self, u: f64) -> usize {
        let target = scaled_target(u, self.total());
        let i = self.cumulative.partition_point(|&c| c <= target);
        if i < self.cumulative.len() {
            i
        } else {
            self.last_positive
        }
    }

    /// The probability that [`sample`](Self::sample) returns `index`:
    /// `(C_i − C_{i−1}) / Σw`.
    ///
    /// # Panics
    ///
    /// When `index >= self.len()`.
    pub fn probability(&self, index: usize) -> f64 {
        let below = if index == 0 {
            0.0
        } else {
            self.cumulative[index - 1]
        };
        (self.cumulative[index] - below) / self.total()
    }

    fn total(&self) -> f64 {
        self.cumulative[self.cumulative.len() - 1]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    #[test]
    fn rejects_bad_weights() {
        assert_eq!(Cdf::new(&[]), Err(WeightError::NoPositiveWeight));
        assert_eq!(Cdf::new(&[0.0, -0.0]), Err(WeightError::NoPositiveWeight));
        assert_eq!(Cdf::new(&[1.0, f64::NAN]), Err(WeightError::NotANumber));
        assert_eq!(Cdf::new(&[-1.0, 1.0]), Err(WeightError::Negative));
        assert_eq!(Cdf::new(&[f64::INFINITY]), Err(WeightError::Infinite));
    }

    #[test]
    fn sample_at_matches_scan() {
        let w = [0.0, 1.0, 2.0, 0.0, 1.0, 0.0];
        let cdf = Cdf::new(&w).unwrap();
        assert_eq!((cdf.len(), cdf.is_empty()), (6, false));
        for k in 0..=100 {
            let u = k as f64 / 100.0;
            assert_eq!(Some(cdf.sample_at(u)), super::super::scan(&w, u), "u = {u}");
        }
        assert_eq!(cdf.sample_at(1.0 - f64::EPSILON / 2.0), 4);
        assert_eq!(cdf.sample_at(f64::NAN), 1);
        assert_eq!(cdf.sample_at(-1.0), 1);
        assert_eq!(cdf.sample_at(2.0), 4);
    }

    #[test]
    fn probabilities_and_samples() {
        let cdf = Cdf::new(&[1.0, 0.0, 3.0]).unwrap();
        assert_eq!(cdf.probability(0), 0.25);
        assert_eq!(cdf.probability(1), 0.0);
        assert_eq!(cdf.probability(2), 0.75);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(4);
        for _ in 0..1000 {
            assert_ne!(cdf.sample(&mut rng), 1);
        }
    }

    #[test]
    fn huge_weights_do_not_overflow() {
        let cdf = Cdf::new(&[f64::MAX, f64::MAX, f64::MAX / 2.0]).unwrap();
        // The sums round in the last bit, so the law is 0.4/0.4/0.2 to 1 ulp.
        assert!((cdf.probability(0) - 0.4).abs() < 1e-15);
        assert!((cdf.probability(2) - 0.2).abs() < 1e-15);
    }
}
