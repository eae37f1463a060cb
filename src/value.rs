//! What an integrand returns: a number, or a vector of them (RGB, `[f64; N]`).

/// An integrand's value: `f64`, `[f64; N]`, or a type of the caller's own
/// (an RGB colour), which the estimators scale by contribution weights, add
/// and average component by component.
///
/// A value is a fixed number of `f64` components. The estimators never mix
/// components: every arithmetic step of an estimate, and of its
/// [`Summary`](crate::Summary), is the scalar step applied to each
/// component in turn, so an `f64` value gives the same result bit for bit
/// as the scalar code did, and a vector's component `c` is exactly what a
/// scalar problem whose integrand is component `c` would give from the same
/// random numbers (`tests/estimator.rs`).
///
/// # Algorithm
///
/// None: [`component`](Self::component) reads a component and
/// [`from_components`](Self::from_components) builds a value from its
/// components; the crate derives `a + b`, `a · s`, `a / s` and the running
/// moments from the two, component by component.
///
/// # Performance
///
/// An estimate with an `N`-component value costs `N` multiply-adds per
/// selected sample where a scalar one costs one, and the batch summary `N`
/// running moments; the candidates' weights (`g / p`, one `f64` each) cost
/// the same whatever the value. No random numbers.
///
/// # Example
///
/// A colour type of the caller's own, and the light of a sky over a
/// surface, `∫ (cos θ, cos θ, 2 cos θ) dω` over the hemisphere,
/// `(π, π, 2π)`, with a uniform source over `cos θ` and target `g = cos θ`:
///
/// ```
/// use std::f64::consts::PI;
/// use rand::{Rng, RngExt};
/// use ris::{Candidate, Estimator, Problem, Ris, Value};
///
/// /// A linear RGB colour.
/// #[derive(Debug, Clone, Copy, PartialEq)]
/// struct Rgb {
///     r: f64,
///     g: f64,
///     b: f64,
/// }
///
/// impl Value for Rgb {
///     const COMPONENTS: usize = 3;
///     fn component(&self, i: usize) -> f64 {
///         [self.r, self.g, self.b][i]
///     }
///     fn from_components(mut f: impl FnMut(usize) -> f64) -> Rgb {
///         Rgb { r: f(0), g: f(1), b: f(2) }
///     }
/// }
///
/// /// A bluish sky: directions by cos θ, uniform in solid angle.
/// struct Sky;
///
/// impl Problem<Rgb> for Sky {
///     type Sample = f64;
///     fn draw<R: Rng + ?Sized>(&self, rng: &mut R) -> Candidate<f64> {
///         Candidate { sample: rng.random::<f64>(), pdf: 1.0 / (2.0 * PI) }
///     }
///     fn target(&self, cos: &f64) -> f64 {
///         *cos
///     }
///     fn integrand(&self, cos: &f64) -> Rgb {
///         Rgb { r: *cos, g: *cos, b: 2.0 * cos }
///     }
/// }
///
/// let s = Ris::new(4, 1)?.run(&Sky, 1000, 1)?;
/// // g ∝ f: each estimate is Σw/M times (1, 1, 2), so the red and green
/// // means are the same number and the blue twice it.
/// assert_eq!((s.mean.g, s.mean.b), (s.mean.r, 2.0 * s.mean.r));
/// assert!(s.deviation(Rgb { r: PI, g: PI, b: 2.0 * PI }).unwrap() < 5.0);
/// # Ok::<(), ris::ParamError>(())
/// ```
///
/// # Panics
///
/// [`component`](Self::component) may panic for `i ≥ COMPONENTS`; the
/// crate never asks for one.
pub trait Value: Copy + Send {
    /// N, the number of components: 1 for `f64`, N for `[f64; N]`.
    const COMPONENTS: usize;

    /// Component `i`, for `i` in `0..COMPONENTS`.
    fn component(&self, i: usize) -> f64;

    /// The value whose component `i` is `f(i)`, calling `f` once for each
    /// `i` in `0..COMPONENTS`, in order.
    fn from_components(f: impl FnMut(usize) -> f64) -> Self;
}

impl Value for f64 {
    const COMPONENTS: usize = 1;

    #[inline(always)]
    fn component(&self, _: usize) -> f64 {
        *self
    }

    #[inline(always)]
    fn from_components(mut f: impl FnMut(usize) -> f64) -> f64 {
        f(0)
    }
}

impl<const N: usize> Value for [f64; N] {
    const COMPONENTS: usize = N;

    #[inline(always)]
    fn component(&self, i: usize) -> f64 {
        self[i]
    }

    #[inline(always)]
    fn from_components(f: impl FnMut(usize) -> f64) -> [f64; N] {
        core::array::from_fn(f)
    }
}

/// The value whose every component is 0.
#[inline(always)]
pub(crate) fn zero<V: Value>() -> V {
    V::from_components(|_| 0.0)
}

/// `f` applied to each component of `v`.
#[inline(always)]
pub(crate) fn map<V: Value>(v: V, mut f: impl FnMut(f64) -> f64) -> V {
    V::from_components(|i| f(v.component(i)))
}

/// `f` applied to each pair of components of `a` and `b`.
#[inline(always)]
pub(crate) fn zip<V: Value>(a: V, b: V, mut f: impl FnMut(f64, f64) -> f64) -> V {
    V::from_components(|i| f(a.component(i), b.component(i)))
}

/// Whether every component of `v` is 0 (`−0.0` included; NaN is not 0).
#[inline(always)]
pub(crate) fn is_zero<V: Value>(v: &V) -> bool {
    (0..V::COMPONENTS).all(|i| v.component(i) == 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arrays_and_scalars_map_component_by_component() {
        let a = [1.0, -2.0, 0.5];
        assert_eq!(map(a, |x| 2.0 * x), [2.0, -4.0, 1.0]);
        assert_eq!(zip(a, [1.0; 3], |x, y| x + y), [2.0, -1.0, 1.5]);
        assert_eq!(zero::<[f64; 3]>(), [0.0; 3]);
        assert_eq!(map(3.0f64, |x| x / 2.0), 1.5);
        assert_eq!(zip(3.0f64, 0.5, |x, y| x * y), 1.5);
        assert!(is_zero(&[0.0, -0.0]) && !is_zero(&[0.0, 1e-300]));
        assert!(!is_zero(&f64::NAN) && is_zero(&0.0f64));
        assert_eq!(<[f64; 0]>::COMPONENTS, 0);
    }
}
