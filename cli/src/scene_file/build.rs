//! A scene file as the demo's scene: the ground, sphere and mesh
//! occluders, point, spherical or triangle lights and the camera, or an
//! error naming what the demo's geometry does not render yet.

use std::f64::consts::PI;
use std::path::Path;

use super::{ErrorKind, FovAxis, Geometry, SceneFile, SceneFileError, Sensor, Shape, Transform};
use crate::lighting::{
    Camera, Light, Meshes, Scene, Sphere, Triangle, Vec3, add, dot, luminance, scale, sub,
};

/// How far a frame's vectors may be from unit length and orthogonal.
const FRAME_TOLERANCE: f64 = 1e-9;

/// A scene file made ready to render: the demo's scene, the film's size
/// and the sensor's sample count.
#[derive(Debug, Clone)]
pub struct Loaded {
    /// The scene.
    pub scene: Scene,
    /// The film's width and height.
    pub size: (usize, usize),
    /// Samples per pixel.
    pub spp: usize,
}

impl SceneFile {
    /// The demo's scene of this file: the one rectangle that is the ground
    /// (in z = 0, facing +z, covering all the camera sees), the spheres
    /// and meshes without emitters as occluders, and the point emitters,
    /// the emitting spheres or the triangles of the emitting meshes as
    /// lights (a sphere of radiance L and radius r has the intensity `I =
    /// π r² L`; a triangle emits L on its front), with the sensor's
    /// camera, film size and sample count. Triangles without area are
    /// left out: they are never hit and emit nothing.
    ///
    /// # Errors
    ///
    /// [`ErrorKind::NotRendered`] for what the demo's geometry cannot
    /// express yet: a mesh without `face_normals` (Mitsuba would shade it
    /// with vertex normals), a rectangle that is not the ground or an
    /// emitting one, no ground, a reflectance other than one grey shared
    /// by every surface, an emitting sphere or mesh that also reflects
    /// (give it a black diffuse BSDF), lights of different kinds
    /// (points, spheres, meshes) together, a light or the camera on or
    /// below the ground, a camera that sees past the ground's horizon;
    /// [`ErrorKind::Invalid`] for a sensor transform with a scale, a
    /// mirrored one, a mesh none of whose triangles has an area, or no
    /// emitter with power.
    pub fn to_scene(&self) -> Result<Loaded, SceneFileError> {
        let path = self.path.as_path();
        let camera = camera(&self.sensor, path)?;
        let size = (self.sensor.width, self.sensor.height);
        if !(camera.eye[2] > 0.0) {
            return Err(not_rendered(
                path,
                self.sensor.line,
                "<sensor type=\"perspective\">",
                "the camera must be above the ground, z > 0",
            ));
        }
        let corners = ground_corners(&camera, size).ok_or_else(|| {
            not_rendered(
                path,
                self.sensor.line,
                "<sensor type=\"perspective\">",
                "the camera sees past the ground's horizon, where the demo's ground, the plane z = 0, has no edge",
            )
        })?;
        let mut ground = None;
        let (mut occluders, mut lights) = (Vec::new(), Vec::new());
        let (mut mesh_lights, mut mesh_occluders) = (Vec::new(), Vec::new());
        for shape in &self.shapes {
            match (&shape.geometry, shape.radiance) {
                (
                    Geometry::Mesh {
                        triangles,
                        face_normals,
                        ..
                    },
                    radiance,
                ) => {
                    const ELEMENT: &str = "<shape type=\"obj\">";
                    if !face_normals {
                        return Err(not_rendered(
                            path,
                            shape.line,
                            ELEMENT,
                            "a mesh without <boolean name=\"face_normals\" value=\"true\"/>: Mitsuba then shades with interpolated vertex normals, the demo with face normals",
                        ));
                    }
                    // A triangle without area is never hit and emits
                    // nothing, in Mitsuba too: it is left out.
                    let faces: Vec<Triangle> =
                        triangles.iter().filter_map(|&v| Triangle::new(v)).collect();
                    if faces.is_empty() {
                        return Err(invalid(
                            path,
                            shape.line,
                            ELEMENT,
                            "no triangle of the mesh has an area",
                        ));
                    }
                    match radiance {
                        None => {
                            occluders.push((shape, None));
                            mesh_occluders.push(faces);
                        }
                        Some(radiance) => {
                            if shape.reflectance != [0.0; 3] {
                                return Err(not_rendered(
                                    path,
                                    shape.line,
                                    ELEMENT,
                                    "an emitting mesh that also reflects: the demo's lights only emit (give it <bsdf type=\"diffuse\"> with reflectance 0)",
                                ));
                            }
                            if triangles.iter().flatten().any(|v| !(v[2] > 0.0)) {
                                return Err(not_rendered(
                                    path,
                                    shape.line,
                                    ELEMENT,
                                    "an emitting mesh must lie wholly above the ground, z > 0",
                                ));
                            }
                            mesh_lights.push((faces, radiance));
                            // One entry per mesh, for the checks below.
                            lights.push((
                                shape.line,
                                ELEMENT,
                                light([0.0; 3], scale(radiance, PI), f64::NAN),
                            ));
                        }
                    }
                }
                (Geometry::Rectangle { .. }, Some(_)) => {
                    return Err(not_rendered(
                        path,
                        shape.line,
                        "<shape type=\"rectangle\">",
                        "an emitting rectangle: the demo's lights are points, spheres and emitting meshes",
                    ));
                }
                (Geometry::Rectangle { to_world }, None) => {
                    if ground.is_some() || !is_ground(to_world, &corners) {
                        return Err(not_rendered(
                            path,
                            shape.line,
                            "<shape type=\"rectangle\">",
                            "a rectangle other than the one ground (in z = 0, facing +z, covering all the camera sees)",
                        ));
                    }
                    ground = Some(shape);
                }
                (&Geometry::Sphere { centre, radius }, None) => {
                    occluders.push((shape, Some(Sphere { centre, radius })))
                }
                (&Geometry::Sphere { centre, radius }, Some(radiance)) => {
                    const ELEMENT: &str = "<shape type=\"sphere\">";
                    if shape.reflectance != [0.0; 3] {
                        return Err(not_rendered(
                            path,
                            shape.line,
                            ELEMENT,
                            "an emitting sphere that also reflects: the demo's lights only emit (give it <bsdf type=\"diffuse\"> with reflectance 0)",
                        ));
                    }
                    if !(centre[2] > radius) {
                        return Err(not_rendered(
                            path,
                            shape.line,
                            ELEMENT,
                            "a light must lie wholly above the ground, z > 0",
                        ));
                    }
                    lights.push((
                        shape.line,
                        ELEMENT,
                        light(centre, scale(radiance, PI * radius * radius), radius),
                    ));
                }
            }
        }
        for emitter in &self.point_lights {
            const ELEMENT: &str = "<emitter type=\"point\">";
            if !(emitter.position[2] > 0.0) {
                return Err(not_rendered(
                    path,
                    emitter.line,
                    ELEMENT,
                    "a light must lie above the ground, z > 0",
                ));
            }
            lights.push((
                emitter.line,
                ELEMENT,
                light(emitter.position, emitter.intensity, 0.0),
            ));
        }
        let Some(ground) = ground else {
            return Err(not_rendered(
                path,
                self.sensor.line,
                "<scene>",
                "no ground: the demo renders a ground plane, a rectangle in z = 0 facing +z that covers all the camera sees",
            ));
        };
        let albedo = albedo(ground, path)?;
        for (shape, sphere) in &occluders {
            if shape.reflectance != ground.reflectance {
                let why = format!(
                    "the demo shades every surface with one grey albedo, the ground's {albedo}"
                );
                let element = match sphere {
                    Some(_) => "<shape type=\"sphere\">",
                    None => "<shape type=\"obj\">",
                };
                return Err(not_rendered(path, shape.line, element, &why));
            }
        }
        // Kinds of light: point (radius 0), sphere (> 0), mesh (NaN).
        let kind = |l: &Light| {
            if l.radius == 0.0 {
                0
            } else if l.radius > 0.0 {
                1
            } else {
                2
            }
        };
        if let Some(first) = lights.first()
            && let Some(other) = lights.iter().find(|l| kind(&l.2) != kind(&first.2))
        {
            return Err(not_rendered(
                path,
                other.0,
                other.1,
                "lights of different kinds together: the demo's lights are all points, all spheres or all emitting meshes",
            ));
        }
        if let Some((line, element, _)) = lights.iter().find(|l| !(l.2.power > 0.0)) {
            return Err(invalid(
                path,
                *line,
                element,
                "an emitter without power (its radiance or intensity is 0)",
            ));
        }
        if lights.is_empty() {
            return Err(invalid(path, self.sensor.line, "<scene>", "no emitter"));
        }
        let lights = match mesh_lights.is_empty() {
            true => lights.into_iter().map(|l| l.2).collect(),
            false => Vec::new(),
        };
        let spheres = occluders.into_iter().filter_map(|o| o.1).collect();
        let meshes = (!mesh_lights.is_empty() || !mesh_occluders.is_empty())
            .then(|| Meshes::new(mesh_lights, mesh_occluders));
        let scene = Scene::from_parts(lights, spheres, meshes, albedo, camera).map_err(|err| {
            invalid(
                path,
                self.sensor.line,
                "<scene>",
                &format!("the lights' powers: {err}"),
            )
        })?;
        Ok(Loaded {
            scene,
            size,
            spp: self.sensor.sample_count,
        })
    }
}

fn not_rendered(path: &Path, line: u32, element: &str, why: &str) -> SceneFileError {
    let kind = ErrorKind::NotRendered {
        element: element.into(),
        why: why.into(),
    };
    SceneFileError::new(path, Some(line), kind)
}

fn invalid(path: &Path, line: u32, element: &str, why: &str) -> SceneFileError {
    let kind = ErrorKind::Invalid {
        element: element.into(),
        why: why.into(),
    };
    SceneFileError::new(path, Some(line), kind)
}

/// A light of the demo: its power is the luminance of 4π I.
fn light(position: Vec3, intensity: Vec3, radius: f64) -> Light {
    Light {
        position,
        intensity,
        power: 4.0 * PI * luminance(intensity),
        radius,
    }
}

/// The one grey albedo of the ground's reflectance.
fn albedo(ground: &Shape, path: &Path) -> Result<f64, SceneFileError> {
    let [r, g, b] = ground.reflectance;
    if r != g || g != b || !(r <= 1.0) {
        let why =
            format!("reflectance {r}, {g}, {b}: the demo shades with one grey albedo of at most 1");
        return Err(not_rendered(
            path,
            ground.line,
            "<shape type=\"rectangle\">",
            &why,
        ));
    }
    Ok(r)
}

/// The camera of a sensor: eye, frame and vertical field of view.
fn camera(sensor: &Sensor, path: &Path) -> Result<Camera, SceneFileError> {
    const ELEMENT: &str = "<sensor type=\"perspective\">";
    let m = &sensor.to_world;
    let (left, up, forward) = (
        m.vector([1.0, 0.0, 0.0]),
        m.vector([0.0, 1.0, 0.0]),
        m.vector([0.0, 0.0, 1.0]),
    );
    let unit = |v: Vec3| (dot(v, v) - 1.0).abs() <= FRAME_TOLERANCE;
    let orthogonal = |a: Vec3, b: Vec3| dot(a, b).abs() <= FRAME_TOLERANCE;
    if !(unit(left)
        && unit(up)
        && unit(forward)
        && orthogonal(left, up)
        && orthogonal(up, forward)
        && orthogonal(left, forward))
    {
        return Err(invalid(
            path,
            sensor.line,
            ELEMENT,
            "to_world must be a rotation and a translation, with no scale",
        ));
    }
    // A lookat frame has left × up = forward.
    let handed = crate::lighting::cross(left, up);
    if dot(handed, forward) < 0.0 {
        return Err(invalid(
            path,
            sensor.line,
            ELEMENT,
            "to_world mirrors the camera",
        ));
    }
    let (w, h) = (sensor.width as f64, sensor.height as f64);
    let tan = (sensor.fov.to_radians() / 2.0).tan();
    let along_x = |tan: f64| tan * h / w;
    let half_fov_tan = match sensor.fov_axis {
        FovAxis::X => along_x(tan),
        FovAxis::Y => tan,
        FovAxis::Diagonal => tan * h / (w * w + h * h).sqrt(),
        FovAxis::Smaller if w < h => along_x(tan),
        FovAxis::Larger if w > h => along_x(tan),
        FovAxis::Smaller | FovAxis::Larger => tan,
    };
    Ok(Camera {
        eye: m.point([0.0; 3]),
        forward,
        right: scale(left, -1.0),
        up,
        half_fov_tan,
    })
}

/// Where the rays through the image's four corners meet the plane z = 0,
/// or `None` when one of them does not go down to it: then the camera
/// sees the horizon. The ground the camera sees is the quadrilateral of
/// these points.
pub(super) fn ground_corners(camera: &Camera, (w, h): (usize, usize)) -> Option<[Vec3; 4]> {
    let (fw, fh) = (w as f64, h as f64);
    let mut out = [[0.0; 3]; 4];
    for (corner, film) in out
        .iter_mut()
        .zip([(0.0, 0.0), (fw, 0.0), (0.0, fh), (fw, fh)])
    {
        let dir = camera.direction(film, w, h);
        if !(dir[2] < 0.0) {
            return None;
        }
        *corner = add(camera.eye, scale(dir, -camera.eye[2] / dir[2]));
    }
    Some(out)
}

/// Whether a rectangle's transform puts it in z = 0, facing +z, over every
/// corner: its edges `u = M·x̂`, `v = M·ŷ` horizontal, `(u × v)_z > 0`,
/// and each corner `c + a u + b v` with |a|, |b| ≤ 1.
fn is_ground(to_world: &Transform, corners: &[Vec3; 4]) -> bool {
    let centre = to_world.point([0.0; 3]);
    let (u, v) = (
        to_world.vector([1.0, 0.0, 0.0]),
        to_world.vector([0.0, 1.0, 0.0]),
    );
    let det = u[0] * v[1] - u[1] * v[0];
    if centre[2] != 0.0 || u[2] != 0.0 || v[2] != 0.0 || !(det > 0.0) {
        return false;
    }
    corners.iter().all(|p| {
        let d = sub(*p, centre);
        // Cramer's rule for d = a u + b v in the plane.
        let a = (d[0] * v[1] - d[1] * v[0]) / det;
        let b = (u[0] * d[1] - u[1] * d[0]) / det;
        a.abs() <= 1.0 && b.abs() <= 1.0
    })
}
