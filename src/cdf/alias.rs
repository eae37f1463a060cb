//! Walker's alias table, built by Vose's method.

use alloc::vec;
use alloc::vec::Vec;
use rand::{Rng, RngExt};

use super::safe_scale;
use crate::error::WeightError;
use crate::uniform::closed_open;

/// A discrete distribution `w_i / Σw` sampled in O(1) by Walker's alias
/// method.
///
/// # Algorithm
///
/// Walker (1977), built by Vose's (1991) stable method as in pbrt-v4's
/// `AliasTable`: scale the weights to `q_i = M · w_i / Σw`, then repeatedly
/// pair an entry with `q < 1` with one with `q ≥ 1`, giving column `i` the
/// threshold `q_i` and the alias of the large entry. Sampling picks a
/// column `i` uniformly and returns `i` if `u < q_i`, else its alias.
///
/// Rounding can leave entries unpaired at the end. A leftover large entry
/// gets threshold 1; a leftover small one keeps its own `q_i` and takes the
/// largest weight as its alias, so a zero weight is never returned (the
/// textbook sets every leftover to 1, which would select a zero weight).
///
/// # Performance
///
/// Building costs O(M) time and three words of memory per weight; each
/// sample costs two random `u64`s and no search.
///
/// # Example
///
/// ```
/// use rand::SeedableRng;
/// use ris::cdf::AliasTable;
///
/// let table = AliasTable::new(&[1.0, 0.0, 3.0])?;
/// let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
/// let i = table.sample(&mut rng);
/// assert!(i == 0 || i == 2);
/// assert_eq!(table.probability(0), 0.25);
/// # Ok::<(), ris::WeightError>(())
/// ```
///
/// # Errors
///
/// [`AliasTable::new`] returns the [`WeightError`] of the first invalid
/// weight, or [`WeightError::NoPositiveWeight`] when no weight is positive.
///
/// # Panics
///
/// [`probability`](Self::probability) panics for an index out of range, and
/// [`sample_at`](Self::sample_at) for a column out of range, as slice
/// indexing does. [`sample`](Self::sample) never panics.
#[derive(Debug, Clone, PartialEq)]
pub struct AliasTable {
    /// Column i returns i when u < threshold[i], else alias[i].
    threshold: Vec<f64>,
    alias: Vec<usize>,
    /// w_i / Σw.
    probability: Vec<f64>,
}

impl AliasTable {
    /// Builds the table from `weights`.
    ///
    /// # Errors
    ///
    /// See [the type's docs](Self#errors).
    pub fn new(weights: &[f64]) -> Result<AliasTable, WeightError> {
        for &w in weights {
            WeightError::check(w)?;
        }
        let scale = safe_scale(weights, weights.iter().sum());
        let total: f64 = weights.iter().map(|&w| w * scale).sum();
        if !(total > 0.0) {
            return Err(WeightError::NoPositiveWeight);
        }
        let n = weights.len();
        // w/Σw ≤ 1 first, then × n: no overflow and no loss for subnormals.
        let probability: Vec<f64> = weights.iter().map(|&w| w * scale / total).collect();
        let mut threshold: Vec<f64> = probability.iter().map(|&p| p * n as f64).collect();
        let largest = (0..n)
            .max_by(|&a, &b| weights[a].total_cmp(&weights[b]))
            .expect("a positive weight exists");
        let mut alias = vec![largest; n];
        let (mut small, mut large): (Vec<usize>, Vec<usize>) =
            (0..n).partition(|&i| threshold[i] < 1.0);
        while let (Some(&s), Some(&l)) = (small.last(), large.last()) {
            small.pop();
            alias[s] = l;
            // The large entry gives 1 − q_s of its mass to column s.
            threshold[l] = (threshold[l] + threshold[s]) - 1.0;
            if threshold[l] < 1.0 {
                large.pop();
                small.push(l);
            }
        }
        for l in large {
            threshold[l] = 1.0;
        }
        // Leftover small entries keep q_i and alias the largest weight.
        for s in small {
            if probability[s] == 0.0 {
                threshold[s] = 0.0;
            }
            alias[s] = largest;
        }
        Ok(AliasTable {
            threshold,
            alias,
            probability,
        })
    }

    /// The number of weights, M.
    pub fn len(&self) -> usize {
        self.threshold.len()
    }

    /// Always false: a table holds at least one positive weight.
    pub fn is_empty(&self) -> bool {
        self.threshold.is_empty()
    }

    /// Draws an index with probability `w_i / Σw`.
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> usize {
        let column = rng.random_range(0..self.threshold.len());
        self.sample_at(column, closed_open(rng))
    }

    /// The index that column `column` and uniform `u ∈ [0, 1)` select. A
    /// `u` below 0, or NaN, reads as 0, so that a zero weight (threshold 0)
    /// is never returned.
    ///
    /// # Panics
    ///
    /// When `column >= self.len()`.
    ///
    /// # Example
    ///
    /// ```
    /// use ris::cdf::AliasTable;
    ///
    /// let table = AliasTable::new(&[1.0, 0.0, 3.0])?;
    /// for column in 0..table.len() {
    ///     assert_ne!(table.sample_at(column, 0.5), 1, "weight 0 is never drawn");
    /// }
    /// # Ok::<(), ris::WeightError>(())
    /// ```
    pub fn sample_at(&self, column: usize, u: f64) -> usize {
        if u.max(0.0) < self.threshold[column] {
            column
        } else {
            self.alias[column]
        }
    }

    /// `w_i / Σw`, the probability that [`sample`](Self::sample) returns
    /// `index` in exact arithmetic.
    ///
    /// # Panics
    ///
    /// When `index >= self.len()`.
    pub fn probability(&self, index: usize) -> f64 {
        self.probability[index]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The exact probability of each index in the table's own arithmetic.
    fn realised(table: &AliasTable) -> Vec<f64> {
        let n = table.len() as f64;
        let mut p = vec![0.0; table.len()];
        for i in 0..table.len() {
            let t = table.threshold[i].clamp(0.0, 1.0);
            p[i] += t / n;
            p[table.alias[i]] += (1.0 - t) / n;
        }
        p
    }

    #[test]
    fn rejects_bad_weights() {
        assert_eq!(AliasTable::new(&[]), Err(WeightError::NoPositiveWeight));
        assert_eq!(AliasTable::new(&[0.0]), Err(WeightError::NoPositiveWeight));
        assert_eq!(AliasTable::new(&[f64::NAN]), Err(WeightError::NotANumber));
        assert_eq!(AliasTable::new(&[1.0, -2.0]), Err(WeightError::Negative));
        assert_eq!(
            AliasTable::new(&[f64::INFINITY]),
            Err(WeightError::Infinite)
        );
    }

    #[test]
    fn realised_law_matches_weights() {
        let w = [1.0, 0.0, 3.0, 2.0, 0.0, 10.0, 0.5];
        let total: f64 = w.iter().sum();
        let table = AliasTable::new(&w).unwrap();
        assert_eq!((table.len(), table.is_empty()), (7, false));
        for (i, p) in realised(&table).into_iter().enumerate() {
            assert!((p - w[i] / total).abs() < 1e-15, "{i}: {p}");
            assert_eq!(table.probability(i), w[i] / total);
        }
    }

    #[test]
    fn zero_weights_are_never_returned() {
        let w = [0.0, 1e-300, 0.0, 1.0, 0.0];
        let table = AliasTable::new(&w).unwrap();
        for column in 0..w.len() {
            for u in [0.0, 0.5, 1.0 - f64::EPSILON, -1.0, f64::NAN, 2.0] {
                let i = table.sample_at(column, u);
                assert!(w[i] > 0.0, "column {column}, u {u} gave {i}");
            }
        }
    }

    /// The documented panic: a column past the end, as slice indexing.
    #[test]
    #[should_panic(expected = "index out of bounds")]
    fn sample_at_panics_for_a_column_out_of_range() {
        let table = AliasTable::new(&[1.0, 2.0]).unwrap();
        table.sample_at(2, 0.5);
    }

    #[test]
    fn huge_and_tiny_weights() {
        let table = AliasTable::new(&[f64::MAX, f64::MAX, f64::MAX / 2.0]).unwrap();
        assert_eq!(table.probability(0), 0.4);
        let p = realised(&table);
        assert!((p[2] - 0.2).abs() < 1e-15);
        let table = AliasTable::new(&[5e-324; 8]).unwrap();
        assert_eq!(table.probability(3), 0.125);
    }
}
