//! An image of the scene: its pixels, the parallel per-row loop that
//! fills one, and the exact reference.

use rand::RngExt;
use rand_xoshiro::Xoshiro256PlusPlus;

use super::{Progress, Scene, Seen, Surface, Vec3};

/// A rendered image: linear RGB per pixel, row by row.
#[derive(Debug, Clone, PartialEq)]
pub struct Image {
    /// Its width in pixels.
    pub width: usize,
    /// Its height in pixels.
    pub height: usize,
    /// Linear RGB radiance, row-major.
    pub pixels: Vec<Vec3>,
    /// Shadow rays traced (in the last frame, for a render of several).
    pub shadow_rays: u64,
    /// Calls of the target g: one per candidate, plus those of every
    /// reuse's MIS weights ([`ris::reuse::ReuseWeights`]), over all frames.
    pub target_evaluations: u64,
}

impl Image {
    /// The mean squared error against `reference`, over pixels and
    /// channels.
    ///
    /// # Panics
    ///
    /// When the sizes differ.
    pub fn mse(&self, reference: &Image) -> f64 {
        assert_eq!(self.pixels.len(), reference.pixels.len(), "same size");
        let sum: f64 = self
            .pixels
            .iter()
            .zip(&reference.pixels)
            .map(|(a, b)| (0..3).map(|c| (a[c] - b[c]).powi(2)).sum::<f64>())
            .sum();
        sum / (3 * self.pixels.len()) as f64
    }
}

/// Strata per side of a partially occluded spherical light in
/// [`Scene::reference`].
const REFERENCE_STRATA: usize = 16;
/// The seed of the reference's jitter, apart from any render's.
const REFERENCE_SEED: u64 = 0x7265_6665_7265_6e63;

impl Scene {
    /// The reference image: [`direct_light`](Self::direct_light) at every
    /// pixel that sees a surface, with 16 × 16 strata per partially
    /// occluded spherical light, and the radiance of the lights the camera
    /// sees; exact for point lights.
    pub fn reference(&self, width: usize, height: usize) -> Image {
        self.reference_with_progress(width, height, &|_, _| {})
    }

    /// [`reference`](Self::reference), telling `progress` of each finished
    /// row; the same image.
    pub fn reference_with_progress(
        &self,
        width: usize,
        height: usize,
        progress: Progress<'_>,
    ) -> Image {
        self.reference_with_strata(width, height, REFERENCE_STRATA, progress)
    }

    /// The reference image with `strata × strata` cells per partially
    /// occluded spherical light, its jitter from a stream apart from any
    /// render's.
    pub fn reference_with_strata(
        &self,
        width: usize,
        height: usize,
        strata: usize,
        progress: Progress<'_>,
    ) -> Image {
        self.per_pixel(
            (width, height),
            REFERENCE_SEED,
            progress,
            |x, counts, _: &mut (), rng| self.direct_light(x, strata, &mut counts.rays, rng),
        )
    }

    /// One box-filtered estimate of the reference: at every pixel, the
    /// reference's light ([`direct_light`](Self::direct_light), `strata`
    /// × `strata` cells per partially occluded spherical light, or the
    /// radiance of a light seen) at one point uniform in the pixel's
    /// square, row `py` drawing from stream `py` of `seed`. Its
    /// expectation is the pixel's mean radiance over its area, what a
    /// renderer's box filter estimates (the reference itself takes the
    /// pixel's centre); independent seeds give independent estimates.
    pub fn reference_box_filtered(
        &self,
        (width, height): (usize, usize),
        strata: usize,
        seed: u64,
    ) -> Image {
        let film = |px: usize, py: usize, rng: &mut Xoshiro256PlusPlus| {
            (
                px as f64 + rng.random::<f64>(),
                py as f64 + rng.random::<f64>(),
            )
        };
        self.per_pixel_at(
            (width, height),
            seed,
            &|_, _| {},
            film,
            |x, counts, _: &mut (), rng| self.direct_light(x, strata, &mut counts.rays, rng),
        )
    }

    /// `shade(x, counts, buffers, rng)` at every pixel's [`Surface`] x, a
    /// spherical light's radiance where the pixel sees one and black where
    /// it sees nothing ([`Scene::seen`]), in parallel over rows, row `py`
    /// drawing from stream `py` of `seed` and reusing one `S::default()`
    /// of buffers, with the shadow rays and target evaluations summed;
    /// `progress` hears of each row as it ends.
    pub(super) fn per_pixel<S, F>(
        &self,
        size: (usize, usize),
        seed: u64,
        progress: Progress<'_>,
        shade: F,
    ) -> Image
    where
        S: Default,
        F: Fn(Surface, &mut Counts, &mut S, &mut Xoshiro256PlusPlus) -> Vec3 + Sync,
    {
        // The centre draws nothing, so that the streams are as they were.
        let centre =
            |px: usize, py: usize, _: &mut Xoshiro256PlusPlus| (px as f64 + 0.5, py as f64 + 0.5);
        self.per_pixel_at(size, seed, progress, centre, shade)
    }

    /// [`per_pixel`](Self::per_pixel), each pixel (px, py) seen through
    /// the film point `film(px, py, rng)` ([`Scene::seen_at`]), drawn
    /// from the row's stream before the pixel is shaded.
    fn per_pixel_at<S, P, F>(
        &self,
        (width, height): (usize, usize),
        seed: u64,
        progress: Progress<'_>,
        film: P,
        shade: F,
    ) -> Image
    where
        S: Default,
        P: Fn(usize, usize, &mut Xoshiro256PlusPlus) -> (f64, f64) + Sync,
        F: Fn(Surface, &mut Counts, &mut S, &mut Xoshiro256PlusPlus) -> Vec3 + Sync,
    {
        let rows: Vec<(Vec<Vec3>, Counts)> = ris::batch::per_stream(seed, height, |py, mut rng| {
            let mut counts = Counts::default();
            let mut buffers = S::default();
            let row = (0..width)
                .map(
                    |px| match self.seen_at(film(px, py, &mut rng), width, height) {
                        Seen::Surface(x) => shade(x, &mut counts, &mut buffers, &mut rng),
                        Seen::Light(i) => self.emitted(i),
                        Seen::Nothing => [0.0; 3],
                    },
                )
                .collect();
            progress(1, height as u64);
            (row, counts)
        });
        let total = rows.iter().fold(Counts::default(), |a, (_, c)| Counts {
            rays: a.rays + c.rays,
            targets: a.targets + c.targets,
        });
        Image {
            width,
            height,
            pixels: rows.into_iter().flat_map(|(row, _)| row).collect(),
            shadow_rays: total.rays,
            target_evaluations: total.targets,
        }
    }
}

/// What a render counts as it goes: shadow rays and target evaluations.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Counts {
    /// Shadow rays traced.
    pub rays: u64,
    /// Calls of the target g.
    pub targets: u64,
}
