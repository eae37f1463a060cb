//! The running mean and variance of a stream of values.

use crate::value::{Value, map, zero, zip};

/// The running mean and variance of a stream of values (Welford), which
/// two streams' moments can merge (Chan et al.): merged in a fixed order,
/// the result is the same bit for bit however the stream was cut.
///
/// The values are `f64`, or any [`Value`] (RGB, `[f64; N]`), whose
/// components are followed apart: component `c` of the mean and of the
/// variance is, bit for bit, what the scalar moments of component `c`
/// would be.
///
/// # Example
///
/// ```
/// use ris::batch::Moments;
///
/// let mut left = Moments::new();
/// [1.0, 2.0].into_iter().for_each(|x| left.add(x));
/// let mut right = Moments::new();
/// right.add(6.0);
/// let all = left.merge(right);
/// assert_eq!((all.count(), all.mean()), (3, 3.0));
/// assert_eq!(all.sample_variance(), Some(7.0));
/// assert_eq!(Moments::new().sample_variance(), None);
///
/// let mut rgb = Moments::<[f64; 3]>::empty();
/// rgb.add([1.0, 0.0, 2.0]);
/// rgb.add([3.0, 0.0, 2.0]);
/// assert_eq!(rgb.mean(), [2.0, 0.0, 2.0]);
/// assert_eq!(rgb.sample_variance(), Some([2.0, 0.0, 0.0]));
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(
        into = "crate::stored::moments::Stored<V>",
        try_from = "crate::stored::moments::Stored<V>",
        bound = "V: Value + serde::Serialize + serde::de::DeserializeOwned"
    )
)]
pub struct Moments<V = f64> {
    count: f64,
    mean: V,
    /// Σ (x − mean)², per component.
    squares: V,
}

impl Moments {
    /// No values yet, of type `f64`; [`empty`](Self::empty) for any value.
    pub const fn new() -> Moments {
        Moments {
            count: 0.0,
            mean: 0.0,
            squares: 0.0,
        }
    }
}

impl<V: Value> Default for Moments<V> {
    fn default() -> Self {
        Self::empty()
    }
}

impl<V: Value> Moments<V> {
    /// No values yet.
    pub fn empty() -> Moments<V> {
        Moments {
            count: 0.0,
            mean: zero(),
            squares: zero(),
        }
    }

    /// Adds one value.
    #[inline]
    pub fn add(&mut self, x: V) {
        self.count += 1.0;
        let count = self.count;
        let delta = zip(x, self.mean, |x, mean| x - mean);
        self.mean = zip(self.mean, delta, |mean, delta| mean + delta / count);
        let after = zip(x, self.mean, |x, mean| x - mean);
        self.squares = V::from_components(|c| {
            self.squares.component(c) + delta.component(c) * after.component(c)
        });
    }

    /// The moments of both streams, `self`'s values first.
    pub fn merge(self, other: Moments<V>) -> Moments<V> {
        let count = self.count + other.count;
        if count == 0.0 {
            return Moments::empty();
        }
        let delta = zip(other.mean, self.mean, |b, a| b - a);
        Moments {
            count,
            mean: zip(self.mean, delta, |a, delta| a + delta * other.count / count),
            squares: V::from_components(|c| {
                let d = delta.component(c);
                self.squares.component(c)
                    + other.squares.component(c)
                    + d * d * self.count * other.count / count
            }),
        }
    }

    /// The count, the mean and the sum of squared deviations, as stored.
    #[cfg(feature = "serde")]
    pub(crate) fn parts(self) -> (u64, V, V) {
        (self.count as u64, self.mean, self.squares)
    }

    /// The moments from their stored parts (checked by the caller).
    #[cfg(feature = "serde")]
    pub(crate) fn from_parts(count: u64, mean: V, squares: V) -> Self {
        Moments {
            count: count as f64,
            mean,
            squares,
        }
    }

    /// The number of values.
    pub fn count(&self) -> u64 {
        self.count as u64
    }

    /// Their mean; 0 for none.
    pub fn mean(&self) -> V {
        self.mean
    }

    /// Their sample variance (divisor n − 1); `None` for fewer than two.
    pub fn sample_variance(&self) -> Option<V> {
        let n = self.count - 1.0;
        (self.count > 1.0).then(|| map(self.squares, |squares| squares / n))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moments_match_two_pass_formulas() {
        let xs: Vec<f64> = (0..200).map(|i| ((i * 37) % 101) as f64 / 7.0).collect();
        let mut left = Moments::default();
        let mut right = Moments::default();
        xs[..77].iter().for_each(|&x| left.add(x));
        xs[77..].iter().for_each(|&x| right.add(x));
        let m = left.merge(right);
        let mean = xs.iter().sum::<f64>() / 200.0;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / 199.0;
        assert!((m.mean() - mean).abs() < 1e-12);
        assert!((m.sample_variance().unwrap() - var).abs() < 1e-10);
        assert_eq!(m.count(), 200);
    }

    #[test]
    fn empty_streams_merge() {
        let mut one = Moments::new();
        one.add(2.5);
        assert_eq!(Moments::new().merge(one), one);
        assert_eq!(one.merge(Moments::new()), one);
        assert_eq!(Moments::new().merge(Moments::new()), Moments::new());
    }
}
