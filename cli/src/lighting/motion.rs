//! Moving lights: the scene at a later frame.

use std::f64::consts::TAU;

use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

use super::{LightPoint, Scene, Vec3, add, sub};

impl Scene {
    /// The scene at frame `frame` with every light moved along its own
    /// seeded path: a horizontal circle through its place at frame 0, of
    /// radius 0.2 to 0.6 and a period of 16 to 48 frames (so that it moves
    /// 0.03 to 0.24 per frame), at its own height. Colours and powers stay,
    /// so light sampling's table does too. An emitting mesh moves whole,
    /// as a light at its first vertex would (its triangles' areas, and so
    /// the table, stay); the occluding meshes stay. Frame 0 is the scene
    /// itself.
    pub fn at_frame(&self, frame: usize) -> Scene {
        let mut scene = self.clone();
        for light in &mut scene.lights {
            light.position = add(light.position, displacement(light.position, frame));
        }
        if let Some(meshes) = self.triangle_lights() {
            // Each emitting mesh moves as a light at its first vertex does.
            let moved = meshes.with_lights_moved(|k| {
                let first = meshes.triangles()[meshes.shapes()[k].0.start].origin;
                displacement(first, frame)
            });
            scene = scene.with_meshes(moved);
        }
        scene
    }

    /// A point of a light in `previous` moved with its light into this
    /// scene: the shift of temporal reuse, a translation, whose Jacobian
    /// is 1 for points and for areas of a sphere or a triangle alike.
    pub fn follow(&self, previous: &Scene, y: &LightPoint) -> LightPoint {
        let step = match (self.triangle_lights(), previous.triangle_lights()) {
            (Some(now), Some(then)) => sub(
                now.triangles()[y.light].origin,
                then.triangles()[y.light].origin,
            ),
            _ => sub(
                self.lights[y.light].position,
                previous.lights[y.light].position,
            ),
        };
        LightPoint {
            light: y.light,
            point: add(y.point, step),
        }
    }
}

/// How far a light first at `start` has moved by `frame`.
fn displacement(start: Vec3, frame: usize) -> Vec3 {
    // The path is seeded by the light's own starting place, itself seeded
    // by the scene's seed, so that equal scenes move alike.
    let key = start.iter().fold(0x6d6f_7469_6f6e_u64, |h, c| {
        (h ^ c.to_bits()).wrapping_mul(0x0100_0000_01b3)
    });
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(key);
    let radius = rng.random_range(0.2..0.6);
    let period = rng.random_range(16.0..48.0);
    let phase = rng.random_range(0.0..TAU);
    let angle = phase + TAU * frame as f64 / period;
    [
        radius * (angle.cos() - phase.cos()),
        radius * (angle.sin() - phase.sin()),
        0.0,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lighting::dot;

    #[test]
    fn lights_move_a_little_each_frame_and_keep_their_height() {
        let scene = Scene::new(20, 3);
        assert_eq!(scene.at_frame(0).lights(), scene.lights());
        let (one, two) = (scene.at_frame(1), scene.at_frame(2));
        for i in 0..20 {
            let (a, b) = (one.lights()[i].position, two.lights()[i].position);
            let step = sub(b, a);
            let length = dot(step, step).sqrt();
            assert!((0.02..0.25).contains(&length), "{i}: {length}");
            assert_eq!(a[2], scene.lights()[i].position[2]);
            assert_eq!(one.lights()[i].power, scene.lights()[i].power);
        }
        // Following a point carries it by its light's step.
        let y = LightPoint {
            light: 4,
            point: add(one.lights()[4].position, [0.0, 0.0, 0.1]),
        };
        let moved = two.follow(&one, &y);
        assert_eq!(moved.light, 4);
        let off = sub(moved.point, two.lights()[4].position);
        assert!((off[2] - 0.1).abs() < 1e-12 && off[0].abs() < 1e-12);
    }

    #[test]
    fn emitting_meshes_move_whole_and_occluders_stay() {
        let scene = Scene::with_mesh_lights(100, 3);
        let (one, two) = (scene.at_frame(1), scene.at_frame(2));
        let (m1, m2) = (one.meshes().unwrap(), two.meshes().unwrap());
        for (range, radiance) in m1.shapes() {
            let step = sub(
                m2.triangles()[range.start].origin,
                m1.triangles()[range.start].origin,
            );
            let length = dot(step, step).sqrt();
            match radiance {
                Some(_) => assert!((0.02..0.25).contains(&length) && step[2] == 0.0),
                None => assert_eq!(length, 0.0),
            }
            for i in range.clone() {
                let (a, b) = (m1.triangles()[i], m2.triangles()[i]);
                assert_eq!((a.edges, a.normal, a.area), (b.edges, b.normal, b.area));
                let moved = sub(b.origin, a.origin);
                assert!(dot(sub(moved, step), sub(moved, step)) < 1e-24);
            }
        }
        // A point of a triangle light follows its triangle.
        let y = LightPoint {
            light: 5,
            point: m1.triangles()[5].centroid(),
        };
        let moved = two.follow(&one, &y);
        let off = sub(moved.point, m2.triangles()[5].centroid());
        assert!(dot(off, off) < 1e-24 && moved.light == 5);
    }
}
