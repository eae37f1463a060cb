//! An integrand made artificially expensive, standing in for a shadow ray.

use std::hint::black_box;
use std::time::Instant;

use rand::Rng;

use ris::{Candidate, Problem};

/// A problem whose integrand also spins a busy loop of a calibrated length:
/// the stand-in for the expensive part of an integrand (visibility, in a
/// renderer) that RIS evaluates only on selected samples.
///
/// The source and target are the inner problem's, so candidates stay cheap
/// while T_Y grows: the speed–accuracy trade then moves towards larger M.
///
/// # Example
///
/// ```
/// use ris::problems::book::Book;
/// use ris_cli::costly::WithIntegrandCost;
/// use ris::Problem;
///
/// let costly = WithIntegrandCost::with_spins(Book::new(), 1000);
/// assert_eq!(costly.integrand(&1.0), Book::new().integrand(&1.0));
/// assert_eq!(costly.spins(), 1000);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WithIntegrandCost<P> {
    inner: P,
    spins: u64,
}

impl<P> WithIntegrandCost<P> {
    /// `inner` with `spins` iterations of busy work per integrand call.
    pub fn with_spins(inner: P, spins: u64) -> Self {
        WithIntegrandCost { inner, spins }
    }

    /// `inner` with about `nanoseconds` of busy work per integrand call on
    /// this machine, calibrated by timing the loop once (a few
    /// milliseconds).
    pub fn calibrated(inner: P, nanoseconds: f64) -> Self {
        let spins = (nanoseconds.max(0.0) * spins_per_nanosecond()).round() as u64;
        WithIntegrandCost { inner, spins }
    }

    /// Iterations of busy work per integrand call.
    pub fn spins(&self) -> u64 {
        self.spins
    }
}

/// Busy work that the compiler cannot remove: `n` dependent steps.
#[inline(never)]
pub(crate) fn spin(n: u64) -> u64 {
    let mut x = black_box(0x9e37_79b9_7f4a_7c15u64);
    for _ in 0..n {
        x = black_box(x.rotate_left(7) ^ 0x5851_f42d);
    }
    x
}

/// Busy-loop iterations per nanosecond, from the best of three timings.
pub(crate) fn spins_per_nanosecond() -> f64 {
    let n = 1 << 20;
    (0..3)
        .map(|_| {
            let start = Instant::now();
            black_box(spin(n));
            n as f64 / (start.elapsed().as_nanos().max(1) as f64)
        })
        .fold(0.0, f64::max)
}

impl<P: Problem> Problem for WithIntegrandCost<P> {
    type Sample = P::Sample;

    fn draw<R: Rng + ?Sized>(&self, rng: &mut R) -> Candidate<P::Sample> {
        self.inner.draw(rng)
    }

    fn target(&self, sample: &P::Sample) -> f64 {
        self.inner.target(sample)
    }

    fn integrand(&self, sample: &P::Sample) -> f64 {
        black_box(spin(self.spins));
        self.inner.integrand(sample)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use ris::problems::book::Book;

    #[test]
    fn wraps_the_inner_problem() {
        let costly = WithIntegrandCost::calibrated(Book::new(), 50.0);
        assert!(costly.spins() > 0);
        let mut a = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
        let mut b = a.clone();
        assert_eq!(costly.draw(&mut a), Book::new().draw(&mut b));
        assert_eq!(costly.target(&1.5), Book::new().target(&1.5));
        assert_eq!(costly.integrand(&1.5), Book::new().integrand(&1.5));
        assert_eq!(WithIntegrandCost::calibrated(Book::new(), -1.0).spins(), 0);
    }
}
