//! The built-in scene of emissive meshes: tessellated light bulbs over
//! the ground and a tessellated occluder.

use std::f64::consts::{PI, TAU};

use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

use super::{Camera, Meshes, Scene, Triangle, Vec3, add, dot, luminance, scale, sub};

/// Emissive bulbs in the scene.
const BULBS: usize = 8;
/// The occluding torus: its centre, its radius to the tube's centre, and
/// the tube's radius (it rests on the ground, z = 0).
const TORUS: (Vec3, f64, f64) = ([0.3, 0.5, 0.45], 1.3, 0.45);
/// The torus's segments around and across.
const TORUS_SEGMENTS: (usize, usize) = (48, 24);

impl Scene {
    /// The emissive-mesh scene with at least `triangles` emitting
    /// triangles placed by `seed`: eight tessellated spheres (light
    /// bulbs) of seeded places, radii (0.15 to 0.35), colours and
    /// radiance (spanning two decades in luminance), floating between
    /// z = 1.4 and 2.8 (above the torus, whose top is at 0.9), each a mesh of `⌈triangles / 8⌉` triangles or a
    /// few more, emitting outwards; a tessellated torus (2 304 triangles)
    /// resting on the ground as the occluder; the ground and the camera
    /// of [`Scene::new`], and its albedo. No spheres. Every triangle of a
    /// bulb is a light ([`Scene::light_count`]), drawn by light sampling
    /// in proportion to its power `π A L`. The bulbs move between frames
    /// as the lights of [`Scene::new`] do ([`Scene::at_frame`]), each
    /// whole; the torus stays.
    ///
    /// # Example
    ///
    /// ```
    /// use ris_cli::lighting::{Method, Scene};
    ///
    /// let scene = Scene::with_mesh_lights(200, 1);
    /// assert!(scene.light_count() >= 200);
    /// let image = scene.render(Method::Ris { candidates: 4 }, 8, 8, 1, 2);
    /// assert!(image.pixels.iter().flatten().all(|c| c.is_finite() && *c >= 0.0));
    /// ```
    pub fn with_mesh_lights(triangles: usize, seed: u64) -> Scene {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let per_bulb = triangles.div_ceil(BULBS).max(8);
        // A UV sphere of s slices and t stacks has 2 s (t − 1) triangles;
        // t ≈ √(n/4) + 1 and s ≈ 2 t keep its cells near square.
        let stacks = ((per_bulb as f64 / 4.0).sqrt().ceil() as usize + 1).max(2);
        let slices = per_bulb.div_ceil(2 * (stacks - 1)).max(3);
        let mut bulbs: Vec<(Vec3, f64)> = Vec::new();
        let mut lights = Vec::new();
        while bulbs.len() < BULBS {
            let centre = [
                rng.random_range(-4.0..4.0),
                rng.random_range(-3.0..4.0),
                rng.random_range(1.4..2.8),
            ];
            let radius = rng.random_range(0.15..0.35);
            let hue: Vec3 = [0; 3].map(|_| rng.random_range(0.2..1.0));
            let level = 10f64.powf(rng.random_range(0.5..2.5));
            let apart = bulbs.iter().all(|&(c, r)| {
                let d = sub(c, centre);
                dot(d, d).sqrt() > r + radius + 0.2
            });
            if !apart {
                continue;
            }
            bulbs.push((centre, radius));
            let radiance = scale(hue, level / luminance(hue));
            lights.push((uv_sphere(centre, radius, slices, stacks), radiance));
        }
        let torus = torus(TORUS.0, TORUS.1, TORUS.2, TORUS_SEGMENTS);
        let meshes = Meshes::new(lights, vec![torus]);
        Scene::from_parts(Vec::new(), Vec::new(), Some(meshes), 0.8, Camera::default())
            .expect("the bulbs' powers are positive")
    }
}

/// `triangle` with its vertices turned, if need be, so that its front
/// faces away from `inside`.
fn outward(v: [Vec3; 3], inside: Vec3) -> Option<Triangle> {
    let t = Triangle::new(v)?;
    if dot(t.normal, sub(t.centroid(), inside)) > 0.0 {
        Some(t)
    } else {
        Triangle::new([v[0], v[2], v[1]])
    }
}

/// A sphere of `slices × stacks` cells, each cell two triangles but at
/// the poles, one: `2 slices (stacks − 1)` triangles, fronts outwards.
fn uv_sphere(centre: Vec3, radius: f64, slices: usize, stacks: usize) -> Vec<Triangle> {
    let at = |i: usize, j: usize| {
        let (theta, phi) = (
            PI * j as f64 / stacks as f64,
            TAU * i as f64 / slices as f64,
        );
        add(
            centre,
            scale(
                [
                    theta.sin() * phi.cos(),
                    theta.sin() * phi.sin(),
                    theta.cos(),
                ],
                radius,
            ),
        )
    };
    let mut out = Vec::new();
    for j in 0..stacks {
        for i in 0..slices {
            let (a, b) = (at(i, j), at(i + 1, j));
            let (c, d) = (at(i, j + 1), at(i + 1, j + 1));
            if j > 0 {
                out.extend(outward([a, b, d], centre));
            }
            if j + 1 < stacks {
                out.extend(outward([a, d, c], centre));
            }
        }
    }
    out
}

/// A torus about the vertical axis through `centre`, of `segments`
/// (around, across) cells of two triangles each, fronts outwards.
fn torus(centre: Vec3, big: f64, small: f64, (around, across): (usize, usize)) -> Vec<Triangle> {
    let ring = |i: usize| {
        let phi = TAU * i as f64 / around as f64;
        [phi.cos(), phi.sin(), 0.0]
    };
    let at = |i: usize, j: usize| {
        let theta = TAU * j as f64 / across as f64;
        let r = ring(i);
        let out = add(scale(r, theta.cos()), [0.0, 0.0, theta.sin()]);
        add(add(centre, scale(r, big)), scale(out, small))
    };
    let mut out = Vec::new();
    for i in 0..around {
        for j in 0..across {
            // The tube's axis at the cell's middle is its inside.
            let mid = add(centre, scale(ring(i), big));
            let mid = add(mid, scale(sub(ring(i + 1), ring(i)), 0.5 * big));
            let (a, b) = (at(i, j), at(i + 1, j));
            let (c, d) = (at(i, j + 1), at(i + 1, j + 1));
            out.extend(outward([a, b, d], mid));
            out.extend(outward([a, d, c], mid));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The bulbs hold at least the triangles asked for, every one of them
    /// facing out of its bulb; the torus is closed and faces out; the
    /// torus rests on the ground and the bulbs float above it.
    #[test]
    fn the_meshes_are_what_they_say() {
        for asked in [100, 10_000] {
            let scene = Scene::with_mesh_lights(asked, 3);
            let meshes = scene.meshes().unwrap();
            assert!(scene.light_count() >= asked, "{}", scene.light_count());
            assert!(
                scene.light_count() < asked + 8 * 64,
                "{}",
                scene.light_count()
            );
            for (range, radiance) in meshes.shapes() {
                let tris = &meshes.triangles()[range.clone()];
                let area: f64 = tris.iter().map(|t| t.area).sum();
                match radiance {
                    Some(_) => {
                        // A UV sphere's area is below 4πr², and near it.
                        let c = tris.iter().fold([0.0; 3], |s, t| add(s, t.centroid()));
                        let c = scale(c, 1.0 / tris.len() as f64);
                        let r = dot(sub(tris[0].origin, c), sub(tris[0].origin, c)).sqrt();
                        let sphere = 4.0 * PI * r * r;
                        assert!(area < sphere, "{area} vs {sphere}");
                        assert!(asked < 10_000 || area > 0.99 * sphere, "{area} vs {sphere}");
                        for t in tris {
                            assert!(dot(t.normal, sub(t.centroid(), c)) > 0.0);
                            assert!(t.vertices().iter().all(|v| v[2] > 1.0));
                        }
                    }
                    None => {
                        assert_eq!(tris.len(), 2 * 48 * 24);
                        let (_, big, small) = TORUS;
                        let exact = 4.0 * PI * PI * big * small;
                        assert!(area < exact && area > 0.99 * exact, "{area} vs {exact}");
                        let lowest = tris
                            .iter()
                            .flat_map(|t| t.vertices())
                            .map(|v| v[2])
                            .fold(f64::INFINITY, f64::min);
                        assert!(lowest.abs() < 1e-12, "{lowest}");
                    }
                }
            }
        }
    }
}
