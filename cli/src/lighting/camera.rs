//! The camera and what its primary rays see: the ground, the occluders
//! and the spherical lights, nearest hit first.

use super::light::first_hit;
use super::{Scene, Vec3, add, cross, dot, normalize, scale, sub};

/// The built-in camera: a pinhole at `EYE` looking at the origin.
const EYE: Vec3 = [0.0, -7.0, 5.0];
/// Half the built-in camera's vertical field of view's tangent.
const HALF_FOV_TAN: f64 = 0.45;

/// A pinhole camera: its eye, an orthonormal frame (forward, right, up)
/// and the tangent of half its vertical field of view. The image's x runs
/// along `right`, its y down along `−up`, and a film point (fx, fy) of a
/// `w × h` image, in pixels from the top left corner, looks along
/// `forward + sx·right + sy·up` with `sx = (2fx/w − 1) · t · w/h` and
/// `sy = (1 − 2fy/h) · t`, `t` = `half_fov_tan`.
///
/// The default is the demo's camera: at (0, −7, 5), looking at the
/// origin, with the up of `+z`, and `t` = 0.45.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// The pinhole.
    pub eye: Vec3,
    /// The unit viewing direction.
    pub forward: Vec3,
    /// The unit direction of the image's +x.
    pub right: Vec3,
    /// The unit direction of the image's up (−y).
    pub up: Vec3,
    /// `tan(fov_y / 2)`, for the vertical field of view `fov_y`.
    pub half_fov_tan: f64,
}

impl Default for Camera {
    /// The demo's camera, its frame written out (forward towards the
    /// origin, right along +x) so that its rays are the same to the last
    /// bit as before the camera could be set; it is
    /// `look_at(EYE, origin, +z)` to rounding.
    fn default() -> Camera {
        let forward = scale(sub([0.0; 3], EYE), 1.0 / dot(EYE, EYE).sqrt());
        Camera {
            eye: EYE,
            forward,
            right: [1.0, 0.0, 0.0],
            up: [0.0, -forward[2], forward[1]],
            half_fov_tan: HALF_FOV_TAN,
        }
    }
}

impl Camera {
    /// The camera at `eye` looking at `target`, `up` giving the image's up
    /// (Mitsuba's `lookat`: `forward = (target − eye)/|·|`,
    /// `left = up × forward` normalised, `up' = forward × left`,
    /// `right = −left`), with `tan(fov_y / 2) = half_fov_tan`; `None`
    /// when `target` is the eye, `up` is parallel to the view, or the
    /// tangent is not positive and finite.
    pub fn look_at(eye: Vec3, target: Vec3, up: Vec3, half_fov_tan: f64) -> Option<Camera> {
        let forward = sub(target, eye);
        let left = cross(up, forward);
        let ok = |v: Vec3| dot(v, v) > 0.0 && dot(v, v).is_finite();
        if !(ok(forward) && ok(left) && half_fov_tan > 0.0 && half_fov_tan.is_finite()) {
            return None;
        }
        let forward = normalize(forward);
        let left = normalize(left);
        Some(Camera {
            eye,
            forward,
            right: scale(left, -1.0),
            up: cross(forward, left),
            half_fov_tan,
        })
    }

    /// The unit direction through film point (fx, fy) of a `width ×
    /// height` image (see the type's docs).
    pub fn direction(&self, (fx, fy): (f64, f64), width: usize, height: usize) -> Vec3 {
        let aspect = width as f64 / height as f64;
        let sx = (fx / width as f64 * 2.0 - 1.0) * self.half_fov_tan * aspect;
        let sy = (1.0 - fy / height as f64 * 2.0) * self.half_fov_tan;
        normalize(add(
            add(self.forward, scale(self.right, sx)),
            scale(self.up, sy),
        ))
    }
}

/// A Lambertian point the camera sees, where the estimators shade: on the
/// ground or on an occluder, with its normal, which gives every cosine at
/// the point, `cos θ_x = n · (y − x) / |y − x|`.
///
/// It records the occluder it lies on so that its own shadow rays ignore
/// that sphere: a ray leaving a sphere through its surface towards
/// `n · dir > 0` never meets it again (a line crosses a sphere in one
/// interval), and towards `n · dir ≤ 0` the integrand is 0 anyway. That
/// is exact, with no epsilon to fit to the scene's scale, where an offset
/// origin would be an approximation that rounding can still defeat.
/// (Without it the sphere's entering root would be ≤ 0 for such a ray,
/// below the `1e-9` a hit needs, but for rounding at grazing angles; the
/// tests cannot tell the two apart, the skip states the intent.) On a
/// mesh it records its triangle, which its shadow rays skip likewise: a
/// ray leaving a plane does not meet it again.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Surface {
    /// The point.
    pub point: Vec3,
    /// The unit outward normal: +z on the ground, `(x − c)/r` on an
    /// occluder of centre c and radius r, the face normal on a triangle.
    pub normal: Vec3,
    /// The occluder the point lies on (its index in
    /// [`Scene::occluders`]), `None` on the ground and on meshes.
    pub occluder: Option<usize>,
    /// The mesh triangle the point lies on (its index in
    /// [`Meshes::triangles`](super::Meshes::triangles)), `None` elsewhere.
    pub triangle: Option<usize>,
}

impl Surface {
    /// The point `point` of the ground plane z = 0, normal +z.
    pub fn ground(point: Vec3) -> Surface {
        Surface {
            point,
            normal: [0.0, 0.0, 1.0],
            occluder: None,
            triangle: None,
        }
    }
}

/// What the camera sees through a pixel's centre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Seen {
    /// The ground or an occluder, shaded by the estimators.
    Surface(Surface),
    /// Spherical light `i`, seen as its radiance `L_i = I_i / (π r²)`,
    /// or the front of triangle light `i`, seen as its radiance
    /// ([`Scene::emitted`]); no shadow ray is traced there. (Point lights
    /// have no area, so that no ray sees them.)
    Light(usize),
    /// Nothing, or the back of a mesh triangle: black. (A triangle
    /// reflects and emits on its front only, as Mitsuba's `diffuse` BSDF
    /// and `area` emitter do.)
    Nothing,
}

impl Seen {
    /// The surface, if that is what the pixel sees.
    pub fn surface(&self) -> Option<Surface> {
        match self {
            Seen::Surface(s) => Some(*s),
            _ => None,
        }
    }
}

impl Scene {
    /// The nearest of the ground, the occluders, the spherical lights and
    /// the mesh triangles on the primary ray through the centre of pixel
    /// (px, py) of a `width × height` image.
    ///
    /// An occluder's point that lies inside a light (where the two
    /// spheres overlap, so that the light hides it from the camera, but
    /// for rounding at the curve where they meet) is reported as the
    /// light: every [`Surface`] lies outside every light, where light
    /// sampling's cone exists.
    pub fn seen(&self, px: usize, py: usize, width: usize, height: usize) -> Seen {
        self.seen_at((px as f64 + 0.5, py as f64 + 0.5), width, height)
    }

    /// What the camera sees through film point (fx, fy) of a `width ×
    /// height` image, in pixels from its top left corner (the centre of
    /// pixel (px, py) is (px + ½, py + ½)): as [`seen`](Self::seen).
    pub fn seen_at(&self, film: (f64, f64), width: usize, height: usize) -> Seen {
        let camera = self.camera();
        let eye = camera.eye;
        let dir = camera.direction(film, width, height);
        // The ground, if the ray goes down towards it from above, as
        // (distance, what).
        let mut nearest = (dir[2] < 0.0 && eye[2] > 0.0).then(|| (-eye[2] / dir[2], Hit::Ground));
        let mut closer = |t: f64, hit: Hit| {
            if nearest.is_none_or(|(best, _)| t < best) {
                nearest = Some((t, hit));
            }
        };
        for (i, s) in self.occluders().iter().enumerate() {
            if let Some(t) = first_hit(eye, dir, s.centre, s.radius) {
                closer(t, Hit::Occluder(i));
            }
        }
        if self.has_area_lights() {
            for (i, l) in self.lights().iter().enumerate() {
                if let Some(t) = l.hit(eye, dir) {
                    closer(t, Hit::Light(i));
                }
            }
        }
        if let Some((i, t)) = self
            .meshes()
            .and_then(|m| m.nearest(eye, dir, f64::INFINITY, |_| true))
        {
            closer(t, Hit::Triangle(i));
        }
        let Some((t, hit)) = nearest else {
            return Seen::Nothing;
        };
        let point = add(eye, scale(dir, t));
        let surface = match hit {
            Hit::Light(i) => return Seen::Light(i),
            Hit::Ground => Surface::ground(point),
            Hit::Occluder(i) => Surface {
                point,
                normal: normalize(sub(point, self.occluders()[i].centre)),
                occluder: Some(i),
                triangle: None,
            },
            Hit::Triangle(i) => {
                let meshes = self.meshes().expect("a triangle was hit");
                let normal = meshes.triangles()[i].normal;
                if !(dot(normal, dir) < 0.0) {
                    return Seen::Nothing;
                }
                if i < meshes.lights() {
                    return Seen::Light(i);
                }
                Surface {
                    point,
                    normal,
                    occluder: None,
                    triangle: Some(i),
                }
            }
        };
        let inside = |centre: Vec3, radius: f64| {
            let to = sub(point, centre);
            dot(to, to) <= radius * radius
        };
        // Point lights contain no point: skip the O(L) test for them.
        let within = self.has_area_lights().then(|| {
            self.lights()
                .iter()
                .position(|l| inside(l.position, l.radius))
        });
        match within.flatten() {
            Some(i) => Seen::Light(i),
            None => Seen::Surface(surface),
        }
    }

    /// The surface seen through the centre of pixel (px, py), or `None`
    /// where the ray meets a light or nothing.
    pub fn shading_point(
        &self,
        px: usize,
        py: usize,
        width: usize,
        height: usize,
    ) -> Option<Surface> {
        self.seen(px, py, width, height).surface()
    }
}

/// What a primary ray meets, before its point is computed.
#[derive(Debug, Clone, Copy)]
enum Hit {
    Ground,
    Occluder(usize),
    Light(usize),
    Triangle(usize),
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_camera_is_its_look_at() {
        // Written out for bit-identical rays, it is Mitsuba's lookat of
        // the eye, the origin and +z to rounding, and its frame is
        // right-handed as a lookat frame is: left × up = forward.
        let camera = Camera::default();
        let look = Camera::look_at(EYE, [0.0; 3], [0.0, 0.0, 1.0], HALF_FOV_TAN).unwrap();
        for (a, b) in [
            (camera.forward, look.forward),
            (camera.right, look.right),
            (camera.up, look.up),
        ] {
            assert!(dot(sub(a, b), sub(a, b)) < 1e-30, "{a:?} vs {b:?}");
        }
        assert_eq!(
            (camera.eye, camera.half_fov_tan),
            (look.eye, look.half_fov_tan)
        );
        let handed = cross(scale(camera.right, -1.0), camera.up);
        assert!(dot(sub(handed, camera.forward), sub(handed, camera.forward)) < 1e-30);
        // The centre of the image looks straight ahead.
        let centre = camera.direction((8.0, 4.0), 16, 8);
        assert!(dot(sub(centre, camera.forward), sub(centre, camera.forward)) < 1e-30);
        assert!(Camera::look_at(EYE, EYE, [0.0, 0.0, 1.0], 0.5).is_none());
        assert!(Camera::look_at(EYE, [0.0; 3], sub([0.0; 3], EYE), 0.5).is_none());
    }

    #[test]
    fn the_default_camera_casts_the_rays_it_always_did() {
        // The primary ray of the camera's constants as it was computed
        // before the camera could be set: the same bits, so that every
        // render of the built-in scene is unchanged.
        let (w, h) = (37, 23);
        for (px, py) in [(0, 0), (36, 22), (18, 11), (5, 17)] {
            let aspect = w as f64 / h as f64;
            let sx = ((px as f64 + 0.5) / w as f64 * 2.0 - 1.0) * HALF_FOV_TAN * aspect;
            let sy = (1.0 - (py as f64 + 0.5) / h as f64 * 2.0) * HALF_FOV_TAN;
            let forward = scale(sub([0.0; 3], EYE), 1.0 / dot(EYE, EYE).sqrt());
            let up = [0.0, -forward[2], forward[1]];
            let old = normalize(add(add(forward, scale([1.0, 0.0, 0.0], sx)), scale(up, sy)));
            let new = Camera::default().direction((px as f64 + 0.5, py as f64 + 0.5), w, h);
            assert_eq!(old.map(f64::to_bits), new.map(f64::to_bits), "{px}, {py}");
        }
    }

    #[test]
    fn occluder_points_lie_on_their_sphere_and_face_the_camera() {
        let scene = Scene::new(4, 2).with_light_radius(0.2);
        let (w, h) = (48, 48);
        let mut on_occluders = 0;
        for py in 0..h {
            for px in 0..w {
                let Some(s) = scene.shading_point(px, py, w, h) else {
                    continue;
                };
                assert!((dot(s.normal, s.normal) - 1.0).abs() < 1e-12);
                // The camera is on the normal's side.
                assert!(dot(s.normal, sub(EYE, s.point)) > 0.0, "{px}, {py}");
                match s.occluder {
                    Some(i) => {
                        on_occluders += 1;
                        let o = scene.occluders()[i];
                        let out = sub(s.point, o.centre);
                        assert!((dot(out, out).sqrt() - o.radius).abs() < 1e-12);
                        // The normal is the sphere's, not the ground's.
                        let n = scale(out, 1.0 / o.radius);
                        assert!(dot(sub(n, s.normal), sub(n, s.normal)) < 1e-20);
                    }
                    None => assert!(s.point[2] == 0.0 || s.point[2].abs() < 1e-12),
                }
            }
        }
        assert!(on_occluders > 0);
    }

    #[test]
    fn a_light_sunk_into_an_occluder_hides_the_points_inside_it() {
        // A light centred on an occluder's surface, facing the camera: half
        // of it lies inside the occluder. The camera sees the rest of it,
        // never a surface point inside it, so that light sampling's cone
        // exists at every surface and every method renders.
        let mut scene = Scene::new(1, 5).with_light_radius(0.25);
        let o = scene.occluders()[2];
        let out = normalize(sub(EYE, o.centre));
        scene.lights[0].position = add(o.centre, scale(out, o.radius));
        let light = scene.lights()[0];
        let (w, h) = (32, 32);
        let mut seen_light = 0;
        for py in 0..h {
            for px in 0..w {
                match scene.seen(px, py, w, h) {
                    Seen::Surface(s) => {
                        let to = sub(s.point, light.position);
                        assert!(dot(to, to) > light.radius * light.radius);
                    }
                    Seen::Light(_) => seen_light += 1,
                    Seen::Nothing => {}
                }
            }
        }
        assert!(seen_light > 0);
        for method in [
            crate::lighting::Method::LightSampling,
            crate::lighting::Method::Mis {
                light_candidates: 2,
                bsdf_candidates: 2,
                weights: ris::mis::MisWeights::Balance,
            },
        ] {
            let image = scene.render(method, w, h, 1, 3);
            assert!(image.pixels.iter().flatten().all(|c| c.is_finite()));
        }
        let reference = scene.reference(w, h);
        assert!(reference.pixels.iter().flatten().all(|c| c.is_finite()));
    }
}
