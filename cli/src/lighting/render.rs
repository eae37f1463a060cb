//! The estimators of a pixel's direct light, and rendering with them.

use std::borrow::Cow;

use rand::Rng;

use super::image::Counts;
use super::reuse::{Frames, Reuse};
use super::{Image, LightPoint, Progress, Scene, Surface, Vec3, add, scale};
use ris::mis::MisWeights;
use ris::{MultiReservoir, Reservoir};

/// How a pixel estimates its direct light.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// Light sampling (importance sampling): one light ∝ power (and a point
    /// of it, for a sphere), one shadow ray.
    LightSampling,
    /// RIS: M light-sampled candidates, one selected by a [`Reservoir`] with
    /// target g, one shadow ray.
    Ris {
        /// M.
        candidates: usize,
    },
    /// RIS with K draws from one candidate set ([`MultiReservoir`]), K
    /// shadow rays; K is 1, 2, 4 or 8.
    RisK {
        /// M.
        candidates: usize,
        /// K (1 to 8).
        draws: usize,
    },
    /// RIS, then reuse (ReSTIR): spatial, where every pixel combines its
    /// reservoir with those of random neighbours ([`ris::reuse::Reuse`]),
    /// each sample re-weighed by this pixel's target; or spatiotemporal,
    /// where each pixel first combines its fresh reservoir with its own
    /// from the previous frame ([`Frames`](super::Frames)), and keeps the
    /// spatial result for the next. One shadow ray for the final sample.
    /// See [`Reuse`](super::Reuse) for the settings and the bias of each
    /// MIS weighting.
    Reuse(Reuse),
    /// RIS over candidates from two sources, light sampling and BSDF
    /// (cosine) sampling, as [`MisRis`](ris::MisRis) does: one shadow
    /// ray. With the balance heuristic a candidate y weighs
    /// `g(y) / ((M_L/M) p_L(y) + (M_B/M) p_B(y))`; with constant weights
    /// `g(y) / p_s(y)` for its own source s. BSDF candidates that meet no
    /// light count towards M with weight 0.
    ///
    /// With spherical lights ([`Scene::with_light_radius`]) both are
    /// unbiased: light sampling reaches every point a pixel sees, and BSDF
    /// sampling every first point along a ray. A point light is never met
    /// by a BSDF direction: the balance heuristic then stays unbiased
    /// (light sampling alone covers it), but constant weights lose the
    /// share `M_B/M` of the light, the bias of a source that does not
    /// cover the target's support. Spheres are where BSDF candidates pay:
    /// near a large light, where choosing lights by power and points by
    /// solid angle ignores the cosine.
    Mis {
        /// M_L, light-sampled candidates.
        light_candidates: usize,
        /// M_B, BSDF-sampled candidates.
        bsdf_candidates: usize,
        /// The resampling weights.
        weights: MisWeights,
    },
}

/// A candidate in a reservoir: the point and its target.
type Sample = (LightPoint, f64);

/// `g / p`, 0 where `g` is: a candidate the target ignores adds nothing,
/// whatever its density. (`g > 0` implies `p > 0` for the scene's sources.)
fn weight(target: f64, pdf: f64) -> f64 {
    if target > 0.0 { target / pdf } else { 0.0 }
}

impl Scene {
    /// One estimate of the direct light at `x` by light sampling, RIS or
    /// MIS.
    fn estimate<R: Rng + ?Sized>(
        &self,
        x: Surface,
        method: Method,
        counts: &mut Counts,
        rng: &mut R,
    ) -> Vec3 {
        match method {
            Method::LightSampling => {
                let y = self.sample_light(x, rng);
                if !self.visible(x, &y, &mut counts.rays) {
                    return [0.0; 3];
                }
                scale(self.unshadowed(x, &y), 1.0 / self.light_pdf(x, &y))
            }
            Method::Ris { candidates } => {
                let r = self.candidates(x, candidates, rng);
                counts.targets += candidates as u64;
                self.shade(x, &r, &mut counts.rays)
            }
            Method::RisK { candidates, draws } => {
                counts.targets += candidates as u64;
                match draws {
                    1 => {
                        let r = self.candidates(x, candidates, rng);
                        self.shade(x, &r, &mut counts.rays)
                    }
                    2 => self.shade_k::<2, R>(x, candidates, &mut counts.rays, rng),
                    4 => self.shade_k::<4, R>(x, candidates, &mut counts.rays, rng),
                    8 => self.shade_k::<8, R>(x, candidates, &mut counts.rays, rng),
                    _ => unreachable!("render checks K"),
                }
            }
            Method::Mis {
                light_candidates,
                bsdf_candidates,
                weights,
            } => {
                let r = self.mis_candidates(
                    x,
                    (light_candidates, bsdf_candidates),
                    weights,
                    &mut counts.targets,
                    rng,
                );
                self.shade(x, &r, &mut counts.rays)
            }
            Method::Reuse(_) => unreachable!("reuse renders whole images"),
        }
    }

    /// Offers `m` light-sampled candidates at `x` to `push`, each with its
    /// target and resampling weight g/p.
    fn offer<R: Rng + ?Sized>(
        &self,
        x: Surface,
        m: usize,
        rng: &mut R,
        mut push: impl FnMut(Sample, f64, &mut R),
    ) {
        for _ in 0..m {
            let y = self.sample_light(x, rng);
            let g = self.target(x, &y);
            push((y, g), weight(g, self.light_pdf(x, &y)), rng);
        }
    }

    /// A reservoir over `m` light-sampled candidates at `x`, with target g:
    /// m target evaluations.
    pub(super) fn candidates<R: Rng + ?Sized>(
        &self,
        x: Surface,
        m: usize,
        rng: &mut R,
    ) -> Reservoir<Sample> {
        let mut r = Reservoir::new();
        self.offer(x, m, rng, |sample, w, rng| {
            r.push(sample, w, rng);
        });
        r
    }

    /// A reservoir over `light` light-sampled and `bsdf` BSDF-sampled
    /// candidates at `x`, weighted by `weights`; `targets` counts the
    /// target evaluations (one per candidate that meets a light).
    fn mis_candidates<R: Rng + ?Sized>(
        &self,
        x: Surface,
        (light, bsdf): (usize, usize),
        weights: MisWeights,
        targets: &mut u64,
        rng: &mut R,
    ) -> Reservoir<Sample> {
        // Source 0 is light sampling, source 1 BSDF sampling.
        let counts = [light, bsdf];
        let pdf = |source: usize, y: &LightPoint| match source {
            0 => self.light_pdf(x, y),
            _ => self.bsdf_pdf(x, y),
        };
        let mut r = Reservoir::new();
        for (source, &count) in counts.iter().enumerate() {
            for _ in 0..count {
                let drawn = match source {
                    0 => Some(self.sample_light(x, rng)),
                    _ => self.sample_bsdf(x, rng),
                };
                match drawn {
                    Some(y) => {
                        let g = self.target(x, &y);
                        *targets += 1;
                        let density = weights.density(&counts, source, |s| pdf(s, &y));
                        r.push((y, g), weight(g, density), rng);
                    }
                    // A direction that meets no light: a candidate of
                    // weight 0.
                    None => {
                        r.push_with(|| unreachable!("weight 0 is never kept"), 0.0, rng);
                    }
                }
            }
        }
        r
    }

    /// f(y)·V(y)·W for a reservoir's sample: one shadow ray.
    fn shade(&self, x: Surface, r: &Reservoir<Sample>, rays: &mut u64) -> Vec3 {
        match r.sample() {
            Some((y, g)) if self.visible(x, y, rays) => {
                scale(self.unshadowed(x, y), r.contribution_weight(*g))
            }
            // Occluded, or no candidate with a positive target: unlit.
            _ => [0.0; 3],
        }
    }

    fn shade_k<const K: usize, R: Rng + ?Sized>(
        &self,
        x: Surface,
        m: usize,
        rays: &mut u64,
        rng: &mut R,
    ) -> Vec3 {
        let mut r = MultiReservoir::<Sample, K>::new();
        self.offer(x, m, rng, |sample, w, rng| {
            r.push(sample, w, rng);
        });
        let mut sum = [0.0; 3];
        for (y, g) in r.samples() {
            if self.visible(x, y, rays) {
                sum = add(sum, scale(self.unshadowed(x, y), r.contribution_weight(*g)));
            }
        }
        scale(sum, 1.0 / K as f64)
    }

    /// Renders `width × height` pixels at `spp` estimates per pixel, in
    /// parallel over rows; bit-identical for a seed on any thread count.
    /// A pixel that sees a spherical light ([`Scene::seen`]) shows its
    /// radiance and traces no shadow ray; one that sees a surface (the
    /// ground or an occluder) traces K per estimate (K = 1 but for
    /// `RisK`) for its selected samples, so that the shadow rays number
    /// at most surface pixels × spp × K: exactly that for light sampling,
    /// and wherever every light lies wholly above the surface's tangent
    /// plane (always on the ground), where every candidate has a positive
    /// target; an estimate none of whose candidates has one (at a point of
    /// an occluder that faces away from them) selects nothing and traces
    /// nothing.
    ///
    /// # Panics
    ///
    /// For `Method::RisK` with K other than 1, 2, 4 or 8, and for
    /// `Method::Mis` with no candidates.
    pub fn render(
        &self,
        method: Method,
        width: usize,
        height: usize,
        spp: usize,
        seed: u64,
    ) -> Image {
        self.render_frames(method, (width, height), spp, Frames::ONE, seed, &|_, _| {})
    }

    /// [`render`](Self::render), telling `progress` of each finished row
    /// (of each pass, for reuse); the same image.
    ///
    /// # Panics
    ///
    /// As [`render`](Self::render).
    pub fn render_with_progress(
        &self,
        method: Method,
        size: (usize, usize),
        spp: usize,
        seed: u64,
        progress: Progress<'_>,
    ) -> Image {
        self.render_frames(method, size, spp, Frames::ONE, seed, progress)
    }

    /// The last of `frames` frames (the lights moved to it, with motion).
    /// Only spatiotemporal [`Method::Reuse`] carries anything from one frame to
    /// the next, so it renders them all, `spp` chains of reservoirs per
    /// pixel; every other method renders the last frame's scene alone,
    /// which is the same image. The shadow rays are the last frame's, the
    /// target evaluations those of every frame rendered.
    ///
    /// # Panics
    ///
    /// As [`render`](Self::render).
    pub fn render_frames(
        &self,
        method: Method,
        (width, height): (usize, usize),
        spp: usize,
        frames: Frames,
        seed: u64,
        progress: Progress<'_>,
    ) -> Image {
        if let Method::RisK { draws, .. } = method {
            assert!([1, 2, 4, 8].contains(&draws), "K must be 1, 2, 4 or 8");
        }
        if let Method::Mis {
            light_candidates,
            bsdf_candidates,
            ..
        } = method
        {
            assert!(
                light_candidates + bsdf_candidates > 0,
                "MIS needs candidates"
            );
        }
        let last = || {
            if frames.motion && frames.count > 1 {
                Cow::Owned(self.at_frame(frames.count - 1))
            } else {
                Cow::Borrowed(self)
            }
        };
        match method {
            Method::Reuse(reuse) => {
                // Spatial reuse carries nothing between frames: the last
                // frame's scene alone makes the same image.
                let (first, frames) = match reuse.temporal {
                    true => (Cow::Borrowed(self), frames),
                    false => (last(), Frames::ONE),
                };
                first.render_reuse(reuse, (width, height), spp, frames, seed, progress)
            }
            _ => {
                let scene = last();
                scene.per_pixel((width, height), seed, progress, |x, counts, rng| {
                    let mut sum = [0.0; 3];
                    for _ in 0..spp {
                        sum = add(sum, scene.estimate(x, method, counts, rng));
                    }
                    scale(sum, 1.0 / spp as f64)
                })
            }
        }
    }
}
