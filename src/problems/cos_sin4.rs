//! The book's figure problem: a uniform source and the target
//! `g(θ) = cos θ + sin⁴ θ` on [0, 2].

use rand::Rng;

use crate::problem::{Candidate, Problem};
use crate::uniform::closed_open;

/// The target `g(θ) = cos θ + sin⁴ θ` with a uniform source `p = 1/2` on
/// θ ∈ [0, 2], where `g > 0`; the integrand is `g` itself.
///
/// The book (after Talbot et al. 2005) uses it to show how the law of the
/// resampled `Y` moves from `p` (at M = 1) towards `g / ∫g` (as M → ∞).
///
/// # Example
///
/// ```
/// use ris::problems::cos_sin4::CosSin4;
///
/// // The target density integrates to 1 over [0, 2].
/// assert!((CosSin4::target_mass(0.0, 2.0) - 1.0).abs() < 1e-15);
/// assert!(CosSin4::target_density(1.3) > CosSin4::target_density(2.0));
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct CosSin4;

impl CosSin4 {
    /// The domain's upper end; the domain is [0, 2].
    pub const END: f64 = 2.0;

    /// `∫₀² (cos θ + sin⁴ θ) dθ = sin 2 + 3/4 − (sin 4)/4 + (sin 8)/32`.
    pub fn normalisation() -> f64 {
        antiderivative(Self::END) - antiderivative(0.0)
    }

    /// The normalised target density `g(θ) / ∫g` on [0, 2].
    pub fn target_density(theta: f64) -> f64 {
        target(theta) / Self::normalisation()
    }

    /// `∫ₐᵇ g / ∫g`: the target law's mass on [a, b].
    pub fn target_mass(a: f64, b: f64) -> f64 {
        (antiderivative(b) - antiderivative(a)) / Self::normalisation()
    }

    /// The source density, `1/2` on [0, 2].
    pub fn source_density(_theta: f64) -> f64 {
        1.0 / Self::END
    }
}

fn target(theta: f64) -> f64 {
    theta.cos() + theta.sin().powi(4)
}

/// `∫ (cos θ + sin⁴ θ) dθ = sin θ + 3θ/8 − sin(2θ)/4 + sin(4θ)/32`.
fn antiderivative(theta: f64) -> f64 {
    theta.sin() + 3.0 * theta / 8.0 - (2.0 * theta).sin() / 4.0 + (4.0 * theta).sin() / 32.0
}

impl Problem for CosSin4 {
    type Sample = f64;

    fn draw<R: Rng + ?Sized>(&self, rng: &mut R) -> Candidate<f64> {
        Candidate {
            sample: Self::END * closed_open(rng),
            pdf: 1.0 / Self::END,
        }
    }

    fn target(&self, theta: &f64) -> f64 {
        target(*theta)
    }

    fn integrand(&self, theta: &f64) -> f64 {
        target(*theta)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn target_is_positive_on_the_domain() {
        for i in 0..=2000 {
            let theta = i as f64 / 1000.0;
            assert!(target(theta) > 0.0, "{theta}");
        }
    }

    #[test]
    fn antiderivative_matches_quadrature() {
        let n = 20_000;
        let h = 2.0 / n as f64;
        let midpoint: f64 = (0..n).map(|i| target((i as f64 + 0.5) * h) * h).sum();
        assert!((midpoint - CosSin4::normalisation()).abs() < 1e-8);
        let half = CosSin4::target_mass(0.0, 1.0) + CosSin4::target_mass(1.0, 2.0);
        assert!((half - 1.0).abs() < 1e-15);
        assert_eq!(CosSin4::source_density(1.3), 0.5);
    }

    #[test]
    fn integrand_is_the_target() {
        let p = CosSin4;
        assert_eq!(p.integrand(&0.7), p.target(&0.7));
    }
}
