//! The seed book's test integral, `∫₀² x² sin x dx`.

use rand::Rng;

use crate::mis::Sources;
use crate::problem::{Candidate, Problem};
use crate::stratified::PrimarySample;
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
    /// A poor source crowded near 0, where the integrand vanishes, but
    /// covering the domain: `p = 9.525` on (0, 0.1] and `0.025` on
    /// (0.1, 2].
    Narrow,
    /// `p = 1` on (0, 1] only: it does not cover the domain, so on its own,
    /// or with constant MIS weights, it biases the estimate.
    Left,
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

impl Source {
    /// The candidate of primary uniform `u`, by inverting the source's CDF.
    #[inline]
    pub fn candidate(self, u: f64) -> Candidate<f64> {
        let x = match self {
            Source::Linear => 2.0 * u.sqrt(),
            Source::Uniform => 2.0 * u,
            Source::Narrow if u <= NARROW_MASS => u / NARROW_DENSITY,
            Source::Narrow => (0.1 + (u - NARROW_MASS) / NARROW_TAIL).min(2.0),
            Source::Left => u,
        };
        Candidate {
            sample: x,
            pdf: self.pdf(x),
        }
    }

    /// The source's density at `x` (0 outside (0, 2]).
    #[inline]
    pub fn pdf(self, x: f64) -> f64 {
        if !(x > 0.0 && x <= 2.0) {
            return 0.0;
        }
        match self {
            Source::Linear => x / 2.0,
            Source::Uniform => 0.5,
            Source::Narrow if x <= 0.1 => NARROW_DENSITY,
            Source::Narrow => NARROW_TAIL,
            Source::Left if x <= 1.0 => 1.0,
            Source::Left => 0.0,
        }
    }

    /// The source's name on the command line: `linear`, `uniform`,
    /// `narrow` or `left`.
    pub fn name(self) -> &'static str {
        match self {
            Source::Linear => "linear",
            Source::Uniform => "uniform",
            Source::Narrow => "narrow",
            Source::Left => "left",
        }
    }

    /// The source of a name given by [`name`](Self::name).
    pub fn from_name(name: &str) -> Option<Source> {
        [
            Source::Linear,
            Source::Uniform,
            Source::Narrow,
            Source::Left,
        ]
        .into_iter()
        .find(|s| s.name() == name)
    }
}

/// The narrow source's density on (0, 0.1], its mass there, and its
/// density on (0.1, 2]: 9.525 · 0.1 + 0.025 · 1.9 = 1.
const NARROW_DENSITY: f64 = 9.525;
const NARROW_MASS: f64 = 0.9525;
const NARROW_TAIL: f64 = 0.025;

/// The book's integral with candidates from several sources, for
/// multiple-importance-sampling RIS ([`MisRis`](crate::MisRis)).
///
/// # Example
///
/// ```
/// use ris::problems::book::{MultiSource, Source};
/// use ris::mis::Sources;
///
/// let book = MultiSource::new(vec![Source::Uniform, Source::Narrow]);
/// assert_eq!(book.pdf(1, &0.05), 9.525);
/// ```
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct MultiSource {
    sources: Vec<Source>,
}

impl MultiSource {
    /// The problem with these sources, in this order.
    pub fn new(sources: Vec<Source>) -> MultiSource {
        MultiSource { sources }
    }
}

impl Sources for MultiSource {
    type Sample = f64;

    fn sources(&self) -> usize {
        self.sources.len()
    }

    fn draw_from<R: Rng + ?Sized>(&self, source: usize, rng: &mut R) -> f64 {
        self.sources[source].candidate(open_closed(rng)).sample
    }

    fn pdf(&self, source: usize, x: &f64) -> f64 {
        self.sources[source].pdf(*x)
    }

    fn target(&self, x: &f64) -> f64 {
        Book::new().target(x)
    }

    fn integrand(&self, x: &f64) -> f64 {
        Book::new().integrand(x)
    }
}

impl PrimarySample for Book {
    /// `u = 0` gives x = 0, where p(x) = x/2 is 0: that candidate counts as
    /// an invalid weight. Jittered strata reach it with probability 0.
    #[inline]
    fn draw_at<R: Rng + ?Sized>(&self, u: f64, _: &mut R) -> Candidate<f64> {
        self.source.candidate(u)
    }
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

    #[inline]
    fn draw<R: Rng + ?Sized>(&self, rng: &mut R) -> Candidate<f64> {
        // u ∈ (0, 1] keeps x > 0, where both densities are positive.
        self.source.candidate(open_closed(rng))
    }

    #[inline]
    fn target(&self, x: &f64) -> f64 {
        x * x.sin()
    }

    #[inline]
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
    fn every_source_is_a_density_with_its_sampler() {
        use rand::RngExt;
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(9);
        for source in [
            Source::Linear,
            Source::Uniform,
            Source::Narrow,
            Source::Left,
        ] {
            // ∫ p = 1 (midpoint rule), and the sampler inverts the CDF.
            let n = 200_000;
            let mass: f64 = (0..n)
                .map(|i| source.pdf((i as f64 + 0.5) * 2.0 / n as f64) * 2.0 / n as f64)
                .sum();
            assert!((mass - 1.0).abs() < 1e-4, "{source:?}: {mass}");
            for _ in 0..1000 {
                let c = source.candidate(1.0 - rng.random::<f64>());
                assert!(
                    c.sample > 0.0 && c.sample <= 2.0 && c.pdf > 0.0,
                    "{source:?}: {c:?}"
                );
                assert_eq!(c.pdf, source.pdf(c.sample));
            }
            assert_eq!(Source::from_name(source.name()), Some(source));
        }
        assert_eq!(Source::from_name("nope"), None);
        assert_eq!(Source::Left.pdf(1.5), 0.0);
    }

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
