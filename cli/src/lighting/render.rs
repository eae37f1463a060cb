//! The estimators of a pixel's direct light, and rendering with them.

use rand::{Rng, RngExt};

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
    /// RIS, then spatial reuse (ReSTIR): every pixel merges the reservoirs
    /// of `neighbours` random pixels within `radius`, re-weighing their
    /// samples by its own target; one shadow ray for the final sample.
    ///
    /// A neighbour's sample y, with contribution weight W and candidate
    /// count M, enters with weight `g_here(y) · W · M`, M capped at `cap`
    /// (the M-cap that bounds how far old or distant samples dominate).
    /// With `biased: false` the result is normalised by `1/Z`, Z the summed
    /// M of the reservoirs whose target is positive at the selected sample
    /// (Bitterli et al. 2020), which is unbiased; with `biased: true` by
    /// `1/ΣM`, which is biased wherever some neighbour's target vanishes at
    /// a sample this pixel could use, and cheaper. With point lights every
    /// target on the ground is positive everywhere, so the two coincide
    /// there; on the occluders some lights lie below a point's horizon, and
    /// with spherical lights a neighbour may also see a point of a light
    /// from behind (`cos θ_y ≤ 0`): its target is 0 there, and the biased
    /// normalisation darkens the image. Reuse trades variance for
    /// correlation between neighbouring pixels: noise turns into blotches
    /// of the radius' size.
    Reuse {
        /// M of the initial per-pixel reservoirs.
        candidates: usize,
        /// k, the neighbours merged per pixel.
        neighbours: usize,
        /// The neighbourhood's radius, in pixels.
        radius: f64,
        /// The M-cap of a neighbour's reservoir.
        cap: u64,
        /// Normalise by 1/ΣM (biased) instead of 1/Z.
        biased: bool,
    },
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
        rays: &mut u64,
        rng: &mut R,
    ) -> Vec3 {
        match method {
            Method::LightSampling => {
                let y = self.sample_light(x, rng);
                if !self.visible(x, &y, rays) {
                    return [0.0; 3];
                }
                scale(self.unshadowed(x, &y), 1.0 / self.light_pdf(x, &y))
            }
            Method::Ris { candidates } => {
                let r = self.candidates(x, candidates, rng);
                self.shade(x, &r, rays)
            }
            Method::RisK { candidates, draws } => match draws {
                1 => self.estimate(x, Method::Ris { candidates }, rays, rng),
                2 => self.shade_k::<2, R>(x, candidates, rays, rng),
                4 => self.shade_k::<4, R>(x, candidates, rays, rng),
                8 => self.shade_k::<8, R>(x, candidates, rays, rng),
                _ => unreachable!("render checks K"),
            },
            Method::Mis {
                light_candidates,
                bsdf_candidates,
                weights,
            } => {
                let r = self.mis_candidates(x, light_candidates, bsdf_candidates, weights, rng);
                self.shade(x, &r, rays)
            }
            Method::Reuse { .. } => unreachable!("reuse renders whole images"),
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

    /// A reservoir over `m` light-sampled candidates at `x`, with target g.
    fn candidates<R: Rng + ?Sized>(&self, x: Surface, m: usize, rng: &mut R) -> Reservoir<Sample> {
        let mut r = Reservoir::new();
        self.offer(x, m, rng, |sample, w, rng| {
            r.push(sample, w, rng);
        });
        r
    }

    /// A reservoir over `light` light-sampled and `bsdf` BSDF-sampled
    /// candidates at `x`, weighted by `weights`.
    fn mis_candidates<R: Rng + ?Sized>(
        &self,
        x: Surface,
        light: usize,
        bsdf: usize,
        weights: MisWeights,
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
        self.render_with_progress(method, (width, height), spp, seed, &|_, _| {})
    }

    /// [`render`](Self::render), telling `progress` of each finished row
    /// (of each pass, for `Reuse`); the same image.
    ///
    /// # Panics
    ///
    /// As [`render`](Self::render).
    pub fn render_with_progress(
        &self,
        method: Method,
        (width, height): (usize, usize),
        spp: usize,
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
        if let Method::Reuse { .. } = method {
            // Reuse shades surfaces only; the lights it sees are added here.
            let mut image = self.render_reuse(method, (width, height), spp, seed, progress);
            self.show_lights(&mut image);
            return image;
        }
        self.per_pixel((width, height), seed, progress, |x, rays, rng| {
            let mut sum = [0.0; 3];
            for _ in 0..spp {
                sum = add(sum, self.estimate(x, method, rays, rng));
            }
            scale(sum, 1.0 / spp as f64)
        })
    }

    /// RIS then one pass of spatial reuse, `spp` times.
    fn render_reuse(
        &self,
        method: Method,
        (width, height): (usize, usize),
        spp: usize,
        seed: u64,
        progress: Progress<'_>,
    ) -> Image {
        let Method::Reuse {
            candidates,
            neighbours,
            radius,
            cap,
            biased,
        } = method
        else {
            unreachable!()
        };
        let points: Vec<Option<Surface>> = (0..height)
            .flat_map(|py| (0..width).map(move |px| (px, py)))
            .map(|(px, py)| self.shading_point(px, py, width, height))
            .collect();
        let mut total = vec![[0.0; 3]; width * height];
        let mut rays = 0;
        for pass in 0..spp {
            let pass_seed = seed.wrapping_add((pass as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15));
            // Pass 1: a reservoir per pixel; (sample, W, M) kept.
            let initial: Vec<Option<(LightPoint, f64, u64)>> =
                ris::batch::per_stream(pass_seed, height, |py, mut rng| {
                    (0..width)
                        .map(|px| {
                            let x = points[py * width + px]?;
                            let r = self.candidates(x, candidates, &mut rng);
                            let &(y, g) = r.sample()?;
                            Some((y, r.contribution_weight(g), r.candidates()))
                        })
                        .collect::<Vec<_>>()
                })
                .into_iter()
                .flatten()
                .collect();
            // Pass 2: merge k neighbours, then shade with one shadow ray.
            let rows: Vec<(Vec<Vec3>, u64)> =
                ris::batch::per_stream(pass_seed ^ 0x5eed, height, |py, mut rng| {
                    let mut rays = 0;
                    let row = (0..width)
                        .map(|px| {
                            let Some(x) = points[py * width + px] else {
                                return [0.0; 3];
                            };
                            let mut picks = Vec::with_capacity(neighbours + 1);
                            picks.push(py * width + px);
                            for _ in 0..neighbours {
                                let (r, a) = (
                                    radius * rng.random::<f64>().sqrt(),
                                    rng.random::<f64>() * std::f64::consts::TAU,
                                );
                                let qx = (px as f64 + r * a.cos())
                                    .round()
                                    .clamp(0.0, (width - 1) as f64)
                                    as usize;
                                let qy = (py as f64 + r * a.sin())
                                    .round()
                                    .clamp(0.0, (height - 1) as f64)
                                    as usize;
                                picks.push(qy * width + qx);
                            }
                            let mut merged = Reservoir::new();
                            let mut counts = Vec::with_capacity(picks.len());
                            for &q in &picks {
                                if let Some((y, w, m)) = initial[q] {
                                    let m = m.min(cap);
                                    let g = self.target(x, &y);
                                    merged.push((y, g), g * w * m as f64, &mut rng);
                                    counts.push((q, m));
                                } else if points[q].is_some() {
                                    // An empty reservoir (no candidate with a
                                    // positive target, as on an occluder's far
                                    // side) still counts its M in Z (Bitterli
                                    // et al. 2020, Alg. 6); leaving it out
                                    // brightens the image.
                                    counts.push((q, (candidates as u64).min(cap)));
                                }
                            }
                            let Some(&(y, g)) = merged.sample() else {
                                return [0.0; 3];
                            };
                            // Z: the M of the reservoirs whose own target is
                            // positive at the selected sample.
                            let total_m: u64 = counts.iter().map(|&(_, m)| m).sum();
                            let z: u64 = if biased {
                                total_m
                            } else {
                                counts
                                    .iter()
                                    .filter(|&&(q, _)| {
                                        points[q].is_some_and(|xq| self.target(xq, &y) > 0.0)
                                    })
                                    .map(|&(_, m)| m)
                                    .sum()
                            };
                            if z == 0 || !(g > 0.0) || !self.visible(x, &y, &mut rays) {
                                return [0.0; 3];
                            }
                            let w = merged.weight_sum() / (z as f64 * g);
                            scale(self.unshadowed(x, &y), w)
                        })
                        .collect();
                    progress(1, (height * spp) as u64);
                    (row, rays)
                });
            for (py, (row, r)) in rows.into_iter().enumerate() {
                rays += r;
                for (px, c) in row.into_iter().enumerate() {
                    total[py * width + px] = add(total[py * width + px], c);
                }
            }
        }
        Image {
            width,
            height,
            pixels: total
                .into_iter()
                .map(|c| scale(c, 1.0 / spp as f64))
                .collect(),
            shadow_rays: rays,
        }
    }
}
