//! The false-colour error images of `ris render --method all`.
//!
//! The measure is the absolute luminance error of a pixel,
//! `e = |lum(pixel) − lum(reference)|` (Rec. 709 luminance of the linear
//! radiance, the scalar that RIS targets), drawn linearly on viridis from
//! `e = 0` (dark violet) to `e = scale` (yellow), larger errors saturating
//! at yellow. One scale serves every method of a run, so that colours
//! compare across images: the 99th percentile of light sampling's
//! equal-time errors. Light sampling, the baseline, then shows its noise
//! over the whole map with 1% of its pixels saturated; a better method is
//! darker, a worse one saturates more. A percentile rather than the
//! maximum keeps a few fireflies from squeezing every other error into the
//! dark end.

use ris_cli::lighting::{Image, luminance};

use crate::colormap::viridis;
use crate::error::CliError;
use crate::image::encode_rgb8;

/// The quantile of light sampling's errors that sets the scale.
pub const SCALE_QUANTILE: f64 = 0.99;

/// Per pixel, `|lum(image) − lum(reference)|`.
///
/// # Panics
///
/// When the sizes differ.
pub fn luminance_errors(image: &Image, reference: &Image) -> Vec<f64> {
    assert_eq!(image.pixels.len(), reference.pixels.len(), "same size");
    image
        .pixels
        .iter()
        .zip(&reference.pixels)
        .map(|(&a, &b)| (luminance(a) - luminance(b)).abs())
        .collect()
}

/// The shared scale from light sampling's errors: their
/// [`SCALE_QUANTILE`] by the nearest-rank rule (the `⌈0.99 n⌉`-th
/// smallest); the largest error when that is 0 (an image mostly exact);
/// 1 when every error is 0, so that the scale is always positive and an
/// exact image is all dark violet.
pub fn scale_of(errors: &[f64]) -> f64 {
    let mut sorted: Vec<f64> = errors.iter().copied().filter(|e| e.is_finite()).collect();
    sorted.sort_by(f64::total_cmp);
    let Some(&largest) = sorted.last() else {
        return 1.0;
    };
    let rank = ((SCALE_QUANTILE * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
    [sorted[rank - 1], largest]
        .into_iter()
        .find(|&s| s > 0.0)
        .unwrap_or(1.0)
}

/// The error image of `image` against `reference` on the scale `scale`:
/// an 8-bit RGB PNG of the same size, pixel `viridis(e / scale)`.
pub fn encode_error(image: &Image, reference: &Image, scale: f64) -> Result<Vec<u8>, CliError> {
    let data: Vec<u8> = luminance_errors(image, reference)
        .into_iter()
        .flat_map(|e| viridis(e / scale))
        .collect();
    encode_rgb8(image.width, image.height, &data)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::image::grey;

    /// A grey pixel's luminance is its value (the weights sum to 1), so the
    /// errors are the absolute differences.
    #[test]
    fn errors_are_absolute_luminance_differences() {
        let errors = luminance_errors(&grey(&[1.0, 0.25, 3.0]), &grey(&[0.5, 0.5, 3.0]));
        for (e, want) in errors.iter().zip([0.5, 0.25, 0.0]) {
            assert!((e - want).abs() < 1e-12, "{e} against {want}");
        }
    }

    /// The nearest-rank 99th percentile: of 1…200, the 198th smallest; of
    /// 1…100, the 99th; of one error, that error.
    #[test]
    fn scale_is_the_nearest_rank_percentile() {
        let ramp = |n: usize| (1..=n).map(|i| i as f64).collect::<Vec<_>>();
        assert_eq!(scale_of(&ramp(200)), 198.0);
        assert_eq!(scale_of(&ramp(100)), 99.0);
        assert_eq!(scale_of(&[0.3]), 0.3);
        // Order does not matter.
        let mut shuffled = ramp(200);
        shuffled.reverse();
        assert_eq!(scale_of(&shuffled), 198.0);
    }

    /// The scale is positive when errors vanish: the largest error, else 1.
    #[test]
    fn scale_is_positive() {
        let mut mostly_exact = vec![0.0; 1000];
        mostly_exact[3] = 0.5;
        assert_eq!(scale_of(&mostly_exact), 0.5);
        assert_eq!(scale_of(&[0.0; 10]), 1.0);
        assert_eq!(scale_of(&[]), 1.0);
    }
}
