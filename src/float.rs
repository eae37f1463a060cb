//! Exact power-of-two arithmetic on `f64`, and an exact product compare.
//!
//! The samplers keep their sums scaled by a power of two so that they never
//! overflow, and decide acceptances by exact comparisons, so that no
//! rounding of `S / u` biases a selection.

/// 2⁻¹⁰⁰⁰ and 2¹⁰⁰⁰: between them a value is normal, and so is its
/// product or quotient with a number in [0.125, 8].
pub(crate) const SAFE_LOW: f64 = f64::from_bits(((1023 - 1000) as u64) << 52);
/// See [`SAFE_LOW`].
pub(crate) const SAFE_HIGH: f64 = f64::from_bits(((1023 + 1000) as u64) << 52);

/// 2^k for `k` in −1022..=1023, built from its bits.
#[inline]
fn power_of_two(k: i32) -> f64 {
    debug_assert!((-1022..=1023).contains(&k));
    f64::from_bits(((1023 + k) as u64) << 52)
}

/// `x · 2^k`, correctly rounded, for any `k` (musl's `scalbn`): the
/// intermediate products stay exact, and only the last one rounds.
pub(crate) fn ldexp(x: f64, k: i32) -> f64 {
    let (mut y, mut k) = (x, k);
    if k > 1023 {
        y *= power_of_two(1023);
        k -= 1023;
        if k > 1023 {
            y *= power_of_two(1023);
            k -= 1023;
            k = k.min(1023);
        }
    } else if k < -1022 {
        // 2^(−1022 + 53) keeps y normal, so this step is exact.
        y *= power_of_two(-1022 + 53);
        k += 1022 - 53;
        if k < -1022 {
            y *= power_of_two(-1022 + 53);
            k += 1022 - 53;
            k = k.max(-1022);
        }
    }
    y * power_of_two(k)
}

/// `(m, e)` with `x = m · 2^e` and `m` in [0.5, 1), for finite `x > 0`;
/// subnormals included. `(0, 0)` for 0.
pub(crate) fn frexp(x: f64) -> (f64, i32) {
    if x == 0.0 || !x.is_finite() {
        return (x, 0);
    }
    let (x, offset) = if x < f64::MIN_POSITIVE {
        // Make a subnormal normal; exact.
        (x * power_of_two(64), -64)
    } else {
        (x, 0)
    };
    let bits = x.to_bits();
    let exponent = ((bits >> 52) & 0x7ff) as i32 - 1022;
    let mantissa = f64::from_bits((bits & !(0x7ff << 52)) | (1022 << 52));
    (mantissa, exponent + offset)
}

/// `n · 2^e / (a · b)` for finite `n ≥ 0` and finite `a, b > 0`, whatever
/// their magnitudes: the mantissas divide in [0.25, 4) and the exponents
/// add, so only the last `ldexp` rounds (to 0 or `+inf` only when the true
/// quotient lies beyond `f64`'s range).
pub(crate) fn scaled_quotient(n: f64, e: i32, a: f64, b: f64) -> f64 {
    // The common case in plain arithmetic, the same bits: where a·b and
    // n/(a·b) are normal, each rounds as its mantissas' quotient does
    // (scaling by 2^k moves no rounding), and one product by 2^e rounds
    // correctly as the last ldexp does. The bounds 2^±1000 keep both far
    // from the subnormals and from overflow.
    let d = a * b;
    if (SAFE_LOW..=SAFE_HIGH).contains(&d) && (-1022..=1023).contains(&e) {
        let q = n / d;
        if (SAFE_LOW..=SAFE_HIGH).contains(&q) {
            return q * power_of_two(e);
        }
    }
    let (nm, ne) = frexp(n);
    let (am, ae) = frexp(a);
    let (bm, be) = frexp(b);
    ldexp(nm / (am * bm), ne + e - ae - be)
}

/// `(m, e)` with `a · b · c = m · 2^e` to one rounding and `m` in
/// [0.125, 1), for finite `a, b, c > 0`: a product that `f64` may not hold
/// (up to 2³⁰⁷²), kept apart from its exponent.
pub(crate) fn scaled_product(a: f64, b: f64, c: f64) -> (f64, i32) {
    let (am, ae) = frexp(a);
    let (bm, be) = frexp(b);
    let (cm, ce) = frexp(c);
    (am * bm * cm, ae + be + ce)
}

/// Whether `a · b > c` exactly, for finite `a, b, c ≥ 0`.
///
/// Exact whatever the magnitudes: the operands are split into mantissas in
/// [0.5, 1) and exponents, so the product of the mantissas never underflows
/// and Dekker's (1971) two-product gives it exactly as `p + e`.
#[inline]
pub(crate) fn product_exceeds(a: f64, b: f64, c: f64) -> bool {
    // Fast path: rounding to nearest is monotone, so a double c strictly
    // between a·b and fl(a·b) would be nearer to a·b than fl(a·b) is (in
    // the subnormal range and past f64::MAX too). So fl(a·b) ≠ c already
    // orders a·b and c; only a tie needs the exact product.
    let p = a * b;
    if p != c {
        return p > c;
    }
    tie_exceeds(a, b, c)
}

/// [`product_exceeds`] when `fl(a·b) = c`: the exact compare.
#[cold]
#[inline(never)]
fn tie_exceeds(a: f64, b: f64, c: f64) -> bool {
    if a == 0.0 || b == 0.0 {
        return false;
    }
    if c == 0.0 {
        return true;
    }
    let (ma, ea) = frexp(a);
    let (mb, eb) = frexp(b);
    let (mc, ec) = frexp(c);
    // a·b > c ⟺ ma·mb > mc·2^d, with ma·mb in [1/4, 1) and mc in [1/2, 1).
    // fl(a·b) = c puts a·b within half a unit of c: a relative 2⁻⁵³ for a
    // normal c, and at worst a·b in (c/2, 3c/2] for the smallest subnormal
    // c = 2⁻¹⁰⁷⁴ (a·b = c/2 rounds to 0, to even). So mc·2^d lies in
    // (ma·mb/2, 2·ma·mb], d in −2..=1, and then c/2 ≤ p ≤ 2c: p − c is
    // exact (Sterbenz), and so is the compare of p − c with −e.
    let d = ec - ea - eb;
    debug_assert!((-2..=1).contains(&d), "fl(a·b) = c bounds d: {d}");
    let c = ldexp(mc, d);
    let (p, e) = two_product(ma, mb);
    p - c > -e
}

/// `(p, e)` with `p = fl(a·b)` and `a·b = p + e` exactly, for `a, b` in
/// [0.5, 1) (Dekker 1971, Veltkamp's split; no underflow in this range).
fn two_product(a: f64, b: f64) -> (f64, f64) {
    const SPLIT: f64 = 134_217_729.0; // 2²⁷ + 1
    let split = |x: f64| {
        let t = SPLIT * x;
        let high = t - (t - x);
        (high, x - high)
    };
    let p = a * b;
    let (ah, al) = split(a);
    let (bh, bl) = split(b);
    let e = ((ah * bh - p) + ah * bl + al * bh) + al * bl;
    (p, e)
}

/// A finite positive `f64` for the bit-identity tests of the plain paths,
/// by `i mod 4`: one of the extremes (subnormals, `MIN_POSITIVE`, `MAX`)
/// or a value near 1, or any finite positive bit pattern.
#[cfg(test)]
pub(crate) fn any_positive<R: rand::Rng>(rng: &mut R, i: usize) -> f64 {
    use rand::RngExt;
    let special = [
        5e-324,
        1e-310,
        f64::MIN_POSITIVE,
        0.5,
        1.0,
        3.0,
        1e300,
        f64::MAX,
    ];
    match i % 4 {
        0 => special[rng.random_range(0..special.len())],
        1 => rng.random_range(1e-3..1e3),
        _ => f64::from_bits(rng.random_range(1..f64::MAX.to_bits())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ldexp_covers_the_whole_range() {
        assert_eq!(ldexp(1.0, 0), 1.0);
        assert_eq!(ldexp(1.0, -1074), 5e-324);
        assert_eq!(ldexp(1.0, -1075), 0.0);
        assert_eq!(ldexp(1.5, -1074), 1e-323, "ties round to even");
        assert_eq!(
            ldexp(f64::MAX, -2000).to_bits(),
            ldexp(ldexp(f64::MAX, -1000), -1000).to_bits()
        );
        assert_eq!(ldexp(0.5, 1024), 2f64.powi(1023));
        assert_eq!(ldexp(1.0, 1024), f64::INFINITY);
        assert_eq!(ldexp(5e-324, 2000), ldexp(1.0, 2000 - 1074));
        assert_eq!(ldexp(f64::MAX, -1024), 1.0 - f64::EPSILON / 2.0);
        assert_eq!(ldexp(3.0, -1075), 1e-323, "1.5 units round to 2");
    }

    /// `scaled_quotient` without its plain-arithmetic path.
    fn scaled_quotient_by_mantissas(n: f64, e: i32, a: f64, b: f64) -> f64 {
        let (nm, ne) = frexp(n);
        let (am, ae) = frexp(a);
        let (bm, be) = frexp(b);
        ldexp(nm / (am * bm), ne + e - ae - be)
    }

    #[test]
    fn scaled_quotient_is_bit_identical_to_its_mantissas_form() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(25);
        assert_eq!((SAFE_LOW, SAFE_HIGH), (2f64.powi(-1000), 2f64.powi(1000)));
        let (mut cases, mut plain) = (0, 0);
        for i in 0..100_000 {
            // The numerator 0 too; exponents over and past ±1022.
            let mut value = |k: usize| any_positive(&mut rng, i + k);
            let (n, a, b) = (if i % 50 == 0 { 0.0 } else { value(0) }, value(1), value(2));
            let e = match i % 3 {
                0 => rng.random_range(-64..64),
                1 => rng.random_range(-1100..1100),
                _ => rng.random_range(-3000..3000),
            };
            let (new, old) = (
                scaled_quotient(n, e, a, b),
                scaled_quotient_by_mantissas(n, e, a, b),
            );
            assert_eq!(new.to_bits(), old.to_bits(), "{n} 2^{e} / ({a} {b})");
            let d = a * b;
            plain += usize::from(
                (SAFE_LOW..=SAFE_HIGH).contains(&d)
                    && (-1022..=1023).contains(&e)
                    && (SAFE_LOW..=SAFE_HIGH).contains(&(n / d)),
            );
            cases += 1;
        }
        // Both paths taken often.
        assert_eq!(cases, 100_000);
        assert!(plain > 10_000 && plain < 90_000, "{plain}");
    }

    #[test]
    fn frexp_splits_every_magnitude() {
        for x in [
            1.0,
            0.75,
            3.0,
            f64::MAX,
            f64::MIN_POSITIVE,
            5e-324,
            1e-310,
            1e300,
        ] {
            let (m, e) = frexp(x);
            assert!((0.5..1.0).contains(&m), "{x}: {m}");
            assert_eq!(ldexp(m, e), x);
        }
        assert_eq!(frexp(0.0), (0.0, 0));
        assert_eq!(frexp(5e-324).1, -1073);
    }

    #[test]
    fn product_exceeds_is_exact() {
        assert!(product_exceeds(3.0, 0.5, 1.0));
        assert!(!product_exceeds(2.0, 0.5, 1.0), "equal is not greater");
        assert!(!product_exceeds(0.0, 1.0, 0.0));
        assert!(product_exceeds(5e-324, 1.0, 0.0));
        // Products far below the subnormal range still compare exactly.
        assert!(product_exceeds(9.0 * 5e-324, 2f64.powi(-53), 0.0));
        assert!(!product_exceeds(4e-323, 2f64.powi(-53), 4e-323));
        assert!(product_exceeds(1e300, 1e300, f64::MAX));
        // One ulp either side of the boundary s·u = S.
        let s = 1.0 + 2f64.powi(-40);
        let u = 1.0 - 2f64.powi(-40) + 2f64.powi(-53);
        // s·u = 1 + 2⁻⁵³ − 2⁻⁸⁰ + 2⁻⁹³ > 1, though fl(1/u) = s.
        assert!(product_exceeds(s, u, 1.0));
        assert_eq!(1.0 / u, s);
        assert!(!product_exceeds(s, 1.0 - 2f64.powi(-40), 1.0));
        // The ties farthest apart: a·b just above half the smallest
        // subnormal, and just below one and a half of it, both round to
        // 2⁻¹⁰⁷⁴ (p = c/2 and p ≈ 3c/2 in the exact compare).
        let tiny = 5e-324;
        for (b, above) in [(0.5 + 2f64.powi(-53), false), (1.5 - 2f64.powi(-52), true)] {
            assert_eq!(tiny * b, tiny, "{b}: a tie");
            assert_eq!(product_exceeds(tiny, b, tiny), above, "{b}");
            assert_eq!(product_exceeds(b, tiny, tiny), above, "{b}");
        }
        // At a normal c, one unit of the product's last place either side.
        let (a, b) = (1.0 + f64::EPSILON, 1.0 - f64::EPSILON / 2.0);
        assert_eq!(a * b, 1.0);
        assert!(product_exceeds(a, b, 1.0), "(1 + 2⁻⁵²)(1 − 2⁻⁵³) > 1");
    }

    #[test]
    fn two_product_is_exact() {
        // (1 + 2⁻³⁰)(1 − 2⁻³⁰) = 1 − 2⁻⁶⁰: p rounds to 1, e keeps −2⁻⁶⁰.
        let (a, b) = (0.5 + 2f64.powi(-31), 1.0 - 2f64.powi(-30));
        let (p, e) = two_product(a, b);
        assert_eq!(p, 0.5);
        assert_eq!(e, -2f64.powi(-61));
        for (a, b) in [
            (0.75, 0.75),
            (0.999_999_999_9, 0.5),
            (0.618_033_988_749_894_9, core::f64::consts::FRAC_1_SQRT_2),
        ] {
            let (p, e) = two_product(a, b);
            assert_eq!(p, a * b);
            assert_eq!(e, a.mul_add(b, -p), "fma gives the exact error too");
        }
    }
}
