//! Direct lighting from many lights: a small demonstration scene for RIS
//! in a renderer.

use rand::{Rng, RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;

use crate::cdf::AliasTable;
use crate::{MultiReservoir, Reservoir};

/// A 3-vector: a point, a direction or an RGB colour.
pub type Vec3 = [f64; 3];

fn sub(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot(a: Vec3, b: Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn scale(a: Vec3, s: f64) -> Vec3 {
    [a[0] * s, a[1] * s, a[2] * s]
}

fn add(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// Rec. 709 luminance, the scalar target of RIS.
pub fn luminance(c: Vec3) -> f64 {
    0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]
}

/// A point light: position and radiant intensity per colour channel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Light {
    /// Where it is.
    pub position: Vec3,
    /// Radiant intensity, RGB (power / 4π per channel).
    pub intensity: Vec3,
    /// Its power, the luminance of 4π · intensity: the source samples lights
    /// in proportion to it.
    pub power: f64,
}

/// A sphere that casts shadows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sphere {
    /// Its centre.
    pub centre: Vec3,
    /// Its radius.
    pub radius: f64,
}

/// The scene: a Lambertian ground plane z = 0 seen by a pinhole camera from
/// above at an angle, sphere occluders, and L point lights with seeded
/// random positions, colours and powers spanning three orders of
/// magnitude.
///
/// At a shading point x, light i contributes
/// `f_i = (ρ/π) · I_i · cos θ_i / d_i² · V(x, y_i)`; the RIS target is the
/// luminance of the unshadowed part, `g_i = lum((ρ/π) I_i cos θ_i / d_i²)`,
/// cheap to evaluate, and the visibility V is a shadow ray against the
/// spheres, traced only for selected lights and counted. The source picks a
/// light in proportion to its power with an [`AliasTable`].
///
/// # Example
///
/// ```
/// use ris::problems::lighting::{Method, Scene};
///
/// let scene = Scene::new(16, 1);
/// let image = scene.render(Method::Ris { candidates: 8 }, 8, 8, 1, 2);
/// assert_eq!(image.shadow_rays, 64);
/// assert!(image.pixels.iter().all(|p| p.iter().all(|c| c.is_finite() && *c >= 0.0)));
/// ```
#[derive(Debug, Clone)]
pub struct Scene {
    lights: Vec<Light>,
    source: AliasTable,
    spheres: Vec<Sphere>,
    albedo: f64,
    /// Busy-loop iterations per shadow ray: stands in for the cost of
    /// tracing against real geometry.
    shadow_spins: u64,
}

/// How a pixel estimates its direct light.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// Light sampling (importance sampling): one light ∝ power, one shadow
    /// ray.
    LightSampling,
    /// RIS: M candidate lights, one selected by a [`Reservoir`] with target
    /// g, one shadow ray.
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
    /// a sample this pixel could use, and cheaper. (In this scene every
    /// target is positive everywhere, lights being above an upward-facing
    /// plane, so the two coincide; the bias shows in scenes with occluded
    /// or one-sided lights.) Reuse trades variance for correlation between
    /// neighbouring pixels: noise turns into blotches of the radius' size.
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
}

/// A rendered image: linear RGB per pixel, row by row.
#[derive(Debug, Clone, PartialEq)]
pub struct Image {
    /// Its width in pixels.
    pub width: usize,
    /// Its height in pixels.
    pub height: usize,
    /// Linear RGB radiance, row-major.
    pub pixels: Vec<Vec3>,
    /// Shadow rays traced.
    pub shadow_rays: u64,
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

/// The camera: a pinhole at `EYE` looking at the origin.
const EYE: Vec3 = [0.0, -7.0, 5.0];
/// Half the field of view's tangent.
const HALF_FOV_TAN: f64 = 0.45;

impl Scene {
    /// The scene with `lights` point lights placed by `seed`.
    pub fn new(lights: usize, seed: u64) -> Scene {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let lights: Vec<Light> = (0..lights.max(1))
            .map(|_| {
                let position = [
                    rng.random_range(-6.0..6.0),
                    rng.random_range(-4.0..6.0),
                    rng.random_range(0.3..3.0),
                ];
                // Powers log-uniform over three orders of magnitude.
                let power = 10f64.powf(rng.random_range(0.0..3.0));
                let hue: Vec3 = [
                    rng.random_range(0.2..1.0),
                    rng.random_range(0.2..1.0),
                    rng.random_range(0.2..1.0),
                ];
                let unit = scale(hue, 1.0 / luminance(hue));
                let intensity = scale(unit, power / (4.0 * std::f64::consts::PI));
                Light {
                    position,
                    intensity,
                    power,
                }
            })
            .collect();
        let powers: Vec<f64> = lights.iter().map(|l| l.power).collect();
        let source = AliasTable::new(&powers).expect("powers are positive");
        let spheres = vec![
            Sphere {
                centre: [-1.5, 0.5, 0.8],
                radius: 0.8,
            },
            Sphere {
                centre: [1.2, -0.5, 0.6],
                radius: 0.6,
            },
            Sphere {
                centre: [0.3, 2.0, 1.0],
                radius: 1.0,
            },
            Sphere {
                centre: [2.8, 1.8, 0.5],
                radius: 0.5,
            },
            Sphere {
                centre: [-3.0, -1.5, 0.4],
                radius: 0.4,
            },
        ];
        Scene {
            lights,
            source,
            spheres,
            albedo: 0.8,
            shadow_spins: 0,
        }
    }

    /// The same scene with about `nanoseconds` of busy work added to every
    /// shadow ray, calibrated once on this machine: a stand-in for tracing
    /// against millions of triangles, where a shadow ray costs far more
    /// than a candidate light.
    pub fn with_shadow_ray_cost(self, nanoseconds: f64) -> Scene {
        let spins =
            (nanoseconds.max(0.0) * crate::problems::costly::spins_per_nanosecond()).round() as u64;
        Scene {
            shadow_spins: spins,
            ..self
        }
    }

    /// The lights.
    pub fn lights(&self) -> &[Light] {
        &self.lights
    }

    /// The point of the ground plane seen through the centre of pixel
    /// (px, py), or `None` where the ray misses it.
    pub fn shading_point(&self, px: usize, py: usize, width: usize, height: usize) -> Option<Vec3> {
        let aspect = width as f64 / height as f64;
        let sx = ((px as f64 + 0.5) / width as f64 * 2.0 - 1.0) * HALF_FOV_TAN * aspect;
        let sy = (1.0 - (py as f64 + 0.5) / height as f64 * 2.0) * HALF_FOV_TAN;
        // Camera frame: forward towards the origin, right along +x, up.
        let forward = scale(sub([0.0; 3], EYE), 1.0 / dot(EYE, EYE).sqrt());
        let right = [1.0, 0.0, 0.0];
        let up = [0.0, -forward[2], forward[1]];
        let dir = add(add(forward, scale(right, sx)), scale(up, sy));
        if dir[2] >= 0.0 {
            return None;
        }
        let t = -EYE[2] / dir[2];
        Some(add(EYE, scale(dir, t)))
    }

    /// The unshadowed contribution of light `i` at `x`, RGB.
    pub fn unshadowed(&self, x: Vec3, i: usize) -> Vec3 {
        let light = &self.lights[i];
        let d = sub(light.position, x);
        let d2 = dot(d, d);
        let cos = d[2] / d2.sqrt();
        if !(cos > 0.0) {
            return [0.0; 3];
        }
        scale(
            light.intensity,
            self.albedo / std::f64::consts::PI * cos / d2,
        )
    }

    /// g: the luminance of the unshadowed contribution.
    pub fn target(&self, x: Vec3, i: usize) -> f64 {
        luminance(self.unshadowed(x, i))
    }

    /// The probability with which the source picks light `i`.
    pub fn source_probability(&self, i: usize) -> f64 {
        self.source.probability(i)
    }

    /// Whether light `i` is visible from `x`: one shadow ray against the
    /// spheres, counted in `rays`.
    pub fn visible(&self, x: Vec3, i: usize, rays: &mut u64) -> bool {
        *rays += 1;
        if self.shadow_spins > 0 {
            std::hint::black_box(crate::problems::costly::spin(self.shadow_spins));
        }
        let to = sub(self.lights[i].position, x);
        let length = dot(to, to).sqrt();
        let dir = scale(to, 1.0 / length);
        !self.spheres.iter().any(|s| {
            let oc = sub(x, s.centre);
            let b = dot(oc, dir);
            let c = dot(oc, oc) - s.radius * s.radius;
            let disc = b * b - c;
            disc > 0.0 && {
                let t = -b - disc.sqrt();
                t > 1e-9 && t < length
            }
        })
    }

    /// The exact direct light at `x`: every light, with visibility.
    pub fn exact(&self, x: Vec3, rays: &mut u64) -> Vec3 {
        (0..self.lights.len())
            .filter(|&i| self.visible(x, i, rays))
            .fold([0.0; 3], |acc, i| add(acc, self.unshadowed(x, i)))
    }

    /// The exact image (every light at every pixel), for reference.
    pub fn reference(&self, width: usize, height: usize) -> Image {
        // The seed is unused: the exact sum draws no random numbers.
        self.per_pixel(width, height, 0, |x, rays, _| self.exact(x, rays))
    }

    /// `shade(x, rays, rng)` at every pixel's shading point (black where
    /// the ground is not seen), in parallel over rows, row `py` drawing
    /// from stream `py` of `seed`, with the shadow rays summed.
    fn per_pixel<F>(&self, width: usize, height: usize, seed: u64, shade: F) -> Image
    where
        F: Fn(Vec3, &mut u64, &mut Xoshiro256PlusPlus) -> Vec3 + Sync,
    {
        let rows: Vec<(Vec<Vec3>, u64)> = crate::batch::streams(seed, height)
            .into_par_iter()
            .enumerate()
            .map(|(py, mut rng)| {
                let mut rays = 0;
                let row = (0..width)
                    .map(|px| match self.shading_point(px, py, width, height) {
                        Some(x) => shade(x, &mut rays, &mut rng),
                        None => [0.0; 3],
                    })
                    .collect();
                (row, rays)
            })
            .collect();
        collect(rows, width, height)
    }

    /// One estimate of the direct light at `x` by light sampling or RIS.
    fn estimate<R: Rng + ?Sized>(
        &self,
        x: Vec3,
        method: Method,
        rays: &mut u64,
        rng: &mut R,
    ) -> Vec3 {
        match method {
            Method::LightSampling => {
                let i = self.source.sample(rng);
                if !self.visible(x, i, rays) {
                    return [0.0; 3];
                }
                scale(self.unshadowed(x, i), 1.0 / self.source_probability(i))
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
            Method::Reuse { .. } => unreachable!("reuse renders whole images"),
        }
    }

    /// Offers `m` candidate lights at `x` to `push`, each with its
    /// `(light, target)` and resampling weight g/p.
    fn offer<R: Rng + ?Sized>(
        &self,
        x: Vec3,
        m: usize,
        rng: &mut R,
        mut push: impl FnMut((usize, f64), f64, &mut R),
    ) {
        for _ in 0..m {
            let i = self.source.sample(rng);
            let g = self.target(x, i);
            push((i, g), g / self.source_probability(i), rng);
        }
    }

    /// A reservoir over `m` candidate lights at `x`, with target g.
    fn candidates<R: Rng + ?Sized>(
        &self,
        x: Vec3,
        m: usize,
        rng: &mut R,
    ) -> Reservoir<(usize, f64)> {
        let mut r = Reservoir::new();
        self.offer(x, m, rng, |sample, w, rng| {
            r.push(sample, w, rng);
        });
        r
    }

    /// f(y)·V(y)·W for a reservoir's sample: one shadow ray.
    fn shade(&self, x: Vec3, r: &Reservoir<(usize, f64)>, rays: &mut u64) -> Vec3 {
        match r.sample() {
            Some(&(i, g)) if self.visible(x, i, rays) => {
                scale(self.unshadowed(x, i), r.contribution_weight(g))
            }
            // Occluded, or no light with a positive target: unlit.
            _ => [0.0; 3],
        }
    }

    fn shade_k<const K: usize, R: Rng + ?Sized>(
        &self,
        x: Vec3,
        m: usize,
        rays: &mut u64,
        rng: &mut R,
    ) -> Vec3 {
        let mut r = MultiReservoir::<(usize, f64), K>::new();
        self.offer(x, m, rng, |sample, w, rng| {
            r.push(sample, w, rng);
        });
        let mut sum = [0.0; 3];
        for &(i, g) in r.samples() {
            if self.visible(x, i, rays) {
                sum = add(sum, scale(self.unshadowed(x, i), r.contribution_weight(g)));
            }
        }
        scale(sum, 1.0 / K as f64)
    }

    /// Renders `width × height` pixels at `spp` estimates per pixel, in
    /// parallel over rows; bit-identical for a seed on any thread count.
    /// Every pixel sees the ground, so the shadow rays number exactly
    /// pixels × spp × K (K = 1 but for `RisK`).
    ///
    /// # Panics
    ///
    /// For `Method::RisK` with K other than 1, 2, 4 or 8.
    pub fn render(
        &self,
        method: Method,
        width: usize,
        height: usize,
        spp: usize,
        seed: u64,
    ) -> Image {
        if let Method::RisK { draws, .. } = method {
            assert!([1, 2, 4, 8].contains(&draws), "K must be 1, 2, 4 or 8");
        }
        if let Method::Reuse { .. } = method {
            return self.render_reuse(method, width, height, spp, seed);
        }
        self.per_pixel(width, height, seed, |x, rays, rng| {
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
        width: usize,
        height: usize,
        spp: usize,
        seed: u64,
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
        let points: Vec<Option<Vec3>> = (0..height)
            .flat_map(|py| (0..width).map(move |px| (px, py)))
            .map(|(px, py)| self.shading_point(px, py, width, height))
            .collect();
        let mut total = vec![[0.0; 3]; width * height];
        let mut rays = 0;
        for pass in 0..spp {
            let pass_seed = seed.wrapping_add((pass as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15));
            // Pass 1: a reservoir per pixel; (light, W, M) kept.
            let initial: Vec<Option<(usize, f64, u64)>> = crate::batch::streams(pass_seed, height)
                .into_par_iter()
                .enumerate()
                .flat_map_iter(|(py, mut rng)| {
                    let points = &points;
                    (0..width)
                        .map(move |px| {
                            let x = points[py * width + px]?;
                            let r = self.candidates(x, candidates, &mut rng);
                            let &(i, g) = r.sample()?;
                            Some((i, r.contribution_weight(g), r.candidates()))
                        })
                        .collect::<Vec<_>>()
                })
                .collect();
            // Pass 2: merge k neighbours, then shade with one shadow ray.
            let rows: Vec<(Vec<Vec3>, u64)> = crate::batch::streams(pass_seed ^ 0x5eed, height)
                .into_par_iter()
                .enumerate()
                .map(|(py, mut rng)| {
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
                                if let Some((i, w, m)) = initial[q] {
                                    let m = m.min(cap);
                                    let g = self.target(x, i);
                                    merged.push((i, g), g * w * m as f64, &mut rng);
                                    counts.push((q, m));
                                }
                            }
                            let Some(&(i, g)) = merged.sample() else {
                                return [0.0; 3];
                            };
                            // Z: the M of the reservoirs whose own target is
                            // positive at the selected light.
                            let total_m: u64 = counts.iter().map(|&(_, m)| m).sum();
                            let z: u64 = if biased {
                                total_m
                            } else {
                                counts
                                    .iter()
                                    .filter(|&&(q, _)| {
                                        points[q].is_some_and(|y| self.target(y, i) > 0.0)
                                    })
                                    .map(|&(_, m)| m)
                                    .sum()
                            };
                            if z == 0 || !(g > 0.0) || !self.visible(x, i, &mut rays) {
                                return [0.0; 3];
                            }
                            let w = merged.weight_sum() / (z as f64 * g);
                            scale(self.unshadowed(x, i), w)
                        })
                        .collect();
                    (row, rays)
                })
                .collect();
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

/// One shading point of the scene as a [`Problem`](crate::Problem): the
/// sample is a light index drawn ∝ power, the target its unshadowed
/// luminance, and the integrand its luminance with visibility (the shadow
/// ray), so that the tuner and the estimators can work on the lighting
/// problem of a single pixel.
///
/// # Example
///
/// ```
/// use ris::problems::lighting::{Scene, ShadingPoint};
/// use ris::{Estimator, Ris};
///
/// let scene = Scene::new(100, 1);
/// let point = ShadingPoint::centre(&scene, 64, 64);
/// let s = Ris::new(8, 1)?.run(&point, 20_000, 2)?;
/// assert!(s.deviation(point.exact()).unwrap() < 5.0);
/// # Ok::<(), ris::ParamError>(())
/// ```
#[derive(Debug, Clone)]
pub struct ShadingPoint<'a> {
    scene: &'a Scene,
    point: Vec3,
}

impl<'a> ShadingPoint<'a> {
    /// The point seen through the centre of a `width × height` image.
    pub fn centre(scene: &'a Scene, width: usize, height: usize) -> ShadingPoint<'a> {
        let point = scene
            .shading_point(width / 2, height / 2, width, height)
            .expect("the camera sees the ground at the image centre");
        ShadingPoint { scene, point }
    }

    /// The exact luminance of the direct light here.
    pub fn exact(&self) -> f64 {
        luminance(self.scene.exact(self.point, &mut 0))
    }
}

impl crate::Problem for ShadingPoint<'_> {
    type Sample = usize;

    fn draw<R: Rng + ?Sized>(&self, rng: &mut R) -> crate::Candidate<usize> {
        let i = self.scene.source.sample(rng);
        crate::Candidate {
            sample: i,
            pdf: self.scene.source_probability(i),
        }
    }

    fn target(&self, i: &usize) -> f64 {
        self.scene.target(self.point, *i)
    }

    fn integrand(&self, i: &usize) -> f64 {
        if self.scene.visible(self.point, *i, &mut 0) {
            self.scene.target(self.point, *i)
        } else {
            0.0
        }
    }
}

fn collect(rows: Vec<(Vec<Vec3>, u64)>, width: usize, height: usize) -> Image {
    let shadow_rays = rows.iter().map(|(_, r)| r).sum();
    Image {
        width,
        height,
        pixels: rows.into_iter().flat_map(|(row, _)| row).collect(),
        shadow_rays,
    }
}
