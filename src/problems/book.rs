//! The seed book's test integral, `∫₀² x² sin x dx`.

use rand::Rng;

use crate::estimator::{Candidate, Problem};
use crate::uniform::open_closed;

/// Which source a [`Book`] problem draws its candidates from.
///
/// # Example
///
/// ```
/// use rand::SeedableRng;
/// use ris::problems::book::{Book, Source};
/// use ris::Problem;
///
/// let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
/// assert_eq!(Book::with_source(Source::Uniform).draw(&mut rng).pdf, 0.5);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Source {
    /// `p(x) = x/2` on (0, 2], drawn as `x = 2√u`.
    #[default]
    Linear,
    /// `p(x) = 1/2` on (0, 2], drawn as `x = 2u`.
    Uniform,
}

/// `I = ∫₀² x² sin x dx = −2 cos 2 + 4 sin 2 − 2 ≈ 2.4694834`, with target
/// `g(x) = x sin x` and a choice of source.
///
/// The book's chapter 2 estimates it by uniform sampling, by importance
/// sampling with `p(x) = x/2`, and by RIS with that `p` and target `g`. The
/// target is close to the integrand (`f/g = x`), and positive on (0, 2],
/// so RIS is unbiased.
///
/// # Example
///
/// ```
/// use ris::problems::book::{Book, Source};
/// use ris::{Estimator, ImportanceSampling};
///
/// let uniform = ImportanceSampling.run(&Book::with_source(Source::Uniform), 100_000, 1)?;
/// let linear = ImportanceSampling.run(&Book::new(), 100_000, 1)?;
/// // p(x) = x/2 follows the integrand more closely than a uniform source.
/// assert!(linear.variance < uniform.variance);
/// # Ok::<(), ris::ParamError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct Book {
    source: Source,
}

impl Book {
    /// `−2 cos 2 + 4 sin 2 − 2`, the exact value of the integral.
    pub const EXACT: f64 = 2.469_483_380_397_012;

    /// The problem with the book's RIS source, `p(x) = x/2`.
    pub const fn new() -> Book {
        Book {
            source: Source::Linear,
        }
    }

    /// The problem with the given source.
    pub const fn with_source(source: Source) -> Book {
        Book { source }
    }
}

impl Problem for Book {
    type Sample = f64;

    fn draw<R: Rng + ?Sized>(&self, rng: &mut R) -> Candidate<f64> {
        // u ∈ (0, 1] keeps x > 0, where both densities are positive.
        let u = open_closed(rng);
        match self.source {
            Source::Linear => {
                let x = 2.0 * u.sqrt();
                Candidate {
                    sample: x,
                    pdf: x / 2.0,
                }
            }
            Source::Uniform => Candidate {
                sample: 2.0 * u,
                pdf: 0.5,
            },
        }
    }

    fn target(&self, x: &f64) -> f64 {
        x * x.sin()
    }

    fn integrand(&self, x: &f64) -> f64 {
        x * x * x.sin()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    #[test]
    fn exact_value_matches_its_formula() {
        let formula = -2.0 * 2f64.cos() + 4.0 * 2f64.sin() - 2.0;
        assert!((Book::EXACT - formula).abs() < 1e-15);
    }

    #[test]
    fn draws_stay_in_the_domain_with_their_densities() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        for source in [Source::Linear, Source::Uniform] {
            let book = Book::with_source(source);
            for _ in 0..10_000 {
                let Candidate { sample: x, pdf } = book.draw(&mut rng);
                assert!(x > 0.0 && x <= 2.0);
                let expected = if source == Source::Linear {
                    x / 2.0
                } else {
                    0.5
                };
                assert_eq!(pdf, expected);
                assert!(book.target(&x) > 0.0);
                let f = book.integrand(&x);
                assert!((f - x * book.target(&x)).abs() <= 1e-15 * f);
            }
        }
        assert_eq!(Book::default(), Book::new());
    }
}
