//! The uniform variates the samplers draw.

use rand::Rng;

/// 2⁻⁵³, the spacing of the 53-bit uniforms.
const UNIT: f64 = 1.0 / (1u64 << 53) as f64;

/// A uniform in (0, 1] with 53 random bits: `k · 2⁻⁵³` for `k` in `1..=2⁵³`.
///
/// It is never 0, so `S / u` is always finite for finite `S` (below the
/// overflow range), and `P(u ≤ x) = ⌊x·2⁵³⌋ / 2⁵³` for `x` in [0, 1]: exact
/// for every acceptance probability that is a multiple of 2⁻⁵³.
#[inline]
pub(crate) fn open_closed<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    ((rng.next_u64() >> 11) + 1) as f64 * UNIT
}

/// A uniform in [0, 1) with 53 random bits: `k · 2⁻⁵³` for `k` in `0..2⁵³`.
#[inline]
pub(crate) fn closed_open<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    (rng.next_u64() >> 11) as f64 * UNIT
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::convert::Infallible;
    use rand::TryRng;

    /// Returns one fixed word forever.
    struct Constant(u64);

    impl TryRng for Constant {
        type Error = Infallible;
        fn try_next_u32(&mut self) -> Result<u32, Infallible> {
            Ok(self.0 as u32)
        }
        fn try_next_u64(&mut self) -> Result<u64, Infallible> {
            Ok(self.0)
        }
        fn try_fill_bytes(&mut self, dst: &mut [u8]) -> Result<(), Infallible> {
            dst.fill(self.0 as u8);
            Ok(())
        }
    }

    #[test]
    fn open_closed_spans_its_ends() {
        assert_eq!(open_closed(&mut Constant(0)), UNIT);
        assert_eq!(open_closed(&mut Constant(u64::MAX)), 1.0);
        assert_eq!(open_closed(&mut Constant(1 << 11)), 2.0 * UNIT);
    }

    #[test]
    fn closed_open_spans_its_ends() {
        assert_eq!(closed_open(&mut Constant(0)), 0.0);
        assert_eq!(closed_open(&mut Constant(u64::MAX)), 1.0 - UNIT);
    }
}
