//! Spatial and spatiotemporal reuse (ReSTIR) in the scene, on the
//! library's [`ris::reuse`].

use std::borrow::Cow;
use std::cell::Cell;

use rand::{Rng, RngExt};
use ris::reuse::{Combined, Combiner, Finished, ReuseWeights, Shift};

use super::{Image, LightPoint, Progress, Scene, Seen, Surface, Vec3, Visibility, add, scale};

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

/// A pixel's finished reservoir; `None` where the pixel shows no surface.
type Stored = Option<Finished<LightPoint>>;

/// The previous frame: its scene and what each pixel saw.
type Previous<'a> = (&'a Scene, &'a [Option<Surface>]);

/// What one pass over a row returns: its reservoirs (or colours), its
/// shadow rays and its target evaluations.
type Row<T> = (Vec<T>, u64, u64);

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
        self.reuse_chains(params, size, (spp, frames, seed), progress, &mut |_, _| {})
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
        );
        kept
    }

    /// [`Scene::render_reuse`], telling `observe(temporal, stored)` each
    /// frame's reservoirs of each chain after pass 1 and after pass 2.
    fn reuse_chains(
        &self,
        params: Reuse,
        (width, height): (usize, usize),
        (spp, frames, seed): (usize, Frames, u64),
        progress: Progress<'_>,
        observe: &mut dyn FnMut(&[Stored], &[Stored]),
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
        let total_rows = (height * 2 * frames.count * spp) as u64;
        let mut sum = vec![[0.0; 3]; width * height];
        let (mut rays, mut evaluations) = (0, 0);
        for chain in 0..spp {
            let mut history: Vec<Stored> = vec![None; width * height];
            for (frame, scene) in scenes.iter().enumerate() {
                let previous = (frame > 0 && params.temporal)
                    .then(|| (&*scenes[frame - 1], points[frame - 1].as_slice()));
                let pass = (chain * frames.count + frame) as u64;
                let pass_seed = seed.wrapping_add(pass.wrapping_mul(0x9e37_79b9_7f4a_7c15));
                let mut temporal = scene.fresh_and_temporal(
                    (&points[frame], &history, previous),
                    (width, height),
                    (params, cap),
                    pass_seed,
                    progress,
                    total_rows,
                );
                if let Some(strength) = params.boiling {
                    super::boiling::boiling_filter(&mut temporal.0, (width, height), strength);
                }
                let (stored, colours, r, e) = scene.spatial(
                    (&points[frame], &temporal.0),
                    (width, height),
                    (params, cap),
                    pass_seed ^ 0x5eed,
                    progress,
                    total_rows,
                );
                evaluations += temporal.1 + e;
                observe(&temporal.0, &stored);
                history = stored;
                if frame + 1 == frames.count {
                    rays += temporal.2 + r;
                    for (total, c) in sum.iter_mut().zip(colours) {
                        *total = add(*total, c);
                    }
                }
            }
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

    /// Pass 1 of a frame: every pixel's fresh reservoir, combined with its
    /// previous one when `previous` holds the previous frame's scene and
    /// surfaces, then shadow-tested under visibility reuse; the
    /// reservoirs, the target evaluations and the shadow rays.
    fn fresh_and_temporal(
        &self,
        (points, history, previous): (&[Option<Surface>], &[Stored], Option<Previous<'_>>),
        (width, height): (usize, usize),
        (params, cap): (Reuse, u32),
        seed: u64,
        progress: Progress<'_>,
        total_rows: u64,
    ) -> (Vec<Stored>, u64, u64) {
        // Permutation sampling's offset: 4 bits of the frame's seed.
        let offset = (seed >> 60) as u32;
        let rows: Vec<Row<Stored>> = ris::batch::per_stream(seed, height, |py, mut rng| {
            let mut reuse = ris::reuse::Reuse::new(params.weights).with_cap(cap);
            let mut buffer = Vec::with_capacity(2);
            let (mut evaluations, mut rays) = (0, Cell::new(0));
            let row = (0..width)
                .map(|px| {
                    let p = py * width + px;
                    let x = points[p]?;
                    let fresh = self.fresh(x, params.candidates, &mut rng);
                    evaluations += params.candidates as u64;
                    // The previous sample moves with its light; its domain
                    // is its pixel's surface in the previous frame (this
                    // pixel's, or the permuted one's). A pixel with
                    // history showed a surface then.
                    let q = match params.permutation {
                        true => super::permuted((px, py), (width, height), offset),
                        false => p,
                    };
                    let old = match (previous, history[q]) {
                        (Some((before, seen_before)), Some(old)) => {
                            seen_before[q].map(|surface| Neighbour {
                                reservoir: old.capped(cap),
                                scene: before,
                                surface,
                            })
                        }
                        _ => None,
                    };
                    let combined = match old {
                        Some(old) => {
                            let buffers = (&mut reuse, &mut buffer);
                            let settings = (params, cap, &rays);
                            let c = self.combine(x, fresh, &[old], settings, buffers, &mut rng);
                            evaluations += c.evaluations;
                            c.reservoir
                        }
                        None => fresh,
                    };
                    Some(self.tested(x, combined, params.visibility, rays.get_mut()))
                })
                .collect();
            progress(1, total_rows);
            (row, rays.get(), evaluations)
        });
        let (rays, evaluations) = rows.iter().fold((0, 0), |(a, b), r| (a + r.1, b + r.2));
        let stored = rows.into_iter().flat_map(|r| r.0).collect();
        (stored, evaluations, rays)
    }

    /// Pass 2 of a frame: every pixel combines its reservoir with those of
    /// `neighbours` random pixels within `radius` that show a surface, and
    /// shades the result with one shadow ray, which under visibility reuse
    /// also decides whether its sample is kept. Returns the reservoirs,
    /// the colours, the shadow rays and the target evaluations.
    fn spatial(
        &self,
        (points, reservoirs): (&[Option<Surface>], &[Stored]),
        (width, height): (usize, usize),
        (params, cap): (Reuse, u32),
        seed: u64,
        progress: Progress<'_>,
        total_rows: u64,
    ) -> (Vec<Stored>, Vec<Vec3>, u64, u64) {
        let rows: Vec<Row<(Stored, Vec3)>> = ris::batch::per_stream(seed, height, |py, mut rng| {
            let mut reuse = ris::reuse::Reuse::new(params.weights).with_cap(cap);
            let (mut rays, mut evaluations) = (Cell::new(0), 0);
            let mut neighbours = Vec::with_capacity(params.neighbours);
            let mut buffer = Vec::with_capacity(params.neighbours + 1);
            let row = (0..width)
                .map(|px| {
                    let p = py * width + px;
                    let (Some(x), Some(own)) = (points[p], reservoirs[p]) else {
                        return (None, [0.0; 3]);
                    };
                    neighbours.clear();
                    for _ in 0..params.neighbours {
                        let q = neighbour((px, py), (width, height), params.radius, &mut rng);
                        if let (Some(surface), Some(reservoir)) = (points[q], reservoirs[q]) {
                            neighbours.push(Neighbour {
                                reservoir,
                                scene: self,
                                surface,
                            });
                        }
                    }
                    let buffers = (&mut reuse, &mut buffer);
                    let settings = (params, cap, &rays);
                    let c = self.combine(x, own, &neighbours, settings, buffers, &mut rng);
                    evaluations += c.evaluations;
                    let w = c.reservoir.contribution_weight();
                    let stored = self.tested(x, c.reservoir, params.visibility, rays.get_mut());
                    let colour = match (c.reservoir.sample(), params.visibility.drops()) {
                        // The test's ray was the shading's: a kept sample
                        // is a visible one.
                        (Some(y), true) if !stored.is_empty() => scale(self.unshadowed(x, y), w),
                        (Some(y), false) if self.visible(x, y, rays.get_mut()) => {
                            scale(self.unshadowed(x, y), w)
                        }
                        _ => [0.0; 3],
                    };
                    (Some(stored), colour)
                })
                .collect();
            progress(1, total_rows);
            (row, rays.get(), evaluations)
        });
        let (rays, evaluations) = rows.iter().fold((0, 0), |(a, b), r| (a + r.1, b + r.2));
        let (stored, colours) = rows.into_iter().flat_map(|r| r.0).unzip();
        (stored, colours, rays, evaluations)
    }

    /// A fresh reservoir at `x` over `m` light-sampled candidates,
    /// finished with the target at its sample: `m` target evaluations. An
    /// empty one holds [`no_light`] as its stand-in.
    fn fresh<R: Rng + ?Sized>(&self, x: Surface, m: usize, rng: &mut R) -> Finished<LightPoint> {
        let r = self.candidates(x, m, rng);
        // The candidates carry their target; the finished reservoir keeps
        // the selected one's, and the sample alone.
        let g = r.sample().map_or(0.0, |s| s.1);
        Finished::from_reservoir(r, g, (no_light(x), 0.0)).map(|(y, _)| y)
    }

    /// Combines `own`, this pixel's reservoir at `x`, with `neighbours`
    /// under the settings' weights: one neighbour at a time by a
    /// [`Combiner`] for the weightings that stream (constant, pairwise),
    /// else by the slice form over the neighbours moved here. The
    /// neighbours' targets are those of the settings' visibility, their
    /// shadow rays added to `rays`.
    fn combine<R: Rng + ?Sized>(
        &self,
        x: Surface,
        own: Finished<LightPoint>,
        neighbours: &[Neighbour<'_>],
        (params, cap, rays): (Reuse, u32, &Cell<u64>),
        (reuse, inputs): (&mut ris::reuse::Reuse, &mut Vec<Finished<LightPoint>>),
        rng: &mut R,
    ) -> Combined<LightPoint> {
        let here = |y: &LightPoint| self.target(x, y);
        let rest = neighbours
            .iter()
            .map(|n| u64::from(n.reservoir.confidence()));
        if let Some(combiner) = Combiner::new(params.weights, own, rest.sum()) {
            let mut combiner = combiner.with_cap(cap);
            for n in neighbours {
                let there = |y: &LightPoint| n.target(y, params.visibility, rays);
                combiner.add(n.reservoir, &n.motion(self), here, there, rng);
            }
            return combiner.finish(rng);
        }
        inputs.clear();
        inputs.push(own);
        inputs.extend(
            neighbours
                .iter()
                .map(|n| n.reservoir.shifted(&n.motion(self))),
        );
        // Input j > 0's domain is neighbour j − 1's, its target read at the
        // light point moved back (Jacobian 1).
        let target = |j: usize, y: &LightPoint| match j.checked_sub(1) {
            None => here(y),
            Some(n) => {
                let n = &neighbours[n];
                n.target(&n.scene.follow(self, y), params.visibility, rays)
            }
        };
        reuse.combine(inputs, 0, target, rng)
    }
}

/// The stand-in of an empty finished reservoir at `x`: no light (an index
/// past every light, as RTXDI's invalid light index), never shaded.
fn no_light(x: Surface) -> LightPoint {
    LightPoint {
        light: usize::MAX,
        point: x.point,
    }
}

/// A neighbour of a reuse: its finished reservoir and its domain, a
/// surface of a scene (this frame's, or the previous one's).
#[derive(Debug, Clone, Copy)]
struct Neighbour<'a> {
    reservoir: Finished<LightPoint>,
    scene: &'a Scene,
    surface: Surface,
}

impl<'a> Neighbour<'a> {
    /// The neighbour's target at `y`, a light point of its own scene, as
    /// the MIS weights see it under `visibility`.
    fn target(&self, y: &LightPoint, visibility: Visibility, rays: &Cell<u64>) -> f64 {
        (self.scene).weighed_target(self.surface, y, visibility, rays)
    }

    /// The shift from this neighbour's scene to `to`: every light point
    /// moves with its light.
    fn motion(&self, to: &'a Scene) -> Motion<'a> {
        Motion {
            from: self.scene,
            to,
        }
    }
}

/// The shift of a light point from one frame's scene to another's: it
/// moves rigidly with its light ([`Scene::follow`]), so `|J| = 1` both
/// ways.
struct Motion<'a> {
    from: &'a Scene,
    to: &'a Scene,
}

impl Shift<LightPoint> for Motion<'_> {
    fn shift(&self, y: &LightPoint) -> Option<(LightPoint, f64)> {
        Some((self.to.follow(self.from, y), 1.0))
    }

    fn inverse(&self, x: &LightPoint) -> Option<(LightPoint, f64)> {
        Some((self.from.follow(self.to, x), 1.0))
    }
}

/// A pixel uniform in the disc of `radius` about (px, py), rounded and
/// clamped to the image: two uniforms.
fn neighbour<R: rand::Rng + ?Sized>(
    (px, py): (usize, usize),
    (width, height): (usize, usize),
    radius: f64,
    rng: &mut R,
) -> usize {
    let (r, a) = (
        radius * rng.random::<f64>().sqrt(),
        rng.random::<f64>() * std::f64::consts::TAU,
    );
    let qx = (px as f64 + r * a.cos())
        .round()
        .clamp(0.0, (width - 1) as f64) as usize;
    let qy = (py as f64 + r * a.sin())
        .round()
        .clamp(0.0, (height - 1) as f64) as usize;
    qy * width + qx
}
