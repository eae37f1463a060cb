//! Spatial and spatiotemporal reuse (ReSTIR) in the scene, on the
//! library's [`ris::reuse`].

use std::borrow::Cow;

use rand::RngExt;
use ris::reuse::{Finished, ReuseWeights};

use super::{Image, LightPoint, Progress, Scene, Seen, Surface, Vec3, add, scale};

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
/// use ris_cli::lighting::{Frames, Method, Reuse, Scene};
///
/// let scene = Scene::new(16, 1);
/// let reuse = Reuse {
///     candidates: 8,
///     neighbours: 3,
///     radius: 4.0,
///     cap: 20,
///     weights: ReuseWeights::Pairwise,
///     temporal: true,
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
    /// use ris_cli::lighting::{Frames, Reuse, Scene};
    ///
    /// let reuse = Reuse {
    ///     candidates: 8,
    ///     neighbours: 3,
    ///     radius: 4.0,
    ///     cap: 20,
    ///     weights: ReuseWeights::Pairwise,
    ///     temporal: true,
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
                let temporal = scene.fresh_and_temporal(
                    (&points[frame], &history, previous),
                    (width, height),
                    (params, cap),
                    pass_seed,
                    progress,
                    total_rows,
                );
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
                    rays += r;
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
                Seen::Light(i) => last.lights()[*i].radiance(),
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
    /// surfaces; the reservoirs and the target evaluations.
    fn fresh_and_temporal(
        &self,
        (points, history, previous): (&[Option<Surface>], &[Stored], Option<Previous<'_>>),
        (width, height): (usize, usize),
        (params, cap): (Reuse, u32),
        seed: u64,
        progress: Progress<'_>,
        total_rows: u64,
    ) -> (Vec<Stored>, u64) {
        let rows: Vec<Row<Stored>> = ris::batch::per_stream(seed, height, |py, mut rng| {
            let mut reuse = ris::reuse::Reuse::new(params.weights).with_cap(cap);
            let mut evaluations = 0;
            let row = (0..width)
                .map(|px| {
                    let p = py * width + px;
                    let x = points[p]?;
                    let r = self.candidates(x, params.candidates, &mut rng);
                    evaluations += params.candidates as u64;
                    let g = r.sample().map_or(0.0, |s| s.1);
                    let fresh = Finished::from_reservoir(r, g)
                        .expect("W = Σ(g/p) / (M g(y)) stays far below f64::MAX here")
                        .shifted(|(y, _)| y, 1.0)
                        .expect("a Jacobian of 1 keeps W");
                    let (Some((before, seen_before)), Some(old)) = (previous, history[p]) else {
                        return Some(fresh);
                    };
                    // The previous sample moves with its light; its domain
                    // is this pixel's surface in the previous frame, whose
                    // target is read at the point before the move.
                    let x_before = seen_before[p].expect("a pixel with history showed a surface");
                    let moved = old
                        .capped(cap)
                        .shifted(|y| self.follow(before, &y), 1.0)
                        .expect("a Jacobian of 1 keeps W");
                    let inputs = [fresh, moved];
                    let target = |domain: usize, y: &LightPoint| match domain {
                        0 => self.target(x, y),
                        _ => before.target(x_before, &before.follow(self, y)),
                    };
                    let c = reuse
                        .combine(&inputs, 0, target, &mut rng)
                        .expect("the fresh reservoir is canonical, of confidence M ≥ 1");
                    evaluations += c.evaluations;
                    Some(c.reservoir)
                })
                .collect();
            progress(1, total_rows);
            (row, 0, evaluations)
        });
        let evaluations = rows.iter().map(|r| r.2).sum();
        (rows.into_iter().flat_map(|r| r.0).collect(), evaluations)
    }

    /// Pass 2 of a frame: every pixel combines its reservoir with those of
    /// `neighbours` random pixels within `radius` that show a surface, and
    /// shades the result with one shadow ray. Returns the reservoirs, the
    /// colours, the shadow rays and the target evaluations.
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
            let (mut rays, mut evaluations) = (0, 0);
            let mut inputs = Vec::with_capacity(params.neighbours + 1);
            let mut domains = Vec::with_capacity(params.neighbours + 1);
            let row = (0..width)
                .map(|px| {
                    let p = py * width + px;
                    let (Some(x), Some(own)) = (points[p], reservoirs[p]) else {
                        return (None, [0.0; 3]);
                    };
                    inputs.clear();
                    domains.clear();
                    inputs.push(own);
                    domains.push(x);
                    for _ in 0..params.neighbours {
                        let q = neighbour((px, py), (width, height), params.radius, &mut rng);
                        if let (Some(xq), Some(rq)) = (points[q], reservoirs[q]) {
                            inputs.push(rq);
                            domains.push(xq);
                        }
                    }
                    let target = |domain: usize, y: &LightPoint| self.target(domains[domain], y);
                    let c = reuse
                        .combine(&inputs, 0, target, &mut rng)
                        .expect("the pixel's own reservoir is canonical, of confidence M ≥ 1");
                    evaluations += c.evaluations;
                    let colour = match c.reservoir.sample() {
                        Some(y) if self.visible(x, y, &mut rays) => {
                            scale(self.unshadowed(x, y), c.reservoir.contribution_weight())
                        }
                        _ => [0.0; 3],
                    };
                    (Some(c.reservoir), colour)
                })
                .collect();
            progress(1, total_rows);
            (row, rays, evaluations)
        });
        let (rays, evaluations) = rows.iter().fold((0, 0), |(a, b), r| (a + r.1, b + r.2));
        let (stored, colours) = rows.into_iter().flat_map(|r| r.0).unzip();
        (stored, colours, rays, evaluations)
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
