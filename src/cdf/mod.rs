//! The classic resamplers that [`Reservoir`](crate::Reservoir) is measured
//! against: the book's CDF scan, a stored CDF with binary search, and
//! Walker's alias table.
//!
//! All three read every weight before they can sample, and the tables keep
//! O(M) memory; the reservoir does neither. They never return the index of a
//! zero weight.

mod alias;
mod table;

pub use alias::AliasTable;
pub use table::Cdf;

use crate::error::is_valid_weight;

/// The book's CDF resampling: the first index whose running sum exceeds
/// `u · Σw`, or `None` when no weight is positive.
///
/// `u` is a uniform in [0, 1). Invalid weights (NaN, negative, infinite)
/// count as 0, as in [`Reservoir::push`](crate::Reservoir::push).
///
/// # Algorithm
///
/// Inverse-CDF sampling of the discrete law `w_i / Σw` (Talbot et al.
/// 2005, Alg. 1): one pass sums the weights, a second scans for the first
/// `i` with `w₀ + … + w_i > u · Σw`. A zero weight leaves the running sum
/// unchanged, so its index is never the first to exceed anything.
///
/// The book's code falls back to index 0 when rounding leaves no running
/// sum above `u · Σw` (u close to 1), which selects index 0 too often, and
/// selects it even when its weight is 0. This function returns the *last
/// index with a positive weight* instead: the one the exact arithmetic
/// would have selected.
///
/// # Performance
///
/// Two passes over the weights (the second stops at the selected index,
/// half-way on average), no allocation, no random numbers: the caller
/// supplies `u`.
///
/// # Example
///
/// ```
/// let weights = [1.0, 0.0, 3.0];
/// assert_eq!(ris::cdf::scan(&weights, 0.0), Some(0));
/// assert_eq!(ris::cdf::scan(&weights, 0.3), Some(2));
/// assert_eq!(ris::cdf::scan(&[0.0, 0.0], 0.5), None);
/// ```
///
/// # Errors
///
/// None: invalid weights count as 0, and `None` means nothing to select.
///
/// # Panics
///
/// Never. A `u` outside [0, 1) is not an error: `u ≥ 1` selects the last
/// positive index, and `u ≤ 0` or NaN the first.
pub fn scan(weights: &[f64], u: f64) -> Option<usize> {
    let total: f64 = weights.iter().map(|&w| valid_or_zero(w)).sum();
    scan_below(weights, total, u)
}

/// The scan of [`scan`] given `Σw` already summed in slice order.
pub(crate) fn scan_below(weights: &[f64], total: f64, u: f64) -> Option<usize> {
    if !(total > 0.0) {
        return None;
    }
    let target = scaled_target(u, total);
    let mut running = 0.0;
    for (i, &w) in weights.iter().enumerate() {
        running += valid_or_zero(w);
        if running > target {
            return Some(i);
        }
    }
    last_positive(weights)
}

/// `u · total`, with `u ≤ 0` and NaN read as 0, so that the first index to
/// exceed it always has a positive weight.
#[inline]
pub(crate) fn scaled_target(u: f64, total: f64) -> f64 {
    if u > 0.0 { u * total } else { 0.0 }
}

/// Index of the last valid positive weight.
pub(crate) fn last_positive(weights: &[f64]) -> Option<usize> {
    weights.iter().rposition(|&w| valid_or_zero(w) > 0.0)
}

/// `w` if it is a valid weight, else 0.
#[inline]
pub(crate) fn valid_or_zero(w: f64) -> f64 {
    if is_valid_weight(w) { w } else { 0.0 }
}

/// A power of two `s` such that `Σ s·w_i` cannot overflow, and the sum of
/// the weights scaled by it.
///
/// `s` is 1 unless the plain sum overflows. Then `s = 2⁻ᵏ` with `2ᵏ ≥ n`
/// makes every partial sum at most `n · f64::MAX / 2ᵏ ≤ f64::MAX`; scaling
/// by a power of two is exact down to the subnormal range, where the
/// weights it rounds are below 2⁻¹⁰⁷⁴ of the largest.
pub(crate) fn safe_scale(weights: &[f64]) -> (f64, f64) {
    let total: f64 = weights.iter().sum();
    if total.is_finite() {
        return (1.0, total);
    }
    let k = usize::BITS - (weights.len().max(2) - 1).leading_zeros();
    let scale = 0.5f64.powi(k as i32);
    (scale, weights.iter().map(|&w| w * scale).sum())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scan_selects_by_running_sum() {
        let w = [1.0, 2.0, 0.0, 1.0];
        assert_eq!(scan(&w, 0.0), Some(0));
        assert_eq!(scan(&w, 0.2499), Some(0));
        assert_eq!(scan(&w, 0.25), Some(1));
        assert_eq!(scan(&w, 0.7499), Some(1));
        assert_eq!(scan(&w, 0.75), Some(3));
    }

    #[test]
    fn scan_all_zero_and_empty() {
        assert_eq!(scan(&[], 0.3), None);
        assert_eq!(scan(&[0.0; 8], 0.3), None);
        assert_eq!(scan(&[-0.0, 0.0], 0.0), None);
        assert_eq!(scan(&[f64::NAN, -1.0, f64::INFINITY], 0.5), None);
    }

    #[test]
    fn scan_near_one_never_falls_back_to_zero() {
        // u → 1: u·Σw rounds to Σw, no running sum exceeds it, and the book's
        // fallback would pick index 0, whose weight is 0.
        let w = [0.0, 0.1, 0.2, 0.0];
        let u = 1.0 - f64::EPSILON / 2.0;
        assert_eq!(scan(&w, u), Some(2));
        assert_eq!(scan(&w, 1.0), Some(2));
        assert_eq!(scan(&w, f64::NAN), Some(1));
        assert_eq!(scan(&w, -1.0), Some(1));
        assert_eq!(scan(&w, f64::NEG_INFINITY), Some(1));
    }

    #[test]
    fn scan_skips_invalid_weights() {
        let w = [f64::NAN, 1.0, -5.0, f64::INFINITY, 1.0];
        assert_eq!(scan(&w, 0.0), Some(1));
        assert_eq!(scan(&w, 0.6), Some(4));
    }

    #[test]
    fn safe_scale_only_when_needed() {
        assert_eq!(safe_scale(&[1.0, 2.0]), (1.0, 3.0));
        let (s, total) = safe_scale(&[f64::MAX; 4]);
        assert_eq!(s, 0.25);
        assert_eq!(total, f64::MAX);
        let (s, total) = safe_scale(&[f64::MAX; 3]);
        assert_eq!(s, 0.25);
        assert!(total.is_finite());
    }
}
