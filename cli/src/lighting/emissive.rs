//! Emissive meshes: every emitting triangle is a light, drawn in
//! proportion to its power and then uniformly in area; and the reference
//! light of many triangles.

use std::f64::consts::PI;

use rand::{Rng, RngExt};

use super::{LightPoint, Meshes, Scene, Surface, Vec3, add, dot, luminance, scale, sub};

/// The share of the reference's samples drawn in proportion to power
/// rather than to the guide: it keeps the density positive wherever a
/// triangle can light the point, the guide (taken at each centroid)
/// being 0 for a triangle whose centroid lies below the horizon while a
/// corner does not.
const DEFENSIVE: f64 = 0.1;

/// The power of each triangle light, the luminance of what it emits: a
/// one-sided Lambertian emitter of radiance L and area A emits `π A L`.
pub(crate) fn triangle_powers(meshes: &Meshes) -> Vec<f64> {
    (0..meshes.lights())
        .map(|i| PI * meshes.triangles()[i].area * luminance(meshes.radiance(i)))
        .collect()
}

impl Scene {
    /// The scene's meshes, when their triangles are its lights.
    pub(super) fn triangle_lights(&self) -> Option<&Meshes> {
        self.meshes().filter(|m| m.lights() > 0)
    }

    /// cos θ_x about x's normal, cos θ_y about the front normal of `y`'s
    /// triangle (positive where `x` lies in front of it), and d², between
    /// `x` and a point `y` of a triangle light.
    fn triangle_cosines(meshes: &Meshes, x: Surface, y: &LightPoint) -> (f64, f64, f64) {
        let to = sub(y.point, x.point);
        let d2 = dot(to, to);
        let d = d2.sqrt();
        let n = meshes.triangles()[y.light].normal;
        (dot(to, x.normal) / d, -dot(to, n) / d, d2)
    }

    /// A triangle light drawn in proportion to its power by the scene's
    /// alias table, and a point uniform on it: one alias-table sample and
    /// two uniforms.
    pub(super) fn sample_triangle_light<R: Rng + ?Sized>(
        &self,
        meshes: &Meshes,
        rng: &mut R,
    ) -> LightPoint {
        let light = self.source.sample(rng);
        let u = [rng.random::<f64>(), rng.random::<f64>()];
        LightPoint {
            light,
            point: meshes.triangles()[light].sample(u),
        }
    }

    /// Light sampling's density per unit area at a point of triangle
    /// light `i`: `P(i) / A_i`. (In solid angle at x, `P(i)/A_i · d² /
    /// cos θ_y`; the scene weighs every candidate per unit area.)
    pub(super) fn triangle_light_pdf(&self, meshes: &Meshes, i: usize) -> f64 {
        self.source.probability(i) / meshes.triangles()[i].area
    }

    /// BSDF sampling's density per unit area at `y`: `(cos θ_x / π) cos
    /// θ_y / d²`, 0 where `x` does not see `y`'s front.
    pub(super) fn triangle_bsdf_pdf(meshes: &Meshes, x: Surface, y: &LightPoint) -> f64 {
        let (cos_x, cos_y, d2) = Self::triangle_cosines(meshes, x, y);
        if !(cos_x > 0.0 && cos_y > 0.0) {
            return 0.0;
        }
        cos_x / PI * cos_y / d2
    }

    /// The unshadowed contribution of `y` at `x` per unit area, RGB:
    /// `(ρ/π) L cos θ_x cos θ_y / d²`, 0 unless `x` sees the front of
    /// `y`'s triangle above its own horizon.
    pub(super) fn triangle_unshadowed(&self, meshes: &Meshes, x: Surface, y: &LightPoint) -> Vec3 {
        let (cos_x, cos_y, d2) = Self::triangle_cosines(meshes, x, y);
        if !(cos_x > 0.0 && cos_y > 0.0) {
            return [0.0; 3];
        }
        scale(
            meshes.radiance(y.light),
            self.albedo() / PI * cos_x * cos_y / d2,
        )
    }

    /// The first triangle light along the unit `direction` from `x`,
    /// from either side, ignoring the occluders (which visibility
    /// accounts for).
    pub(super) fn triangle_along(
        meshes: &Meshes,
        x: Surface,
        direction: Vec3,
    ) -> Option<LightPoint> {
        let lights = meshes.lights();
        let (light, t) = meshes.nearest(x.point, direction, f64::INFINITY, |i| i < lights)?;
        Some(LightPoint {
            light,
            point: add(x.point, scale(direction, t)),
        })
    }

    /// The reference light at `x` from the triangle lights, RGB: an
    /// unbiased estimate by `samples` points, stratified over a guide.
    ///
    /// The guide is each triangle's unshadowed contribution at its
    /// centroid, `A_i lum(L_i) cos θ_x cos θ_y / d²` (both cosines clamped
    /// at 0), close to the triangle's share of the light when triangles
    /// are small; triangle i is drawn with probability
    /// `q_i = 0.9 ĝ_i/Σĝ + 0.1 P(i)` (P the power sampling's, which is
    /// positive wherever a triangle can light x), by one uniform per
    /// sample stratified in `[k/N, (k + 1)/N)` over the cumulative `q`,
    /// and the point uniformly on it. The estimate is `(1/N) Σ f(y_k) V(y_k) A_i / q_i`, one
    /// shadow ray per sample with a positive contribution (counted in
    /// `rays`), O(T + N log T) per point for T triangles. Its variance is
    /// at most that of N independent samples, `Var_q(f V A / q) / N`,
    /// and 0 where the guide is exact and x sees every light it faces.
    pub(super) fn triangle_direct_light<R: Rng + ?Sized>(
        &self,
        meshes: &Meshes,
        x: Surface,
        samples: usize,
        rays: &mut u64,
        rng: &mut R,
    ) -> Vec3 {
        let lights = meshes.lights();
        let triangles = &meshes.triangles()[..lights];
        let guide: Vec<f64> = (0..lights)
            .map(|i| {
                let y = LightPoint {
                    light: i,
                    point: triangles[i].centroid(),
                };
                luminance(self.triangle_unshadowed(meshes, x, &y)) * triangles[i].area
            })
            .collect();
        let total: f64 = guide.iter().sum();
        let guided = if total > 0.0 { 1.0 - DEFENSIVE } else { 0.0 };
        let q = |i: usize| {
            let guided_part = if total > 0.0 {
                guided * guide[i] / total
            } else {
                0.0
            };
            guided_part + (1.0 - guided) * self.source.probability(i)
        };
        let mut cumulative = Vec::with_capacity(lights);
        let mut sum = 0.0;
        for i in 0..lights {
            sum += q(i);
            cumulative.push(sum);
        }
        let n = samples.max(1);
        let mut light = [0.0; 3];
        for k in 0..n {
            let u = (k as f64 + rng.random::<f64>()) / n as f64 * sum;
            let i = cumulative.partition_point(|&c| c <= u).min(lights - 1);
            let q = q(i) / sum;
            let point = triangles[i].sample([rng.random::<f64>(), rng.random::<f64>()]);
            let y = LightPoint { light: i, point };
            let f = self.triangle_unshadowed(meshes, x, &y);
            if luminance(f) > 0.0 && self.visible(x, &y, rays) {
                light = add(light, scale(f, triangles[i].area / q));
            }
        }
        scale(light, 1.0 / n as f64)
    }
}
