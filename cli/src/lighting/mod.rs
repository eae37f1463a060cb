//! Direct lighting from many lights: a small demonstration scene for RIS
//! in a renderer.
//!
//! - [`Scene`]: a ground plane, sphere occluders and L lights, points or
//!   small emitting spheres, and what the camera sees of them
//!   ([`Seen`]): a [`Surface`] to shade, a light, or nothing;
//! - [`Meshes`] of [`Triangle`]s: occluders, and emitting triangles as
//!   lights ([`Scene::with_mesh_lights`]), met through a BVH;
//! - [`Method`]: how a pixel estimates its direct light (light sampling,
//!   RIS, RIS with K draws, spatial reuse, light + BSDF candidates under
//!   MIS), and [`Scene::render`] (with a [`Progress`] report, or without);
//! - [`Frames`] and [`Scene::at_frame`]: several frames, with lights that
//!   move, for temporal reuse ([`Reuse`]), and visibility reuse
//!   ([`Visibility`]);
//! - [`ShadingPoint`]: one pixel's lighting as a [`Problem`](ris::Problem)
//!   and as [`Sources`](ris::mis::Sources), for the tuner and the estimators.

mod boiling;
mod bvh;
mod camera;
mod combine;
mod emissive;
mod image;
mod light;
mod mesh;
mod mesh_scene;
mod motion;
mod passes;
mod permutation;
mod point;
mod presample;
mod profile;
mod render;
mod reuse;
mod scene;
mod visibility;

pub use boiling::{BOILING_TILE, boiling_multiplier};
pub use camera::{Camera, Seen, Surface};
pub use image::Image;
pub use light::{Light, LightPoint};
pub use mesh::{Meshes, Triangle};
pub use permutation::permuted;
pub use point::ShadingPoint;
pub use presample::{
    MAX_PRESAMPLE_TILE_SIZE, MAX_PRESAMPLE_TILES, MAX_PRESAMPLED, PRESAMPLE_GROUP, Presample,
};
pub use profile::{Cost, Profile};
pub use render::Method;
pub use reuse::{Frames, Kept, Reuse};
pub use scene::{Scene, Sphere};
pub use visibility::Visibility;

/// How a render reports its progress: `progress(rows, total)` each time
/// `rows` more rows of pixels are done, of `total` in the whole render (a
/// reuse render counts each pass's rows). It is called from rayon's
/// threads, in any order.
pub type Progress<'a> = &'a (dyn Fn(u64, u64) + Sync);

/// A 3-vector: a point, a direction or an RGB colour.
pub type Vec3 = [f64; 3];

pub(crate) fn sub(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

pub(crate) fn dot(a: Vec3, b: Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

pub(crate) fn scale(a: Vec3, s: f64) -> Vec3 {
    [a[0] * s, a[1] * s, a[2] * s]
}

pub(crate) fn add(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// `a × b`.
pub(crate) fn cross(a: Vec3, b: Vec3) -> Vec3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

pub(crate) fn normalize(a: Vec3) -> Vec3 {
    scale(a, 1.0 / dot(a, a).sqrt())
}

/// Rec. 709 luminance, the scalar target of RIS.
pub fn luminance(c: Vec3) -> f64 {
    0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]
}
