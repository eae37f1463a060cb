//! The running mean and variance of a stream of values.

/// The running mean and variance of a stream of values (Welford), which
/// two streams' moments can merge (Chan et al.): merged in a fixed order,
/// the result is the same bit for bit however the stream was cut.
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
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Moments {
    count: f64,
    mean: f64,
    /// Σ (x − mean)².
    squares: f64,
}

impl Moments {
    /// No values yet.
    pub const fn new() -> Moments {
        Moments {
            count: 0.0,
            mean: 0.0,
            squares: 0.0,
        }
    }

    /// Adds one value.
    #[inline]
    pub fn add(&mut self, x: f64) {
        self.count += 1.0;
        let delta = x - self.mean;
        self.mean += delta / self.count;
        self.squares += delta * (x - self.mean);
    }

    /// The moments of both streams, `self`'s values first.
    pub fn merge(self, other: Moments) -> Moments {
        let count = self.count + other.count;
        if count == 0.0 {
            return Moments::new();
        }
        let delta = other.mean - self.mean;
        Moments {
            count,
            mean: self.mean + delta * other.count / count,
            squares: self.squares
                + other.squares
                + delta * delta * self.count * other.count / count,
        }
    }

    /// The number of values.
    pub fn count(&self) -> u64 {
        self.count as u64
    }

    /// Their mean; 0 for none.
    pub fn mean(&self) -> f64 {
        self.mean
    }

    /// Their sample variance (divisor n − 1); `None` for fewer than two.
    pub fn sample_variance(&self) -> Option<f64> {
        (self.count > 1.0).then(|| self.squares / (self.count - 1.0))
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
