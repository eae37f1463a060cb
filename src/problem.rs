//! What an estimator asks of a problem: candidates with their density, a target and an integrand.

use rand::Rng;

use crate::value::Value;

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
/// The integrand's value is `V`: `f64` unless said otherwise, so that
/// `impl Problem for …` is a scalar problem, or any [`Value`], such as an
/// RGB colour or `[f64; N]` (`impl Problem<[f64; 3]> for …`). The target
/// stays one `f64` (the luminance of an RGB integrand, say), and the
/// estimators average `f(y) · W` component by component.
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
///
/// An RGB integrand, three integrals from one candidate set:
///
/// ```
/// use rand::{Rng, RngExt};
/// use ris::{Candidate, Estimator, Problem, Ris};
///
/// /// ∫₀¹ (x, 2x, 3x) dx = (1/2, 1, 3/2), with target g(x) = x.
/// struct Ramp;
///
/// impl Problem<[f64; 3]> for Ramp {
///     type Sample = f64;
///     fn draw<R: Rng + ?Sized>(&self, rng: &mut R) -> Candidate<f64> {
///         Candidate { sample: rng.random::<f64>(), pdf: 1.0 }
///     }
///     fn target(&self, x: &f64) -> f64 {
///         *x
///     }
///     fn integrand(&self, x: &f64) -> [f64; 3] {
///         [*x, 2.0 * x, 3.0 * x]
///     }
/// }
///
/// let summary = Ris::new(8, 2)?.run(&Ramp, 10_000, 1)?;
/// // f₁ = 2 f₀ at every sample, and doubling is exact: so are the means.
/// assert_eq!(summary.mean[1], 2.0 * summary.mean[0]);
/// assert!(summary.deviation([0.5, 1.0, 1.5]).unwrap() < 5.0);
/// # Ok::<(), ris::ParamError>(())
/// ```
pub trait Problem<V: Value = f64> {
    /// A candidate's type.
    type Sample: Clone;

    /// Draws a candidate from the source, with its density `p(x) > 0`.
    fn draw<R: Rng + ?Sized>(&self, rng: &mut R) -> Candidate<Self::Sample>;

    /// The target `g(x) ≥ 0`, an unnormalised density close to `|f|`. RIS is
    /// unbiased where `g > 0` wherever `f ≠ 0`.
    fn target(&self, sample: &Self::Sample) -> f64;

    /// The integrand `f(x)`.
    fn integrand(&self, sample: &Self::Sample) -> V;
}
