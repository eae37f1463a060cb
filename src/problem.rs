//! What an estimator asks of a problem: candidates with their density, a target and an integrand.

use rand::Rng;

/// A candidate drawn from a source: the sample with its density `p(x)`.
///
/// Like pbrt's samplers, every draw carries the probability density with
/// which it was drawn, in the same measure as the integral.
///
/// # Example
///
/// ```
/// use rand::SeedableRng;
/// use ris::{problems::book::Book, Candidate, Problem};
///
/// let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
/// let Candidate { sample: x, pdf } = Book::new().draw(&mut rng);
/// assert_eq!(pdf, x / 2.0);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Candidate<T> {
    /// The candidate x.
    pub sample: T,
    /// Its source density p(x), which must be positive.
    pub pdf: f64,
}

/// What an estimator needs from a scene or integrand: a source to draw
/// candidates from, a cheap target `g`, and the integrand `f`.
///
/// The estimator evaluates [`target`](Self::target) once per candidate, and
/// [`integrand`](Self::integrand) only on the K selected samples, so the
/// integrand's expensive parts (visibility, in a renderer) are never paid
/// per candidate.
///
/// # Example
///
/// ```
/// use rand::{Rng, RngExt};
/// use ris::{Candidate, Problem};
///
/// /// ∫₀¹ 3x² dx = 1, with a uniform source and target g(x) = x.
/// struct Cubic;
///
/// impl Problem for Cubic {
///     type Sample = f64;
///     fn draw<R: Rng + ?Sized>(&self, rng: &mut R) -> Candidate<f64> {
///         Candidate { sample: rng.random::<f64>(), pdf: 1.0 }
///     }
///     fn target(&self, x: &f64) -> f64 {
///         *x
///     }
///     fn integrand(&self, x: &f64) -> f64 {
///         3.0 * x * x
///     }
/// }
/// # let _ = Cubic;
/// ```
pub trait Problem {
    /// A candidate's type.
    type Sample: Clone;

    /// Draws a candidate from the source, with its density `p(x) > 0`.
    fn draw<R: Rng + ?Sized>(&self, rng: &mut R) -> Candidate<Self::Sample>;

    /// The target `g(x) ≥ 0`, an unnormalised density close to `|f|`. RIS is
    /// unbiased where `g > 0` wherever `f ≠ 0`.
    fn target(&self, sample: &Self::Sample) -> f64;

    /// The integrand `f(x)`.
    fn integrand(&self, sample: &Self::Sample) -> f64;
}
