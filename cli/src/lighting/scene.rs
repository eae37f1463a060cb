//! The scene: ground, occluders, lights, and the geometry the estimators
//! query.

use std::f64::consts::PI;
use std::sync::Arc;

use rand::{Rng, RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

use super::emissive::triangle_powers;
use super::light::{Cone, cosine_direction, first_hit, frame};
use super::mesh::T_MIN;
use super::{Camera, Light, LightPoint, Meshes, Surface, Vec3, add, dot, luminance, scale, sub};
use ris::WeightError;
use ris::cdf::AliasTable;

/// A sphere that casts shadows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sphere {
    /// Its centre.
    pub centre: Vec3,
    /// Its radius.
    pub radius: f64,
}

/// The scene: a Lambertian ground plane z = 0 and Lambertian sphere
/// occluders seen by a pinhole camera from above at an angle, and L lights
/// with seeded random positions, colours and powers spanning three orders
/// of magnitude: points, or spheres of one radius
/// ([`Scene::with_light_radius`]). The camera sees the nearest of the
/// ground, the occluders and the spherical lights ([`Scene::seen`]); a
/// light it sees shows its radiance, and the ground and the occluders are
/// shaded alike, each point x as a [`Surface`] with its normal n.
///
/// At a shading point x, a point `y` on light `i` contributes, per unit of
/// the light's measure (a count for point lights, area for spheres), with
/// `cos θ_x = n · (y − x) / d`,
///
/// - point light: `f = (ρ/π) · I_i · cos θ_x / d² · V(x, y)`;
/// - sphere: `f = (ρ/π) · L_i · cos θ_x cos θ_y / d² · V(x, y)`, θ_y at the
///   sphere's surface, `L_i = I_i / (π r²)`.
///
/// - triangle light (an emitting mesh's triangle, [`Scene::with_mesh_lights`]
///   or a scene file's): `f = (ρ/π) · L_i · cos θ_x cos θ_y / d² · V(x, y)`
///   per unit area, θ_y about its front normal, 0 behind it.
///
/// Triangle meshes ([`Meshes`]) occlude as the spheres do, and are shaded
/// with their face normals on their fronts.
///
/// The RIS target g is the luminance of the unshadowed part, cheap to
/// evaluate; the visibility V is a shadow ray against the occluders (and
/// the other lights, when they are spheres), traced only for selected
/// samples and counted.
///
/// Two sources draw candidates ([`sample_light`](Self::sample_light),
/// [`sample_bsdf`](Self::sample_bsdf)), each with its density in the same
/// measure:
///
/// - **light sampling** picks a light in proportion to its power with an
///   [`AliasTable`], then, for a sphere, a point uniform in the solid angle
///   Ω it subtends: `p_L(y) = P(i) · cos θ_y / (Ω d²)`; for a triangle, a
///   point uniform in its area: `p_L(y) = P(i) / A_i` (its power being
///   `π A_i L_i` in luminance);
/// - **BSDF sampling** draws a cosine-distributed direction and takes the
///   first light it meets: `p_B(y) = (cos θ_x / π) · cos θ_y / d²`. It
///   never meets a point light.
///
/// # Example
///
/// ```
/// use ris_cli::lighting::{Method, Scene};
///
/// let scene = Scene::new(16, 1);
/// let image = scene.render(Method::Ris { candidates: 8 }, 8, 8, 1, 2);
/// assert_eq!(image.shadow_rays, 64);
/// assert!(image.pixels.iter().all(|p| p.iter().all(|c| c.is_finite() && *c >= 0.0)));
/// ```
#[derive(Debug, Clone)]
pub struct Scene {
    pub(super) lights: Vec<Light>,
    pub(super) source: AliasTable,
    spheres: Vec<Sphere>,
    /// Triangle meshes, occluders and lights, shared between the frames.
    meshes: Option<Arc<Meshes>>,
    albedo: f64,
    camera: Camera,
    /// Busy-loop iterations per shadow ray: stands in for the cost of
    /// tracing against real geometry.
    shadow_spins: u64,
}

/// The lowest a light's centre is placed; spherical lights stay below this
/// radius so that they never touch the ground.
const LOWEST_LIGHT: f64 = 0.3;
impl Scene {
    /// The scene with `lights` point lights placed by `seed`.
    ///
    /// The placement may sink a light wholly or partly into an occluder
    /// (of 16 lights with seed 3, one lies inside one). Whatever of it is
    /// inside then lights nothing: from outside, the occluder blocks it;
    /// from the occluder's own surface it lies below the tangent plane, a
    /// sphere lying below all of its tangent planes. The camera sees only
    /// the part outside, and light sampling still picks the light, in vain.
    pub fn new(lights: usize, seed: u64) -> Scene {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let lights: Vec<Light> = (0..lights.max(1))
            .map(|_| {
                let position = [
                    rng.random_range(-6.0..6.0),
                    rng.random_range(-4.0..6.0),
                    rng.random_range(LOWEST_LIGHT..3.0),
                ];
                // Powers log-uniform over three orders of magnitude.
                let power = 10f64.powf(rng.random_range(0.0..3.0));
                let hue: Vec3 = [
                    rng.random_range(0.2..1.0),
                    rng.random_range(0.2..1.0),
                    rng.random_range(0.2..1.0),
                ];
                let unit = scale(hue, 1.0 / luminance(hue));
                let intensity = scale(unit, power / (4.0 * PI));
                Light {
                    position,
                    intensity,
                    power,
                    radius: 0.0,
                }
            })
            .collect();
        let powers: Vec<f64> = lights.iter().map(|l| l.power).collect();
        let source = AliasTable::new(&powers).expect("powers are positive");
        let spheres = [
            ([-1.5, 0.5, 0.8], 0.8),
            ([1.2, -0.5, 0.6], 0.6),
            ([0.3, 2.0, 1.0], 1.0),
            ([2.8, 1.8, 0.5], 0.5),
            ([-3.0, -1.5, 0.4], 0.4),
        ]
        .map(|(centre, radius)| Sphere { centre, radius })
        .to_vec();
        Scene {
            lights,
            source,
            spheres,
            meshes: None,
            albedo: 0.8,
            camera: Camera::default(),
            shadow_spins: 0,
        }
    }

    /// A scene of given parts (a scene file's, [`crate::scene_file`]): the
    /// ground, `spheres` as occluders, `lights` (all points or all
    /// spheres, each above the ground and with its `power` set), `meshes`
    /// (whose emitting triangles are the lights when `lights` is empty),
    /// one `albedo` for every surface, seen by `camera`. The caller checks
    /// the parts; the lights' powers must be positive and finite, for
    /// light sampling's table.
    ///
    /// # Errors
    ///
    /// [`WeightError`] when the powers cannot make the alias table.
    pub(crate) fn from_parts(
        lights: Vec<Light>,
        spheres: Vec<Sphere>,
        meshes: Option<Meshes>,
        albedo: f64,
        camera: Camera,
    ) -> Result<Scene, WeightError> {
        let powers: Vec<f64> = match &meshes {
            Some(m) if lights.is_empty() => triangle_powers(m),
            _ => lights.iter().map(|l| l.power).collect(),
        };
        let source = AliasTable::new(&powers)?;
        Ok(Scene {
            lights,
            source,
            spheres,
            meshes: meshes.map(Arc::new),
            albedo,
            camera,
            shadow_spins: 0,
        })
    }

    /// The same scene with every light a sphere of `radius` (0 for point
    /// lights) at the same place, with the same intensity: its radiance is
    /// `I / (π r²)`. Spheres light the ground as the points do where
    /// nothing occludes them, but their shadows have penumbrae, and a
    /// cosine-sampled direction can hit them, so that BSDF sampling
    /// becomes a second source of candidates ([`Method::Mis`]).
    ///
    /// Spherical lights are intersected one by one, with no acceleration
    /// structure: BSDF candidates and shadow rays cost O(L). They are meant
    /// for tens of lights.
    ///
    /// [`Method::Mis`]: super::Method::Mis
    ///
    /// # Panics
    ///
    /// Unless `0 ≤ radius < 0.3`, the height of the lowest light, so that
    /// no light reaches the ground.
    pub fn with_light_radius(mut self, radius: f64) -> Scene {
        // `contains` is false for NaN too.
        assert!(
            (0.0..LOWEST_LIGHT).contains(&radius),
            "a light's radius must be in [0, {LOWEST_LIGHT}): {radius}"
        );
        for light in &mut self.lights {
            light.radius = radius;
        }
        self
    }

    /// The same scene with about `nanoseconds` of busy work added to every
    /// shadow ray, calibrated once on this machine: a stand-in for tracing
    /// against millions of triangles, where a shadow ray costs far more
    /// than a candidate light.
    pub fn with_shadow_ray_cost(self, nanoseconds: f64) -> Scene {
        let spins = (nanoseconds.max(0.0) * crate::costly::spins_per_nanosecond()).round() as u64;
        Scene {
            shadow_spins: spins,
            ..self
        }
    }

    /// The same scene without its sphere occluders: the camera then sees
    /// only the ground, and nothing casts a shadow but the lights
    /// themselves (spheres).
    pub fn without_occluders(mut self) -> Scene {
        self.spheres.clear();
        self
    }

    /// The point and spherical lights; none when the lights are mesh
    /// triangles ([`triangle_light_count`](Self::triangle_light_count)).
    pub fn lights(&self) -> &[Light] {
        &self.lights
    }

    /// The number of lights: points, spheres or emitting triangles.
    pub fn light_count(&self) -> usize {
        self.lights.len() + self.triangle_light_count()
    }

    /// The number of emitting mesh triangles, each a light.
    pub fn triangle_light_count(&self) -> usize {
        self.meshes().map_or(0, Meshes::lights)
    }

    /// Whether the lights have area (spheres or triangles) rather than
    /// being points.
    pub fn has_area_lights(&self) -> bool {
        self.triangle_light_count() > 0 || self.lights.first().is_some_and(|l| l.radius > 0.0)
    }

    /// The same scene with `meshes` in place of its own: the same lights
    /// and table, for meshes whose triangle lights have the same areas
    /// and radiances (moved ones, [`at_frame`](Self::at_frame)).
    pub(super) fn with_meshes(self, meshes: Meshes) -> Scene {
        Scene {
            meshes: Some(Arc::new(meshes)),
            ..self
        }
    }

    /// The triangle meshes, occluders and lights, if the scene has any.
    pub fn meshes(&self) -> Option<&Meshes> {
        self.meshes.as_deref()
    }

    /// The radiance the camera sees of light `light` where it sees it
    /// ([`Seen::Light`](super::Seen::Light)): a sphere's `I / (π r²)`, or
    /// a triangle's on its front.
    pub fn emitted(&self, light: usize) -> Vec3 {
        match self.triangle_lights() {
            Some(m) => m.radiance(light),
            None => self.lights[light].radiance(),
        }
    }

    /// The occluders.
    pub fn occluders(&self) -> &[Sphere] {
        &self.spheres
    }

    /// The albedo ρ of the ground and the occluders, grey.
    pub fn albedo(&self) -> f64 {
        self.albedo
    }

    /// The camera.
    pub fn camera(&self) -> &Camera {
        &self.camera
    }

    /// The cone light `light`'s sphere subtends from a shading point.
    fn cone(&self, x: Surface, light: usize) -> Cone {
        self.lights[light]
            .cone(x.point)
            .expect("surfaces lie outside every light (Scene::seen)")
    }

    /// Light sampling: a light in proportion to its power and, for a
    /// sphere, a point uniform in the solid angle it subtends from `x`.
    /// Draws one alias-table sample, plus two uniforms for a sphere.
    #[inline]
    pub fn sample_light<R: Rng + ?Sized>(&self, x: Surface, rng: &mut R) -> LightPoint {
        if let Some(meshes) = self.triangle_lights() {
            return self.sample_triangle_light(meshes, rng);
        }
        let i = self.source.sample(rng);
        point_of(x, i, &self.lights[i], rng)
    }

    /// BSDF sampling: a cosine-distributed direction about the surface's
    /// normal and the first light it meets, ignoring the occluders (which
    /// visibility accounts for); `None` when it meets none (always, for
    /// point lights). Draws two uniforms.
    pub fn sample_bsdf<R: Rng + ?Sized>(&self, x: Surface, rng: &mut R) -> Option<LightPoint> {
        let u = [rng.random::<f64>(), rng.random::<f64>()];
        if !self.has_area_lights() {
            return None;
        }
        // `frame` of +z is (+x, +y): on the ground this is the local
        // direction itself.
        let local = cosine_direction(u);
        let (e1, e2) = frame(x.normal);
        let direction = add(
            add(scale(e1, local[0]), scale(e2, local[1])),
            scale(x.normal, local[2]),
        );
        if let Some(meshes) = self.triangle_lights() {
            return Self::triangle_along(meshes, x, direction);
        }
        let (light, t) = self
            .lights
            .iter()
            .enumerate()
            .filter_map(|(i, l)| l.hit(x.point, direction).map(|t| (i, t)))
            .min_by(|a, b| a.1.total_cmp(&b.1))?;
        Some(LightPoint {
            light,
            point: add(x.point, scale(direction, t)),
        })
    }

    /// The density of light sampling at `y`, seen from `x`: `P(i)` for a
    /// point light; `P(i) · cos θ_y / (Ω d²)` per unit area for a sphere,
    /// 0 where `x` does not see `y`.
    pub fn light_pdf(&self, x: Surface, y: &LightPoint) -> f64 {
        if let Some(meshes) = self.triangle_lights() {
            return self.triangle_light_pdf(meshes, y.light);
        }
        let p = self.source.probability(y.light);
        light_pdf_of(x, &self.lights[y.light], p, y.point)
    }

    /// The density of BSDF sampling at `y`, seen from `x`, per unit area:
    /// `(cos θ_x / π) · cos θ_y / d²`; 0 for point lights and where `x`
    /// does not see `y`. It does not check that `y` is the first light on
    /// its ray: where another light hides it, the integrand is 0 (the
    /// lights occlude each other), which is all that the MIS weights need.
    pub fn bsdf_pdf(&self, x: Surface, y: &LightPoint) -> f64 {
        if let Some(meshes) = self.triangle_lights() {
            return Self::triangle_bsdf_pdf(meshes, x, y);
        }
        let light = &self.lights[y.light];
        if light.radius == 0.0 {
            return 0.0;
        }
        let (cos_x, cos_y, d2) = self.cosines(x, light, y.point);
        if !(cos_x > 0.0 && cos_y > 0.0) {
            return 0.0;
        }
        cos_x / PI * cos_y / d2
    }

    /// cos θ_x (about x's normal), cos θ_y and d² between `x` and a point
    /// `y` of a sphere.
    fn cosines(&self, x: Surface, light: &Light, y: Vec3) -> (f64, f64, f64) {
        let to = sub(y, x.point);
        let d2 = dot(to, to);
        (dot(to, x.normal) / d2.sqrt(), light.cos_at(y, x.point), d2)
    }

    /// The unshadowed contribution of `y` at `x`, RGB, per unit of the
    /// light's measure (see the type's docs).
    pub fn unshadowed(&self, x: Surface, y: &LightPoint) -> Vec3 {
        if let Some(meshes) = self.triangle_lights() {
            return self.triangle_unshadowed(meshes, x, y);
        }
        self.unshadowed_by(x, &self.lights[y.light], y.point)
    }

    /// [`unshadowed`](Self::unshadowed) from a copy of the light, at its
    /// point `y`: what a presampled candidate reads, without the scene's
    /// light list.
    pub(super) fn unshadowed_by(&self, x: Surface, light: &Light, y: Vec3) -> Vec3 {
        if light.radius == 0.0 {
            let d = sub(light.position, x.point);
            let d2 = dot(d, d);
            let cos = dot(d, x.normal) / d2.sqrt();
            if !(cos > 0.0) {
                return [0.0; 3];
            }
            return scale(light.intensity, self.albedo / PI * cos / d2);
        }
        let (cos_x, cos_y, d2) = self.cosines(x, light, y);
        if !(cos_x > 0.0 && cos_y > 0.0) {
            return [0.0; 3];
        }
        scale(light.radiance(), self.albedo / PI * cos_x * cos_y / d2)
    }

    /// g: the luminance of the unshadowed contribution.
    pub fn target(&self, x: Surface, y: &LightPoint) -> f64 {
        luminance(self.unshadowed(x, y))
    }

    /// The probability with which the source picks light `i`.
    pub fn source_probability(&self, i: usize) -> f64 {
        self.source.probability(i)
    }

    /// Whether `x` sees `y`: one shadow ray against the occluders but the
    /// one `x` lies on (which cannot block a direction `x` lights from,
    /// see [`Surface`]), and the other lights, when they are spheres,
    /// counted in `rays`. The ground never blocks: `x` and `y` both lie
    /// on or above it.
    pub fn visible(&self, x: Surface, y: &LightPoint, rays: &mut u64) -> bool {
        *rays += 1;
        if self.shadow_spins > 0 {
            std::hint::black_box(crate::costly::spin(self.shadow_spins));
        }
        let to = sub(y.point, x.point);
        let length = dot(to, to).sqrt();
        let dir = scale(to, 1.0 / length);
        let blocks = |centre: Vec3, radius: f64| {
            first_hit(x.point, dir, centre, radius).is_some_and(|t| t < length)
        };
        if self
            .spheres
            .iter()
            .enumerate()
            .any(|(i, s)| x.occluder != Some(i) && blocks(s.centre, s.radius))
        {
            return false;
        }
        if let Some(meshes) = self.meshes() {
            // x's own triangle and y's (for a triangle light) cannot
            // block; hits within 1e-9 of y's distance are y's neighbours
            // through an edge y lies on (see `T_MIN`).
            let own = x.triangle.unwrap_or(usize::MAX);
            let light = self.triangle_lights().map_or(usize::MAX, |_| y.light);
            if meshes.blocks(x.point, dir, length * (1.0 - T_MIN), [own, light]) {
                return false;
            }
        }
        // Points cannot occlude; spheres occlude each other, but y's own
        // sphere does not, x seeing y (cos θ_y > 0) being what makes y a
        // point of its visible cap.
        !self.has_area_lights()
            || !self
                .lights
                .iter()
                .enumerate()
                .any(|(i, l)| i != y.light && blocks(l.position, l.radius))
    }

    /// The direct light at `x`, for reference: the exact sum over point
    /// lights; for a sphere, the exact `(ρ/π) I cos α / d²`, `cos α = n · a`
    /// for the axis a of its cone, when it lies wholly above x's tangent
    /// plane (its centre further than r from it, `n · (c − x) > r`) and no
    /// occluder or other light can block any of it, else a stratified
    /// estimate over `strata × strata` jittered cells of its cone,
    /// `(ρ/π) L Ω ⟨cos θ_x V⟩`, unbiased, whose error comes only from
    /// penumbrae and the horizon.
    pub fn direct_light<R: Rng + ?Sized>(
        &self,
        x: Surface,
        strata: usize,
        rays: &mut u64,
        rng: &mut R,
    ) -> Vec3 {
        if let Some(meshes) = self.triangle_lights() {
            return self.triangle_direct_light(meshes, x, strata * strata, rays, rng);
        }
        let mut total = [0.0; 3];
        for (i, light) in self.lights.iter().enumerate() {
            if light.radius == 0.0 {
                let y = LightPoint {
                    light: i,
                    point: light.position,
                };
                if self.visible(x, &y, rays) {
                    total = add(total, self.unshadowed(x, &y));
                }
                continue;
            }
            let cone = self.cone(x, i);
            let height = dot(sub(light.position, x.point), x.normal);
            if height > light.radius && !self.may_block(x, i, &cone) {
                let cos_alpha = dot(cone.axis, x.normal);
                let c = self.albedo / PI * cos_alpha / (cone.distance * cone.distance);
                total = add(total, scale(light.intensity, c));
                continue;
            }
            let n = strata.max(1);
            let mut sum = 0.0;
            for a in 0..n {
                for b in 0..n {
                    let u = [
                        (a as f64 + rng.random::<f64>()) / n as f64,
                        (b as f64 + rng.random::<f64>()) / n as f64,
                    ];
                    let y = LightPoint {
                        light: i,
                        point: light.sample_cone(&cone, u),
                    };
                    let to = sub(y.point, x.point);
                    let cos_x = dot(to, x.normal) / dot(to, to).sqrt();
                    if cos_x > 0.0 && self.visible(x, &y, rays) {
                        sum += cos_x;
                    }
                }
            }
            let c = self.albedo / PI * cone.solid_angle() * sum / (n * n) as f64;
            total = add(total, scale(light.radiance(), c));
        }
        total
    }

    /// Whether an occluder or another light may block part of light `i`'s
    /// cone from `x`: a conservative test of the blockers' own cones. The
    /// occluder `x` lies on is left out: it lies below x's tangent plane,
    /// and [`direct_light`](Self::direct_light) asks only for lights
    /// wholly above it.
    fn may_block(&self, x: Surface, i: usize, cone: &Cone) -> bool {
        // Meshes are not bounded here: any of them may.
        if self.meshes.is_some() {
            return true;
        }
        let light_angle = cone.sin_max.asin();
        let overlaps = |centre: Vec3, radius: f64| {
            let to = sub(centre, x.point);
            let d = dot(to, to).sqrt();
            if d <= radius {
                return true;
            }
            // Wholly beyond the light's centre, so beyond its visible cap.
            if d - radius >= cone.distance {
                return false;
            }
            let between = (dot(to, cone.axis) / d).clamp(-1.0, 1.0).acos();
            between < light_angle + (radius / d).asin() + 1e-9
        };
        self.spheres
            .iter()
            .enumerate()
            .any(|(j, s)| x.occluder != Some(j) && overlaps(s.centre, s.radius))
            || self
                .lights
                .iter()
                .enumerate()
                .any(|(j, l)| j != i && overlaps(l.position, l.radius))
    }
}

/// Light `i`'s point for light sampling at `x`: the light's position for
/// a point light; for a sphere, a point uniform in the solid angle it
/// subtends from `x` (two uniforms).
pub(super) fn point_of<R: Rng + ?Sized>(
    x: Surface,
    i: usize,
    light: &Light,
    rng: &mut R,
) -> LightPoint {
    if light.radius == 0.0 {
        return LightPoint {
            light: i,
            point: light.position,
        };
    }
    let cone = light
        .cone(x.point)
        .expect("surfaces lie outside every light (Scene::seen)");
    let u = [rng.random::<f64>(), rng.random::<f64>()];
    LightPoint {
        light: i,
        point: light.sample_cone(&cone, u),
    }
}

/// Light sampling's density at the point `y` of `light`, picked with
/// probability `p`, seen from `x` (see [`Scene::light_pdf`]).
pub(super) fn light_pdf_of(x: Surface, light: &Light, p: f64, y: Vec3) -> f64 {
    if light.radius == 0.0 {
        return p;
    }
    let cos_y = light.cos_at(y, x.point);
    if !(cos_y > 0.0) {
        return 0.0;
    }
    let to = sub(y, x.point);
    let cone = light
        .cone(x.point)
        .expect("surfaces lie outside every light (Scene::seen)");
    p * cos_y / (cone.solid_angle() * dot(to, to))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Checks that light 0 takes the closed form at `x` and that it
    /// matches a midpoint estimate over 64 × 64 cells of its cone of
    /// `(ρ/π) L Ω ⟨cos θ_x⟩`, cos θ_x about x's normal (the integrand is
    /// smooth there, so the error is far below 1e-4 of the value).
    fn closed_form_matches_the_cone(scene: &Scene, x: Surface) {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        let cone = scene.cone(x, 0);
        let light = scene.lights[0];
        assert!(dot(sub(light.position, x.point), x.normal) > light.radius);
        assert!(!scene.may_block(x, 0, &cone));
        let exact = luminance(scene.direct_light(x, 64, &mut 0, &mut rng));
        let cos_x_mean = {
            let n = 64;
            let mut sum = 0.0;
            for a in 0..n {
                for b in 0..n {
                    let u = [(a as f64 + 0.5) / n as f64, (b as f64 + 0.5) / n as f64];
                    let y = light.sample_cone(&cone, u);
                    let d = sub(y, x.point);
                    sum += dot(d, x.normal) / dot(d, d).sqrt();
                }
            }
            sum / (n * n) as f64
        };
        let stratified =
            luminance(light.radiance()) * scene.albedo / PI * cone.solid_angle() * cos_x_mean;
        assert!(
            (exact - stratified).abs() <= 1e-4 * exact,
            "{x:?}: {exact} vs {stratified}"
        );
    }

    #[test]
    fn the_exact_and_the_stratified_reference_agree_without_occluders() {
        // One light, the occluders removed: every shading point is on the
        // ground and takes the closed form.
        let mut scene = Scene::new(1, 5).with_light_radius(0.25);
        scene.spheres.clear();
        for (px, py) in [(0, 0), (3, 5), (7, 7)] {
            let x = scene.shading_point(px, py, 8, 8).unwrap();
            assert_eq!(x.occluder, None);
            closed_form_matches_the_cone(&scene, x);
        }
    }

    #[test]
    fn the_exact_and_the_stratified_reference_agree_on_an_occluder() {
        // One light high above the one occluder left: the points of the
        // occluder that see all of it take the closed form, with cos α
        // about their own normal, and their own sphere does not block it.
        let mut scene = Scene::new(1, 5).with_light_radius(0.25);
        scene.spheres = vec![scene.spheres[2]];
        scene.lights[0].position = [0.3, 0.5, 2.9];
        let light = scene.lights[0];
        let mut checked = 0;
        for py in 0..16 {
            for px in 0..16 {
                let Some(x) = scene.shading_point(px, py, 16, 16) else {
                    continue;
                };
                let height = dot(sub(light.position, x.point), x.normal);
                if x.occluder == Some(0) && height > light.radius {
                    closed_form_matches_the_cone(&scene, x);
                    checked += 1;
                }
            }
        }
        assert!(checked >= 3, "{checked}");
    }

    #[test]
    fn point_and_spherical_lights_agree_on_an_occluder() {
        // One light above the one occluder left: where the sphere lies
        // wholly above a point's tangent plane, the sphere's closed form
        // `(ρ/π) I cos α / d²` and the point light's `(ρ/π) I cos θ / d²`
        // (two code paths, both about the point's normal) agree; where it
        // lies wholly below, both are 0.
        let mut point = Scene::new(1, 5);
        point.spheres = vec![point.spheres[2]];
        point.lights[0].position = [0.3, 0.5, 2.9];
        let sphere = point.clone().with_light_radius(0.1);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(2);
        let (mut above, mut below) = (0, 0);
        for py in 0..32 {
            for px in 0..32 {
                let Some(x) = point.shading_point(px, py, 32, 32) else {
                    continue;
                };
                let height = dot(sub(point.lights[0].position, x.point), x.normal);
                let lit = |scene: &Scene, rng: &mut Xoshiro256PlusPlus| {
                    luminance(scene.direct_light(x, 4, &mut 0, rng))
                };
                if x.occluder.is_none() {
                    continue;
                }
                let (p, s) = (lit(&point, &mut rng), lit(&sphere, &mut rng));
                if height > 0.1 {
                    above += 1;
                    assert!(p > 0.0 && (p - s).abs() <= 1e-12 * p, "{x:?}: {p} vs {s}");
                } else if height < -0.1 {
                    below += 1;
                    assert!(p == 0.0 && s == 0.0, "{x:?}: {p}, {s}");
                }
            }
        }
        assert!(above >= 3 && below >= 3, "{above}, {below}");
    }

    #[test]
    #[should_panic(expected = "radius")]
    fn a_light_may_not_reach_the_ground() {
        let _ = Scene::new(1, 1).with_light_radius(0.3);
    }
}
