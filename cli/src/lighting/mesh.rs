//! Triangle meshes: the triangles of a scene, occluders and lights, with
//! ray intersection through a BVH.

use std::ops::Range;

use super::bvh::{Aabb, Bvh};
use super::{Vec3, add, cross, dot, scale, sub};

/// How far outside a triangle's edges, in barycentric coordinates, a ray
/// still hits it: rounding in `u` and `v` is of order 1e-16, so that a
/// ray through an edge or a vertex shared by two triangles hits at least
/// one of them (no ray leaks between the triangles of a mesh), while the
/// triangle grows by a relative 1e-12, far below any image's resolution.
const EDGE_SLACK: f64 = 1e-12;

/// The nearest distance at which a ray hits anything, in scene units, as
/// for the spheres ([`first_hit`](super::light::first_hit)): a ray leaving
/// a point of a triangle (its own triangle skipped) must not hit a
/// neighbour through the shared edge it starts on. The origin lies within
/// about 1e-15 of the neighbour's plane (rounding of coordinates below
/// 10), so that such a hit is at t ≈ 1e-15 / |cos|, below 1e-9 unless
/// the ray is within 1e-6 of grazing the neighbour.
pub(crate) const T_MIN: f64 = 1e-9;

/// A triangle, with what intersection and sampling need.
///
/// # Algorithm
///
/// Intersection by Möller and Trumbore (1997): `origin + t·dir = v0 +
/// u·e1 + v·e2` solved by Cramer's rule with `p = dir × e2`, `det = e1 ·
/// p`, `u = (s · p)/det`, `v = (dir · (s × e1))/det`, `t = (e2 · (s ×
/// e1))/det`, `s = origin − v0`; a hit needs `u, v ≥ −1e-12`, `u + v ≤ 1
/// + 1e-12` (see `EDGE_SLACK`: no leaks through shared edges) and
/// `t > 1e-9`. Uniform points by the square-root parametrisation of the
/// barycentric coordinates ([`sample`](Self::sample)).
///
/// # Performance
///
/// 104 bytes. A hit test is two cross products and four dot products;
/// a point takes two uniforms, given.
///
/// # Example
///
/// ```
/// use ris_cli::lighting::Triangle;
///
/// let t = Triangle::new([[0.0, 0.0, 1.0], [2.0, 0.0, 1.0], [0.0, 1.0, 1.0]]).unwrap();
/// assert_eq!((t.area, t.normal), (1.0, [0.0, 0.0, 1.0]));
/// assert_eq!(t.hit([0.5, 0.25, 3.0], [0.0, 0.0, -1.0]), Some(2.0));
/// assert_eq!(t.sample([0.0, 0.5]), [0.0, 0.0, 1.0]);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Triangle {
    /// Its first vertex.
    pub origin: Vec3,
    /// Its edges from the first vertex, `v1 − v0` and `v2 − v0`.
    pub edges: [Vec3; 2],
    /// Its unit normal `(v1 − v0) × (v2 − v0) / |·|`: its front, about
    /// which the vertices turn counter-clockwise (Mitsuba's face normal).
    pub normal: Vec3,
    /// Its area.
    pub area: f64,
}

impl Triangle {
    /// The triangle of vertices `v`; `None` when it has no area (or a
    /// vertex is not finite).
    pub fn new(v: [Vec3; 3]) -> Option<Triangle> {
        let edges = [sub(v[1], v[0]), sub(v[2], v[0])];
        let n = cross(edges[0], edges[1]);
        let length = dot(n, n).sqrt();
        if !(length > 0.0 && length.is_finite()) {
            return None;
        }
        Some(Triangle {
            origin: v[0],
            edges,
            normal: scale(n, 1.0 / length),
            area: 0.5 * length,
        })
    }

    /// Its three vertices.
    pub fn vertices(&self) -> [Vec3; 3] {
        [
            self.origin,
            add(self.origin, self.edges[0]),
            add(self.origin, self.edges[1]),
        ]
    }

    fn bounds(&self) -> Aabb {
        Aabb::of(&self.vertices())
    }

    /// The distance `t > T_MIN` along the ray `origin + t·dir` at which it
    /// meets the triangle, from either side: Möller and Trumbore (1997),
    /// solving `origin + t·dir = v0 + u·e1 + v·e2` by Cramer's rule, with
    /// `u, v ≥ −ε`, `u + v ≤ 1 + ε` for ε = 1e-12 (see `EDGE_SLACK`).
    /// A ray in the triangle's plane (determinant 0) misses it.
    #[inline]
    pub fn hit(&self, origin: Vec3, dir: Vec3) -> Option<f64> {
        let [e1, e2] = self.edges;
        let p = cross(dir, e2);
        let det = dot(e1, p);
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        let inverse = 1.0 / det;
        let s = sub(origin, self.origin);
        let u = dot(s, p) * inverse;
        if !(-EDGE_SLACK..=1.0 + EDGE_SLACK).contains(&u) {
            return None;
        }
        let q = cross(s, e1);
        let v = dot(dir, q) * inverse;
        if !(v >= -EDGE_SLACK && u + v <= 1.0 + EDGE_SLACK) {
            return None;
        }
        let t = dot(e2, q) * inverse;
        (t > T_MIN).then_some(t)
    }

    /// The point `v0 + b1 e1 + b2 e2` with `b1 = √u0 (1 − u1)` and
    /// `b2 = √u0 u1` for `u` in [0, 1)², uniform in area (the square-root
    /// parametrisation; pbrt-v4, `SampleUniformTriangle`).
    pub fn sample(&self, u: [f64; 2]) -> Vec3 {
        let r = u[0].sqrt();
        let (b1, b2) = (r * (1.0 - u[1]), r * u[1]);
        add(
            self.origin,
            add(scale(self.edges[0], b1), scale(self.edges[1], b2)),
        )
    }

    /// The centroid.
    pub fn centroid(&self) -> Vec3 {
        add(
            self.origin,
            scale(add(self.edges[0], self.edges[1]), 1.0 / 3.0),
        )
    }
}

/// The triangles of a scene, the emitting ones first: triangle `i` is
/// triangle light `i` for `i < lights()`, with its radiance; the others
/// are diffuse occluders of the scene's albedo. They keep the meshes
/// they came in ([`shapes`](Self::shapes)), for writing them out.
///
/// # Algorithm
///
/// One bounding volume hierarchy (binned surface-area heuristic, 16
/// bins, leaves of at most 4, `cli/src/lighting/bvh.rs`; Wald 2007) over
/// every triangle's box, padded by 1e-9 of its size (the edge slack lets
/// a hit lie just outside the triangle), so that camera rays find the
/// nearest triangle and shadow rays any blocker, and the triangle
/// intersection of [`Triangle::hit`].
///
/// # Performance
///
/// 104 bytes per triangle (24 more for a light's radiance) and its share
/// of the BVH, at most two nodes of 56 bytes and an index of 4; a ray visits
/// O(log n) nodes. No random numbers.
///
/// # Example
///
/// ```
/// use ris_cli::lighting::{Meshes, Triangle};
///
/// let t = Triangle::new([[0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [0.0, 1.0, 1.0]]).unwrap();
/// let meshes = Meshes::new(vec![(vec![t], [2.0; 3])], Vec::new());
/// assert_eq!(meshes.lights(), 1);
/// // Straight down onto the light, from z = 3.
/// let hit = meshes.nearest([0.2, 0.2, 3.0], [0.0, 0.0, -1.0], f64::INFINITY, |_| true);
/// assert_eq!(hit, Some((0, 2.0)));
/// ```
#[derive(Debug, Clone)]
pub struct Meshes {
    triangles: Vec<Triangle>,
    radiance: Vec<Vec3>,
    shapes: Vec<(Range<usize>, Option<Vec3>)>,
    bvh: Bvh,
}

impl Meshes {
    /// The meshes `lights` (each its triangles and their radiance,
    /// emitted on their fronts) and `occluders`.
    pub fn new(lights: Vec<(Vec<Triangle>, Vec3)>, occluders: Vec<Vec<Triangle>>) -> Meshes {
        let (mut triangles, mut radiance, mut shapes) = (Vec::new(), Vec::new(), Vec::new());
        for (mesh, l) in lights {
            shapes.push((triangles.len()..triangles.len() + mesh.len(), Some(l)));
            radiance.extend(std::iter::repeat_n(l, mesh.len()));
            triangles.extend(mesh);
        }
        for mesh in occluders {
            shapes.push((triangles.len()..triangles.len() + mesh.len(), None));
            triangles.extend(mesh);
        }
        let bounds: Vec<Aabb> = triangles
            .iter()
            .map(|t| {
                let b = t.bounds();
                let size = (0..3).map(|a| b.max[a] - b.min[a]).fold(0.0, f64::max);
                b.padded(1e-9 * size)
            })
            .collect();
        Meshes {
            bvh: Bvh::build(&bounds),
            triangles,
            radiance,
            shapes,
        }
    }

    /// The meshes, in order: the range of each one's triangles in
    /// [`triangles`](Self::triangles) and its radiance, if it emits.
    pub fn shapes(&self) -> &[(Range<usize>, Option<Vec3>)] {
        &self.shapes
    }

    /// The same meshes with each emitting mesh k moved by `offset(k)`
    /// (the occluders stay), and a new BVH.
    pub fn with_lights_moved(&self, offset: impl Fn(usize) -> Vec3) -> Meshes {
        let mut lights = Vec::new();
        let mut occluders = Vec::new();
        for (k, (range, radiance)) in self.shapes.iter().enumerate() {
            let triangles = &self.triangles[range.clone()];
            match radiance {
                Some(l) => {
                    let step = offset(k);
                    let moved = triangles
                        .iter()
                        .map(|t| Triangle {
                            origin: add(t.origin, step),
                            ..*t
                        })
                        .collect();
                    lights.push((moved, *l));
                }
                None => occluders.push(triangles.to_vec()),
            }
        }
        Meshes::new(lights, occluders)
    }

    /// Every triangle, the lights first.
    pub fn triangles(&self) -> &[Triangle] {
        &self.triangles
    }

    /// The number of triangle lights.
    pub fn lights(&self) -> usize {
        self.radiance.len()
    }

    /// The radiance of triangle light `i` on its front, RGB.
    pub fn radiance(&self, i: usize) -> Vec3 {
        self.radiance[i]
    }

    /// The nearest triangle the ray `origin + t·dir` meets at `T_MIN < t
    /// < t_max` among those `keep` accepts, with its distance.
    pub fn nearest(
        &self,
        origin: Vec3,
        dir: Vec3,
        t_max: f64,
        keep: impl Fn(usize) -> bool,
    ) -> Option<(usize, f64)> {
        let mut best = None;
        self.bvh.traverse(origin, dir, t_max, |i, t_max| {
            if keep(i)
                && let Some(t) = self.triangles[i].hit(origin, dir)
                && t < *t_max
            {
                *t_max = t;
                best = Some((i, t));
            }
            false
        });
        best
    }

    /// Whether any triangle but `skip` (two indices, or `usize::MAX`)
    /// meets the ray `origin + t·dir` at `T_MIN < t < t_max`.
    pub fn blocks(&self, origin: Vec3, dir: Vec3, t_max: f64, skip: [usize; 2]) -> bool {
        let mut hit = false;
        self.bvh.traverse(origin, dir, t_max, |i, t_max| {
            hit = !skip.contains(&i)
                && self.triangles[i]
                    .hit(origin, dir)
                    .is_some_and(|t| t < *t_max);
            hit
        });
        hit
    }

    /// The nodes a ray visits on its way to the nearest hit.
    #[cfg(test)]
    fn visits(&self, origin: Vec3, dir: Vec3) -> usize {
        self.bvh.traverse(origin, dir, f64::INFINITY, |i, t_max| {
            if let Some(t) = self.triangles[i].hit(origin, dir)
                && t < *t_max
            {
                *t_max = t;
            }
            false
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lighting::normalize;
    use rand::{RngExt, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

    /// `n` triangles of edges up to `size` spread over [−5, 5]³.
    fn random_triangles(n: usize, size: f64, rng: &mut Xoshiro256PlusPlus) -> Vec<Triangle> {
        let mut out = Vec::new();
        while out.len() < n {
            let c: Vec3 = [0; 3].map(|_| rng.random_range(-5.0..5.0));
            let v = [0; 3].map(|_| add(c, [0; 3].map(|_| rng.random_range(-size..size))));
            out.extend(Triangle::new(v));
        }
        out
    }

    fn random_ray(rng: &mut Xoshiro256PlusPlus) -> (Vec3, Vec3) {
        let origin = [0; 3].map(|_| rng.random_range(-8.0..8.0));
        let dir = normalize([0; 3].map(|_| rng.random_range(-1.0..1.0)));
        (origin, dir)
    }

    /// The nearest hit and the any-hit answer through the BVH equal those
    /// of a loop over every triangle, on 20 000 seeded random rays against
    /// 3 000 random triangles (the same triangle and the same distance to
    /// the bit); 6 320 of the rays hit (more than 5 000 must), so that the
    /// check is not empty.
    #[test]
    fn the_bvh_finds_what_brute_force_finds() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
        let triangles = random_triangles(3000, 0.8, &mut rng);
        let lights = vec![(triangles[..100].to_vec(), [1.0; 3])];
        let meshes = Meshes::new(lights, vec![triangles[100..].to_vec()]);
        let all = meshes.triangles();
        let mut hits = 0;
        for k in 0..20_000 {
            let (o, d) = random_ray(&mut rng);
            let t_max = if k % 2 == 0 { f64::INFINITY } else { 4.0 };
            let brute = all
                .iter()
                .enumerate()
                .filter_map(|(i, t)| t.hit(o, d).filter(|&t| t < t_max).map(|t| (i, t)))
                .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
            let found = meshes.nearest(o, d, t_max, |_| true);
            assert_eq!(found.map(|f| f.1), brute.map(|b| b.1), "ray {k}");
            hits += usize::from(brute.is_some());
            assert_eq!(meshes.blocks(o, d, t_max, [usize::MAX; 2]), brute.is_some());
            // Skipping the nearest leaves the next one, or nothing.
            if let Some((i, _)) = brute {
                let other = all
                    .iter()
                    .enumerate()
                    .any(|(j, t)| j != i && t.hit(o, d).is_some_and(|t| t < t_max));
                assert_eq!(meshes.blocks(o, d, t_max, [i, usize::MAX]), other);
            }
            // Only the lights, when asked.
            let light = all[..100]
                .iter()
                .filter_map(|t| t.hit(o, d).filter(|&t| t < t_max))
                .min_by(f64::total_cmp);
            let found = meshes.nearest(o, d, t_max, |i| i < meshes.lights());
            assert_eq!(found.map(|f| f.1), light, "ray {k}");
        }
        assert!(hits > 5_000, "{hits}");
    }

    /// Rays through the shared edge and the shared vertex of a fan of
    /// triangles (a hexagon cut into six) never leak: every ray aimed at
    /// the hexagon's inside hits it.
    #[test]
    fn rays_do_not_leak_through_shared_edges() {
        let corners: Vec<Vec3> = (0..6)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / 6.0 + 0.1;
                [a.cos(), a.sin(), 0.3]
            })
            .collect();
        let centre = [0.0, 0.0, 0.3];
        let fan: Vec<Triangle> = (0..6)
            .map(|k| Triangle::new([centre, corners[k], corners[(k + 1) % 6]]).unwrap())
            .collect();
        let meshes = Meshes::new(Vec::new(), vec![fan]);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        for corner in &corners {
            // Points on the spokes and at the centre, seen from anywhere above.
            for s in [0.0, 0.25, 0.5, 0.9] {
                let target = add(centre, scale(sub(*corner, centre), s));
                let origin = [
                    rng.random_range(-3.0..3.0),
                    rng.random_range(-3.0..3.0),
                    rng.random_range(1.0..4.0),
                ];
                let dir = normalize(sub(target, origin));
                assert!(
                    meshes
                        .nearest(origin, dir, f64::INFINITY, |_| true)
                        .is_some()
                );
            }
        }
    }

    /// A ray meets a triangle where Möller–Trumbore says, on its plane and
    /// inside it, from the front and from the back; samples lie inside
    /// the triangle, and their mean is its centroid.
    #[test]
    fn hits_and_samples_lie_on_the_triangle() {
        let t = Triangle::new([[0.0, 0.0, 1.0], [2.0, 0.0, 1.0], [0.0, 1.0, 1.0]]).unwrap();
        assert_eq!(t.normal, [0.0, 0.0, 1.0]);
        assert_eq!(t.area, 1.0);
        assert_eq!(t.hit([0.5, 0.25, 3.0], [0.0, 0.0, -1.0]), Some(2.0));
        assert_eq!(t.hit([0.5, 0.25, -1.0], [0.0, 0.0, 1.0]), Some(2.0));
        assert_eq!(t.hit([1.5, 0.5, 3.0], [0.0, 0.0, -1.0]), None);
        assert_eq!(t.hit([0.5, 0.25, 3.0], [1.0, 0.0, 0.0]), None);
        assert!(Triangle::new([[0.0; 3], [1.0, 1.0, 1.0], [2.0, 2.0, 2.0]]).is_none());
        let mut mean = [0.0; 3];
        let n = 256;
        for i in 0..n {
            for j in 0..n {
                let y = t.sample([(i as f64 + 0.5) / n as f64, (j as f64 + 0.5) / n as f64]);
                assert!(y[0] >= 0.0 && y[1] >= 0.0 && y[0] / 2.0 + y[1] <= 1.0 + 1e-12);
                mean = add(mean, scale(y, 1.0 / (n * n) as f64));
            }
        }
        let c = t.centroid();
        assert!(dot(sub(mean, c), sub(mean, c)) < 1e-8, "{mean:?} vs {c:?}");
    }

    /// A ray visits O(log n) nodes: over 2 000 random rays into 16 384
    /// small triangles, the mean is below 10 log₂ n = 140 nodes (measured:
    /// about 40), where a loop visits all 16 384.
    #[test]
    fn rays_visit_few_nodes() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
        let meshes = Meshes::new(Vec::new(), vec![random_triangles(16_384, 0.2, &mut rng)]);
        let total: usize = (0..2000)
            .map(|_| {
                let (o, d) = random_ray(&mut rng);
                meshes.visits(o, d)
            })
            .sum();
        let mean = total as f64 / 2000.0;
        eprintln!("mean nodes visited: {mean}");
        assert!(mean < 140.0, "{mean}");
    }
}
