//! The estimators of a pixel's direct light, and rendering with them.

use std::borrow::Cow;

use rand::Rng;

use super::Profile;
use super::image::Counts;
use super::point::Tallied;
use super::reuse::{Frames, Reuse};
use super::{Image, LightPoint, Progress, Scene, Surface, Vec3, add, scale};
use ris::mis::MisWeights;
use ris::{Estimator, ImportanceSampling, MisRis, Reservoir, Ris, Workspace};

/// How a pixel estimates its direct light.
///
/// Every method but reuse is one of the library's estimators,
/// [`ImportanceSampling`], [`Ris`] or [`MisRis`], run on the pixel's RGB
/// light as a [`Problem`](ris::Problem)`<[f64; 3]>`: the target g is the
/// unshadowed luminance, evaluated per candidate, and the integrand the RGB
/// contribution with visibility, evaluated, with its shadow ray, only for
/// the K selected samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// Light sampling ([`ImportanceSampling`]): one light ∝ power (and a
    /// point of it, for a sphere), one shadow ray.
    LightSampling,
    /// RIS ([`Ris`] with K = 1): M light-sampled candidates, one selected
    /// by a reservoir with target g, one shadow ray.
    Ris {
        /// M, at least 1.
        candidates: usize,
    },
    /// RIS with K draws from one candidate set ([`Ris`] with K chosen at
    /// run time), K shadow rays.
    RisK {
        /// M, at least 1.
        candidates: usize,
        /// K, at least 1.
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
    /// (cosine) sampling, by [`MisRis`]: one shadow ray. With the balance
    /// heuristic a candidate y weighs
    /// `g(y) / ((M_L/M) p_L(y) + (M_B/M) p_B(y))`; with constant weights
    /// `g(y) / p_s(y)` for its own source s. BSDF candidates that meet no
    /// light count towards M with weight 0 (a `None` sample, see
    /// [`Sources`](ris::mis::Sources)), with no target evaluation.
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
pub(super) fn weight(target: f64, pdf: f64) -> f64 {
    if target > 0.0 { target / pdf } else { 0.0 }
}

/// The library's estimator of a method, made once per render, over the
/// RGB light of a shading point ([`Tallied`]).
enum Estimators {
    /// `Method::LightSampling`.
    LightSampling(ImportanceSampling),
    /// `Method::Ris` (K = 1) and `Method::RisK`.
    Ris(Ris),
    /// `Method::Mis`: source 0 light sampling, source 1 BSDF sampling.
    Mis(MisRis),
}

impl Estimators {
    /// The estimator of `method`, or `None` for reuse, which renders
    /// whole images.
    ///
    /// # Panics
    ///
    /// For `Method::Ris` or `Method::RisK` with M = 0 or K = 0, and for
    /// `Method::Mis` with no candidates.
    fn of(method: Method) -> Option<Estimators> {
        Some(match method {
            Method::LightSampling => Estimators::LightSampling(ImportanceSampling),
            Method::Ris { candidates } => {
                Estimators::Ris(Ris::new(candidates, 1).expect("RIS needs M above 0"))
            }
            Method::RisK { candidates, draws } => {
                Estimators::Ris(Ris::new(candidates, draws).expect("RIS needs M and K above 0"))
            }
            Method::Mis {
                light_candidates,
                bsdf_candidates,
                weights,
            } => Estimators::Mis(
                MisRis::new(&[light_candidates, bsdf_candidates], 1, weights)
                    .expect("MIS needs candidates"),
            ),
            Method::Reuse(_) => return None,
        })
    }
}

/// A row's buffers for the estimators, reused from pixel to pixel.
#[derive(Default)]
struct Workspaces {
    light: Workspace<LightPoint>,
    mis: Workspace<Option<LightPoint>>,
}

impl Scene {
    /// One estimate of the direct light at `x`, RGB, by `estimator`, with
    /// its shadow rays and target evaluations added to `counts`.
    fn estimate<R: Rng + ?Sized>(
        &self,
        x: Surface,
        estimator: &Estimators,
        counts: &mut Counts,
        workspaces: &mut Workspaces,
        rng: &mut R,
    ) -> Vec3 {
        let point = Tallied::new(self, x);
        let light = match estimator {
            Estimators::LightSampling(is) => is.estimate(&point, &mut workspaces.light, rng),
            Estimators::Ris(ris) => ris.estimate(&point, &mut workspaces.light, rng),
            Estimators::Mis(mis) => mis.estimate(&point, &mut workspaces.mis, rng),
        };
        let (rays, targets) = point.counts();
        counts.rays += rays;
        counts.targets += targets;
        light.value
    }

    /// A reservoir over `m` light-sampled candidates at `x`, each with its
    /// target g and resampling weight g/p: m target evaluations. What
    /// reuse starts from.
    pub(super) fn candidates<R: Rng + ?Sized>(
        &self,
        x: Surface,
        m: usize,
        rng: &mut R,
    ) -> Reservoir<Sample> {
        let mut r = Reservoir::new();
        for _ in 0..m {
            let y = self.sample_light(x, rng);
            let g = self.target(x, &y);
            r.push((y, g), weight(g, self.light_pdf(x, &y)), rng);
        }
        r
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
    /// For `Method::Ris` or `Method::RisK` with M = 0 or K = 0, and for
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

    /// [`render_frames`](Self::render_frames) of `Method::Reuse(reuse)`,
    /// the same image, with the cost profile of its chains per pixel and
    /// frame ([`Profile`]). Its calibration pass adds about the time of
    /// the target evaluations, outside the profile.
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
    /// let frames = Frames { count: 2, motion: true };
    /// let (image, profile) = Scene::new(100, 1).profile_frames(reuse, (8, 8), 1, frames, 2);
    /// // Point lights above the ground: every pixel draws M candidates
    /// // and traces one ray.
    /// assert_eq!(profile.candidates.count, 8.0);
    /// assert_eq!(image.shadow_rays, 64);
    /// ```
    ///
    /// # Panics
    ///
    /// As [`render`](Self::render).
    pub fn profile_frames(
        &self,
        reuse: Reuse,
        size: (usize, usize),
        spp: usize,
        frames: Frames,
        seed: u64,
    ) -> (Image, Profile) {
        let (first, frames) = self.reuse_frames(reuse, frames);
        first.profile_reuse(reuse, size, spp, frames, seed)
    }

    /// The scene a reuse render starts from and the frames it renders:
    /// spatial reuse carries nothing between frames, so the last frame's
    /// scene alone makes the same image.
    fn reuse_frames(&self, reuse: Reuse, frames: Frames) -> (Cow<'_, Scene>, Frames) {
        match reuse.temporal {
            true => (Cow::Borrowed(self), frames),
            false if frames.motion && frames.count > 1 => {
                (Cow::Owned(self.at_frame(frames.count - 1)), Frames::ONE)
            }
            false => (Cow::Borrowed(self), Frames::ONE),
        }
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
        let estimator = Estimators::of(method);
        let last = || {
            if frames.motion && frames.count > 1 {
                Cow::Owned(self.at_frame(frames.count - 1))
            } else {
                Cow::Borrowed(self)
            }
        };
        match method {
            Method::Reuse(reuse) => {
                let (first, frames) = self.reuse_frames(reuse, frames);
                first.render_reuse(reuse, (width, height), spp, frames, seed, progress)
            }
            _ => {
                let scene = last();
                let estimator = estimator.expect("every method but reuse has one");
                scene.per_pixel(
                    (width, height),
                    seed,
                    progress,
                    |x, counts, workspaces: &mut Workspaces, rng| {
                        let mut sum = [0.0; 3];
                        for _ in 0..spp {
                            let light = scene.estimate(x, &estimator, counts, workspaces, rng);
                            sum = add(sum, light);
                        }
                        scale(sum, 1.0 / spp as f64)
                    },
                )
            }
        }
    }
}
