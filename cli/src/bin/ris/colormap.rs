//! Viridis, the perceptual colour map of the error images.
//!
//! Ten stops of matplotlib's viridis (its colours at t = 0, 1/9, …, 1),
//! interpolated linearly in sRGB: dark blue-violet for 0 through teal and
//! green to yellow for 1. Its lightness rises steadily, so a larger error
//! always reads as a lighter pixel, in grey print and to colour-blind
//! eyes. This file depends on nothing else of the crate, so that a test
//! can include it to read an error image back.

/// Viridis at t = k/9 for k = 0…9, as 8-bit sRGB.
pub const VIRIDIS: [[u8; 3]; 10] = [
    [0x44, 0x01, 0x54],
    [0x48, 0x28, 0x78],
    [0x3e, 0x49, 0x89],
    [0x31, 0x68, 0x8e],
    [0x26, 0x82, 0x8e],
    [0x1f, 0x9e, 0x89],
    [0x35, 0xb7, 0x79],
    [0x6e, 0xce, 0x58],
    [0xb5, 0xde, 0x2b],
    [0xfd, 0xe7, 0x25],
];

/// The colour of `t`, clamped to [0, 1] (NaN reads as 0): with
/// `s = 9t`, `k = ⌊s⌋`, the stops `k` and `k + 1` mixed by `s − k`, each
/// channel rounded.
pub fn viridis(t: f64) -> [u8; 3] {
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    let s = t * (VIRIDIS.len() - 1) as f64;
    let k = (s.floor() as usize).min(VIRIDIS.len() - 2);
    let f = s - k as f64;
    let (a, b) = (VIRIDIS[k], VIRIDIS[k + 1]);
    [0, 1, 2].map(|c| (a[c] as f64 + (b[c] as f64 - a[c] as f64) * f).round() as u8)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The ends are viridis' ends, values outside [0, 1] clamp to them,
    /// and each stop is met at its t.
    #[test]
    fn stops_and_ends() {
        assert_eq!(viridis(0.0), VIRIDIS[0]);
        assert_eq!(viridis(1.0), VIRIDIS[9]);
        assert_eq!(viridis(-3.0), VIRIDIS[0]);
        assert_eq!(viridis(7.0), VIRIDIS[9]);
        assert_eq!(viridis(f64::NAN), VIRIDIS[0]);
        for (k, &stop) in VIRIDIS.iter().enumerate() {
            assert_eq!(viridis(k as f64 / 9.0), stop, "stop {k}");
        }
    }

    /// Lightness (Rec. 709 luma of the sRGB values) never falls as t
    /// grows: a larger error is never drawn darker.
    #[test]
    fn lightness_rises() {
        let luma = |c: [u8; 3]| 0.2126 * c[0] as f64 + 0.7152 * c[1] as f64 + 0.0722 * c[2] as f64;
        let mut last = 0.0;
        for i in 0..=900 {
            let l = luma(viridis(i as f64 / 900.0));
            assert!(l >= last - 0.5, "t = {}", i as f64 / 900.0);
            last = l;
        }
    }
}
