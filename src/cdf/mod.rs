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
use crate::float::ldexp;
use crate::weight::Weight;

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

/// The scan of [`scan`] given `Σw` already summed in slice order (invalid
/// weights as 0).
pub(crate) fn scan_below(weights: &[f64], total: f64, u: f64) -> Option<usize> {
    if !(total > 0.0) {
        return None;
    }
    if (TINY..=f64::MAX).contains(&total) {
        return first_above(weights, 1.0, scaled_target(u, total));
    }
    // Σw overflowed, or is so small that u·Σw would round to the subnormal
    // grid: redo both passes scaled by an exact power of two.
    let scale = safe_scale(weights, total);
    let total: f64 = weights.iter().map(|&w| valid_or_zero(w) * scale).sum();
    first_above(weights, scale, scaled_target(u, total))
}

/// The first index whose running sum of `scale`-scaled weights exceeds
/// `target`, or the last positive index.
#[inline]
fn first_above(weights: &[f64], scale: f64, target: f64) -> Option<usize> {
    let mut running = 0.0;
    for (i, &w) in weights.iter().enumerate() {
        running += valid_or_zero(w) * scale;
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
pub(crate) fn last_positive<W: Weight>(weights: &[W]) -> Option<usize> {
    weights
        .iter()
        .rposition(|&w| valid_or_zero(w.to_f64()) > 0.0)
}

/// `w` if it is a valid weight, else 0.
#[inline]
pub(crate) fn valid_or_zero(w: f64) -> f64 {
    if is_valid_weight(w) { w } else { 0.0 }
}

/// Totals below this are scaled up: `u · Σw` then keeps all 53 bits of `u`.
const TINY: f64 = f64::from_bits((1023 - 960) << 52);

/// A power of two `s` such that `Σ s·w_i` neither overflows nor loses the
/// precision of `u · Σw` to the subnormal range, given the plain sum
/// `total` of the valid weights.
///
/// - `total` finite and at least 2⁻⁹⁶⁰: `s = 1`.
/// - `total` infinite: `s = 2⁻ᵏ` with `2ᵏ ≥ n`, so every partial sum is at
///   most `n · f64::MAX / 2ᵏ ≤ f64::MAX`. Weights below 2⁻¹⁰⁷⁴⁺ᵏ round
///   away; against a sum above `f64::MAX` their probability is 0 in `f64`.
/// - `total` below 2⁻⁹⁶⁰: `s = 2¹⁰⁰⁰`, exact, and the scaled sum is below
///   2⁴⁰.
pub(crate) fn safe_scale(weights: &[f64], total: f64) -> f64 {
    if total.is_infinite() {
        let k = usize::BITS - (weights.len().max(2) - 1).leading_zeros();
        ldexp(1.0, -(k as i32))
    } else if total < TINY {
        ldexp(1.0, 1000)
    } else {
        1.0
    }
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
        assert_eq!(safe_scale(&[1.0, 2.0], 3.0), 1.0);
        assert_eq!(safe_scale(&[f64::MAX; 4], f64::INFINITY), 0.25);
        assert_eq!(safe_scale(&[f64::MAX; 3], f64::INFINITY), 0.25);
        assert_eq!(safe_scale(&[5e-324; 8], 4e-323), ldexp(1.0, 1000));
    }

    #[test]
    fn scan_is_exact_for_subnormal_and_huge_weights() {
        // Eight weights of 5e-324: u·Σw unscaled would round to whole units
        // of 5e-324 and give index 0 probability 1/16 instead of 1/8.
        let w = [5e-324; 8];
        assert_eq!(scan(&w, 0.0624), Some(0));
        assert_eq!(scan(&w, 0.1249), Some(0));
        assert_eq!(scan(&w, 0.1251), Some(1));
        assert_eq!(scan(&[5e-324, 0.0], 0.9), Some(0));
        let w = [f64::MAX, f64::MAX, f64::MAX / 2.0];
        assert_eq!(scan(&w, 0.39), Some(0));
        assert_eq!(scan(&w, 0.41), Some(1));
        assert_eq!(scan(&w, 0.81), Some(2));
    }
}
