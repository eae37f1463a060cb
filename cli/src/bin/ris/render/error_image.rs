//! The false-colour error images of `ris render --method all`.
//!
//! The measure is the absolute luminance error of a pixel,
//! `e = |lum(pixel) − lum(reference)|` (Rec. 709 luminance of the linear
//! radiance, the scalar that RIS targets), drawn linearly on viridis from
//! `e = 0` (dark violet) to `e = scale` (yellow), larger errors saturating
//! at yellow. One scale serves every method of a run, so that colours
//! compare across images: the 99th percentile of light sampling's errors
//! at `--spp` (its equal-ray row, so that a seed fixes the scale whatever
//! the timings). Light sampling at that spp then shows its noise over the
//! whole map with 1% of its pixels saturated; a better method is darker,
//! a worse one saturates more. A percentile rather than the
//! maximum keeps a few fireflies from squeezing every other error into the
//! dark end.
//!
//! Under the map, each image carries its colour bar: one black row with
//! white ticks at 0, ¼, ½, ¾ and 1 of the scale, then [`bar_rows`] − 1
//! rows of viridis from `e = 0` at the left edge to `e = scale` at the
//! right; the table's header gives the scale's value.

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

/// The rows the colour bar adds under a map of `height` rows: the tick
/// row and a bar of at least 4 rows, a twelfth of the map's height.
pub fn bar_rows(height: usize) -> usize {
    1 + (height / 12).max(4)
}

/// The colour bar's RGB rows for a map `width` pixels wide (see the
/// module's documentation).
fn colour_bar(width: usize, height: usize) -> Vec<u8> {
    let last = width.saturating_sub(1).max(1) as f64;
    let ticks: Vec<usize> = (0..=4)
        .map(|i| (i as f64 / 4.0 * last).round() as usize)
        .collect();
    let mut rows: Vec<u8> = (0..width)
        .flat_map(|x| if ticks.contains(&x) { [255; 3] } else { [0; 3] })
        .collect();
    for _ in 1..bar_rows(height) {
        rows.extend((0..width).flat_map(|x| viridis(x as f64 / last)));
    }
    rows
}

/// The error image of `image` against `reference` on the scale `scale`:
/// an 8-bit RGB PNG as wide as the image and [`bar_rows`] taller, pixel
/// `viridis(e / scale)` over the colour bar.
pub fn encode_error(image: &Image, reference: &Image, scale: f64) -> Result<Vec<u8>, CliError> {
    let mut data: Vec<u8> = luminance_errors(image, reference)
        .into_iter()
        .flat_map(|e| viridis(e / scale))
        .collect();
    data.extend(colour_bar(image.width, image.height));
    encode_rgb8(image.width, image.height + bar_rows(image.height), &data)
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

    /// The colour bar: a black tick row with white ticks at the quarters,
    /// then rows that run from viridis(0) at the left edge to viridis(1) at
    /// the right, column x at viridis(x / (width − 1)).
    #[test]
    fn the_colour_bar_runs_from_zero_to_the_scale() {
        let (width, height) = (41, 30);
        let bar = colour_bar(width, height);
        let rows = bar_rows(height);
        assert_eq!(rows, 1 + 4);
        assert_eq!(bar.len(), rows * width * 3);
        let pixel = |x: usize, y: usize| -> [u8; 3] {
            let i = (y * width + x) * 3;
            [bar[i], bar[i + 1], bar[i + 2]]
        };
        for x in 0..width {
            let tick = [0, 10, 20, 30, 40].contains(&x);
            assert_eq!(pixel(x, 0), if tick { [255; 3] } else { [0; 3] }, "{x}");
            for y in 1..rows {
                assert_eq!(pixel(x, y), viridis(x as f64 / 40.0), "({x}, {y})");
            }
        }
        assert_eq!(pixel(0, 1), viridis(0.0));
        assert_eq!(pixel(width - 1, rows - 1), viridis(1.0));
        // A map one pixel wide still gets a bar.
        assert_eq!(colour_bar(1, 8).len(), bar_rows(8) * 3);
    }

    /// The encoded error image is the map over its bar: as wide as the
    /// image, `bar_rows` taller.
    #[test]
    fn the_error_image_carries_its_bar() {
        let png = encode_error(&grey(&[1.0, 0.5, 0.0]), &grey(&[0.0; 3]), 1.0).unwrap();
        let decoder = png::Decoder::new(std::io::Cursor::new(png));
        let reader = decoder.read_info().unwrap();
        let info = reader.info();
        assert_eq!(
            (info.width as usize, info.height as usize),
            (3, 1 + bar_rows(1))
        );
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
