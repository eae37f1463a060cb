//! Spatial and spatiotemporal reuse (ReSTIR) in the scene, on the
//! library's [`ris::reuse`].

use std::borrow::Cow;

use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use ris::reuse::ReuseWeights;

use super::passes::{Pass, Stored};
use super::presample::{Presample, Presampled};
use super::profile::{Profile, Timings, timed};
use super::{Image, Progress, Scene, Seen, Surface, Vec3, Visibility, add, scale};

/// The frames of a render: how many, and whether the lights move between
/// them ([`Scene::at_frame`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Frames {
    /// F, the frames rendered; the image is the last one's.
    pub count: usize,
    /// Whether every light moves along its path between frames.
    pub motion: bool,
}

impl Frames {
    /// One frame, no motion.
    pub const ONE: Frames = Frames {
        count: 1,
        motion: false,
    };
}

/// The settings of reuse ([`Method::Reuse`](super::Method::Reuse)): how
/// each pixel combines reservoirs, with [`ris::reuse::Reuse`].
///
/// The unbiased weightings (`Z`, `Balance`, `Pairwise`) converge to the
/// reference; `Constant` (1/ΣM) does where every neighbour's target is
/// positive wherever this pixel's is (point lights above the ground), and
/// is darker where it is not: on an occluder some lights lie below a
/// point's horizon, with spherical lights a neighbour may see a point of a
/// light from behind (`cos θ_y ≤ 0`), and with moving lights the previous
/// frame's target differs from this one's. Reuse trades variance for
/// correlation between neighbouring pixels: noise turns into blotches of
/// the radius' size.
///
/// # Example
///
/// ```
/// use ris::reuse::ReuseWeights;
/// use ris_cli::lighting::{Frames, Method, Reuse, Scene, Visibility};
///
/// let scene = Scene::new(16, 1);
/// let reuse = Reuse {
///     candidates: 8,
///     neighbours: 3,
///     radius: 4.0,
///     cap: 20,
///     weights: ReuseWeights::Pairwise,
///     temporal: true,
///     visibility: Visibility::Off,
///     boiling: None,
///     permutation: false,
///     presample: None,
/// };
/// let frames = Frames { count: 3, motion: true };
/// let image = scene.render_frames(Method::Reuse(reuse), (8, 8), 1, frames, 2, &|_, _| {});
/// assert_eq!(image.shadow_rays, 64);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reuse {
    /// M of the fresh per-pixel reservoirs.
    pub candidates: usize,
    /// k, the neighbours combined per pixel.
    pub neighbours: usize,
    /// The neighbourhood's radius, in pixels.
    pub radius: f64,
    /// The M-cap, in units of M.
    pub cap: u32,
    /// The MIS weights of every combination.
    pub weights: ReuseWeights,
    /// Whether each pixel first combines its fresh reservoir with its own
    /// from the previous frame.
    pub temporal: bool,
    /// Whether stored samples are shadow-tested and occluded ones dropped
    /// (RTXDI's visibility reuse), and how the MIS weights see it.
    pub visibility: Visibility,
    /// RTXDI's boiling filter of this strength in (0, 1] (RTXDI's default
    /// is 0.2), `None` for none: after pass 1, in each tile of
    /// [`BOILING_TILE`](super::BOILING_TILE)² pixels, a reservoir whose W
    /// exceeds [`boiling_multiplier`](super::boiling_multiplier)`(strength)`
    /// times the tile's mean nonzero W loses its sample (its confidence
    /// kept, where RTXDI empties it whole). Biased: the image loses those
    /// samples' light.
    pub boiling: Option<f64>,
    /// RTXDI's permutation sampling for temporal reuse: each pixel takes
    /// the previous reservoir of a pixel nearby, permuted per frame
    /// ([`permuted`](super::permuted)), with that pixel's previous surface
    /// as its domain.
    pub permutation: bool,
    /// RTXDI's light presampling ([`Presample`]): each frame's fresh
    /// candidates drawn from tiles of lights presampled in proportion to
    /// power, `None` to draw each from the whole light list.
    pub presample: Option<Presample>,
}

/// The confidences of one frame's reservoirs per pixel, in row-major
/// order; `None` where the pixel shows no surface.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Kept {
    /// After pass 1: the fresh reservoir of M candidates, combined with the
    /// pixel's previous one (capped at `cap · M`) under temporal reuse.
    pub temporal: Vec<Option<u32>>,
    /// After pass 2, the spatial combination: what the pixel keeps for the
    /// next frame.
    pub stored: Vec<Option<u32>>,
}

impl Scene {
    /// `spp` independent chains of reuse per pixel over `frames`, the last
    /// frame's shading averaged over the chains. Each frame, each chain:
    /// a fresh RIS reservoir per pixel; with `temporal`, combined with the
    /// pixel's reservoir from the previous frame (moved with its light,
    /// capped at `cap · M`); then combined with `neighbours` random pixels'
    /// reservoirs within `radius`; the result shaded with one shadow ray
    /// and kept for the next frame. Every combination's confidence is
    /// capped at `cap · M`.
    pub(super) fn render_reuse(
        &self,
        params: Reuse,
        size: (usize, usize),
        spp: usize,
        frames: Frames,
        seed: u64,
        progress: Progress<'_>,
    ) -> Image {
        let chains = (spp, frames, seed);
        self.reuse_chains(params, size, chains, progress, &mut |_, _| {}, None)
    }

    /// [`render_reuse`](Self::render_reuse) of `spp` chains, with the cost
    /// profile of a chain per pixel and frame (see [`Profile`]): the same
    /// image.
    pub(super) fn profile_reuse(
        &self,
        params: Reuse,
        size: (usize, usize),
        spp: usize,
        frames: Frames,
        seed: u64,
    ) -> (Image, Profile) {
        let mut timings = Timings::default();
        let chains = (spp, frames, seed);
        let image = self.reuse_chains(
            params,
            size,
            chains,
            &|_, _| {},
            &mut |_, _| {},
            Some(&mut timings),
        );
        (image, timings.profile(size.0 * size.1))
    }

    /// The confidences that a reuse render of one chain per pixel
    /// (`spp` = 1) keeps, frame by frame: what the temporal step and the
    /// M-cap leave, for tests of both.
    ///
    /// # Example
    ///
    /// ```
    /// use ris::reuse::ReuseWeights;
    /// use ris_cli::lighting::{Frames, Reuse, Scene, Visibility};
    ///
    /// let reuse = Reuse {
    ///     candidates: 8,
    ///     neighbours: 3,
    ///     radius: 4.0,
    ///     cap: 20,
    ///     weights: ReuseWeights::Pairwise,
    ///     temporal: true,
    ///     visibility: Visibility::Off,
    ///     boiling: None,
    ///     permutation: false,
    ///     presample: None,
    /// };
    /// let frames = Frames { count: 2, motion: false };
    /// let kept = Scene::new(16, 1).reuse_confidences(reuse, (8, 8), frames, 2);
    /// // Frame 1 adds the fresh M = 8 to what frame 0 kept, up to cap · M.
    /// for (t, before) in kept[1].temporal.iter().zip(&kept[0].stored) {
    ///     if let (Some(t), Some(before)) = (t, before) {
    ///         assert_eq!(*t, (before + 8).min(160));
    ///     }
    /// }
    /// ```
    pub fn reuse_confidences(
        &self,
        params: Reuse,
        size: (usize, usize),
        frames: Frames,
        seed: u64,
    ) -> Vec<Kept> {
        let mut kept = Vec::new();
        let confidences = |r: &[Stored]| r.iter().map(|f| f.map(|f| f.confidence())).collect();
        self.reuse_chains(
            params,
            size,
            (1, frames, seed),
            &|_, _| {},
            &mut |temporal, stored| {
                kept.push(Kept {
                    temporal: confidences(temporal),
                    stored: confidences(stored),
                })
            },
            None,
        );
        kept
    }

    /// [`Scene::render_reuse`], telling `observe(temporal, stored)` each
    /// frame's reservoirs of each chain after pass 1 (fresh, temporal,
    /// visibility test, boiling filter) and after the shading, and adding
    /// each pass's time and counts to `timings`, with a calibration pass
    /// per frame, when it is given.
    fn reuse_chains(
        &self,
        params: Reuse,
        (width, height): (usize, usize),
        (spp, frames, seed): (usize, Frames, u64),
        progress: Progress<'_>,
        observe: &mut dyn FnMut(&[Stored], &[Stored]),
        timings: Option<&mut Timings>,
    ) -> Image {
        let frames = Frames {
            count: frames.count.max(1),
            ..frames
        };
        // Without motion every frame is this scene: borrowed, not copied.
        let scenes: Vec<Cow<'_, Scene>> = (0..frames.count)
            .map(|f| match frames.motion {
                true => Cow::Owned(self.at_frame(f)),
                false => Cow::Borrowed(self),
            })
            .collect();
        // What each pixel sees, per frame: a moving spherical light may
        // cover or uncover a surface. The estimators shade the surfaces.
        let seen: Vec<Vec<Seen>> = scenes
            .iter()
            .map(|scene| {
                (0..height)
                    .flat_map(|py| (0..width).map(move |px| (px, py)))
                    .map(|(px, py)| scene.seen(px, py, width, height))
                    .collect()
            })
            .collect();
        let points: Vec<Vec<Option<Surface>>> = (seen.iter())
            .map(|frame| frame.iter().map(Seen::surface).collect())
            .collect();
        let cap = params
            .cap
            .saturating_mul(u32::try_from(params.candidates).unwrap_or(u32::MAX));
        // Rows per frame: fresh, spatial and shading, temporal after the
        // first frame, and the visibility test.
        let per_frame = |frame: usize| {
            3 + usize::from(params.temporal && frame > 0) + usize::from(params.visibility.drops())
        };
        let total_rows = (height * spp * (0..frames.count).map(per_frame).sum::<usize>()) as u64;
        let mut sum = vec![[0.0; 3]; width * height];
        let (mut rays, mut evaluations) = (0, 0);
        let mut t = Timings::default();
        for chain in 0..spp {
            let mut history: Vec<Stored> = vec![None; width * height];
            for (frame, scene) in scenes.iter().enumerate() {
                let pass = Pass {
                    points: &points[frame],
                    size: (width, height),
                    params,
                    cap,
                    progress,
                    total_rows,
                };
                let n = (chain * frames.count + frame) as u64;
                let seed = seed.wrapping_add(n.wrapping_mul(0x9e37_79b9_7f4a_7c15));
                // Each pass draws from streams of its own.
                let [presample_seed, fresh_seed, temporal_seed, spatial_seed] =
                    [0x7072_6573, 0x6672_6573, 0x7465_6d70, 0x5eed].map(|k: u64| seed ^ k);
                let (mut reservoirs, fresh) = timed(&mut t.fresh, || {
                    let presampled = params.presample.map(|p| {
                        let mut rng = Xoshiro256PlusPlus::seed_from_u64(presample_seed);
                        Presampled::new(scene, p, (width, height), &mut rng)
                    });
                    t.presampled += presampled.as_ref().map_or(0, Presampled::draws);
                    scene.fresh_pass(&pass, presampled.as_ref(), fresh_seed)
                });
                t.candidates += fresh.evaluations;
                t.fresh_evaluations += fresh.evaluations;
                if params.presample.is_none() {
                    t.whole_list += fresh.evaluations;
                }
                let mut tally = fresh;
                if frame > 0 && params.temporal {
                    let previous = (&*scenes[frame - 1], points[frame - 1].as_slice());
                    let inputs = (reservoirs.as_slice(), history.as_slice(), previous);
                    let (combined, temporal) = timed(&mut t.combine, || {
                        scene.temporal_pass(&pass, inputs, temporal_seed)
                    });
                    reservoirs = combined;
                    t.note_combination(temporal);
                    tally = tally.add(temporal);
                }
                if params.visibility.drops() {
                    let (tested, test) =
                        timed(&mut t.shade, || scene.test_pass(&pass, &reservoirs));
                    reservoirs = tested;
                    t.shade_rays += test.rays;
                    tally = tally.add(test);
                }
                if let Some(strength) = params.boiling {
                    timed(&mut t.combine, || {
                        super::boiling::boiling_filter(&mut reservoirs, (width, height), strength)
                    });
                }
                let (combined, spatial) = timed(&mut t.combine, || {
                    scene.spatial_pass(&pass, &reservoirs, spatial_seed)
                });
                t.note_combination(spatial);
                let (shaded, shade) = timed(&mut t.shade, || scene.shade_pass(&pass, &combined));
                t.shade_rays += shade.rays;
                let tally = tally.add(spatial).add(shade);
                let (stored, colours): (Vec<Stored>, Vec<Vec3>) = shaded.into_iter().unzip();
                evaluations += tally.evaluations;
                observe(&reservoirs, &stored);
                if timings.is_some() {
                    let (time, count) = scene.calibrate(&pass, &stored, tally.evaluations);
                    t.calibration += time;
                    t.calibrated += count;
                }
                t.frames += 1;
                history = stored;
                if frame + 1 == frames.count {
                    rays += tally.rays;
                    for (total, c) in sum.iter_mut().zip(colours) {
                        *total = add(*total, c);
                    }
                }
            }
        }
        if let Some(timings) = timings {
            *timings = t;
        }
        // A pixel that sees a light shows its emission in the last frame.
        let last = scenes.last().expect("at least one frame");
        let pixels = (sum.into_iter().zip(&seen[frames.count - 1]))
            .map(|(c, s)| match s {
                Seen::Light(i) => last.emitted(*i),
                _ => scale(c, 1.0 / spp as f64),
            })
            .collect();
        Image {
            width,
            height,
            pixels,
            shadow_rays: rays,
            target_evaluations: evaluations,
        }
    }
}
