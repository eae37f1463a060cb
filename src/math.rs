//! The elementary functions of the sampling core, from the pure-Rust
//! `libm` in every build.
//!
//! `f64::ln`, `f64::exp` and their kin are `std`'s and call the platform's libm,
//! whose last-bit rounding differs between platforms; the roots of
//! `MultiReservoir` and the logarithms of the reuse weights go through
//! these instead, so that the values pinned by `tests/value_stability.rs`
//! are the same on every platform and in `no_std` builds.

/// The natural logarithm.
#[inline]
pub(crate) fn ln(x: f64) -> f64 {
    libm::log(x)
}

/// `e^x`.
#[inline]
pub(crate) fn exp(x: f64) -> f64 {
    libm::exp(x)
}

/// `ln(1 + x)`, accurate for small `x`.
#[inline]
pub(crate) fn ln_1p(x: f64) -> f64 {
    libm::log1p(x)
}

/// `e^x − 1`, accurate for small `x`.
#[inline]
pub(crate) fn exp_m1(x: f64) -> f64 {
    libm::expm1(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn agree_with_std_on_exact_cases() {
        assert_eq!(ln(1.0), 0.0);
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(ln_1p(0.0), 0.0);
        assert_eq!(exp_m1(0.0), 0.0);
        assert_eq!(ln_1p(1e-300), 1e-300);
        assert_eq!(ln(0.0), f64::NEG_INFINITY);
        assert!(ln(-1.0).is_nan());
        for x in [1e-300, 0.3, 2.0, 1e300] {
            assert!((ln(x) - x.ln()).abs() <= 1e-15 * x.ln().abs().max(1.0));
            assert!((exp(x.ln()) / x - 1.0).abs() < 1e-13);
            assert!((ln_1p(-x.min(0.5)) - (-x.min(0.5)).ln_1p()).abs() < 1e-15);
            assert!((exp_m1(-x) - (-x).exp_m1()).abs() < 1e-15);
        }
    }
}
