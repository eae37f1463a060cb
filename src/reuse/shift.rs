//! Shift maps: how a sample moves between domains, with both Jacobians.

/// A shift map T from a neighbour's domain into this one, and its inverse,
/// each with the absolute value of its Jacobian determinant: the one place
/// where a reuse learns how samples move between domains.
///
/// # Algorithm
///
/// Generalised RIS (Lin et al. 2022, §4–5) resamples a neighbour's sample
/// y as `T(y)` here, with contribution weight `W · |∂T/∂y|`, and weighs it
/// with the neighbour's target carried here, `p̂_n(T⁻¹(x)) · |∂T⁻¹/∂x|`.
/// [`shift`](Self::shift) gives the first, [`inverse`](Self::inverse) the
/// second; `None` where the map has no image (the shifted sample does not
/// exist in the other domain), which makes the sample count as absent.
/// The two must be inverse maps, `|∂T⁻¹/∂x| = 1 / |∂T/∂y|` at `x = T(y)`;
/// the combination is unbiased only then. [`Identity`] is the shift of
/// domains that share their samples (light indices, or lights that do not
/// move).
///
/// # Performance
///
/// What the implementation costs: one call of `shift` per neighbour with
/// a sample, and for pairwise MIS one of `inverse` per neighbour when the
/// canonical input has a sample. No random numbers.
///
/// # Example
///
/// ```
/// use ris::reuse::{Finished, Shift};
///
/// /// The neighbour's interval [0, 1] stretched onto [0, 2].
/// struct Stretch;
///
/// impl Shift<f64> for Stretch {
///     fn shift(&self, y: &f64) -> Option<(f64, f64)> {
///         Some((2.0 * y, 2.0))
///     }
///     fn inverse(&self, x: &f64) -> Option<(f64, f64)> {
///         Some((x / 2.0, 0.5))
///     }
/// }
///
/// let moved = Finished::new(0.25, 0.5, 1.5, 8).shifted(&Stretch);
/// assert_eq!(moved.sample(), Some(&0.5));
/// // W doubles, and p̂ is halved: its density in the wider domain.
/// assert_eq!((moved.contribution_weight(), moved.target()), (1.0, 0.75));
/// ```
pub trait Shift<T> {
    /// `(T(y), |∂T/∂y|)`: the neighbour's sample moved here, or `None`.
    fn shift(&self, y: &T) -> Option<(T, f64)>;

    /// `(T⁻¹(x), |∂T⁻¹/∂x|)`: a sample of this domain moved into the
    /// neighbour's, or `None`.
    fn inverse(&self, x: &T) -> Option<(T, f64)>;
}

/// The identity shift, Jacobian 1: domains that share their samples.
///
/// ```
/// use ris::reuse::{Identity, Shift};
///
/// assert_eq!(Identity.shift(&3u32), Some((3, 1.0)));
/// assert_eq!(Identity.inverse(&3u32), Some((3, 1.0)));
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Identity;

impl<T: Clone> Shift<T> for Identity {
    #[inline]
    fn shift(&self, y: &T) -> Option<(T, f64)> {
        Some((y.clone(), 1.0))
    }

    #[inline]
    fn inverse(&self, x: &T) -> Option<(T, f64)> {
        Some((x.clone(), 1.0))
    }
}
