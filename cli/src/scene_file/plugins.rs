//! The plugins of the subset: each element's parameters, taken by name
//! and checked, as the typed values of a scene file.

use std::path::{Path, PathBuf};

use super::element::{Object, invalid};
use super::{ErrorKind, FovAxis, Geometry, PointEmitter, SceneFileError, Sensor, Shape, Transform};
use crate::lighting::Vec3;

/// `<integrator type="direct">`: its sample counts change only the noise.
pub(super) fn integrator(mut object: Object, path: &Path) -> Result<(), SceneFileError> {
    if object.kind != "direct" {
        return Err(object.unsupported(
            path,
            "not in the subset this reader knows (integrators: direct)",
        ));
    }
    object.count(path, "emitter_samples")?;
    object.count(path, "bsdf_samples")?;
    object.done(path)
}

pub(super) fn sensor(mut object: Object, path: &Path) -> Result<Sensor, SceneFileError> {
    if object.kind != "perspective" {
        return Err(object.unsupported(
            path,
            "not in the subset this reader knows (sensors: perspective)",
        ));
    }
    let fov = object.float(path, "fov")?;
    let fov = object.required(path, "a <float name=\"fov\">", fov)?;
    if !(fov > 0.0 && fov < 180.0) {
        return Err(invalid(
            path,
            object.line,
            &object.label,
            "fov must lie strictly between 0 and 180 degrees",
        ));
    }
    let fov_axis = match object.text(path, "fov_axis")?.as_deref() {
        None | Some("x") => FovAxis::X,
        Some("y") => FovAxis::Y,
        Some("diagonal") => FovAxis::Diagonal,
        Some("smaller") => FovAxis::Smaller,
        Some("larger") => FovAxis::Larger,
        Some(other) => {
            let what = format!("fov_axis {other:?} is not x, y, diagonal, smaller or larger");
            return Err(object.unsupported(path, &what));
        }
    };
    let to_world = object.transform(path, "to_world")?.unwrap_or_default();
    let film = object.child(path, "film")?;
    let film = object.required(path, "a <film type=\"hdrfilm\">", film)?;
    let (width, height) = self::film(film, path)?;
    let sample_count = match object.child(path, "sampler")? {
        Some(sampler) => self::sampler(sampler, path)?,
        // Mitsuba's independent sampler's default.
        None => 4,
    };
    let line = object.line;
    object.done(path)?;
    Ok(Sensor {
        to_world,
        fov,
        fov_axis,
        width,
        height,
        sample_count,
        line,
    })
}

fn film(mut film: Object, path: &Path) -> Result<(usize, usize), SceneFileError> {
    if film.kind != "hdrfilm" {
        return Err(film.unsupported(path, "not in the subset this reader knows (films: hdrfilm)"));
    }
    // Mitsuba's defaults.
    let width = film.count(path, "width")?.unwrap_or(768);
    let height = film.count(path, "height")?.unwrap_or(576);
    if let Some(format) = film.text(path, "pixel_format")?
        && format != "rgb"
    {
        return Err(film.unsupported(path, "pixel_format must be rgb"));
    }
    if let Some(filter) = film.child(path, "rfilter")? {
        if filter.kind != "box" {
            return Err(filter.unsupported(
                path,
                "not in the subset this reader knows (reconstruction filters: box)",
            ));
        }
        filter.done(path)?;
    }
    film.done(path)?;
    Ok((width, height))
}

fn sampler(mut sampler: Object, path: &Path) -> Result<usize, SceneFileError> {
    if !matches!(
        sampler.kind.as_str(),
        "independent" | "stratified" | "multijitter" | "orthogonal" | "ldsampler"
    ) {
        return Err(sampler.unsupported(
            path,
            "not in the subset this reader knows (samplers: independent, stratified, multijitter, orthogonal, ldsampler)",
        ));
    }
    let count = sampler.count(path, "sample_count")?.unwrap_or(4);
    sampler.take("seed");
    sampler.boolean(path, "jitter")?;
    sampler.done(path)?;
    Ok(count)
}

pub(super) fn shape(mut object: Object, path: &Path) -> Result<Shape, SceneFileError> {
    let geometry = match object.kind.as_str() {
        "sphere" => {
            let centre = object.point(path, "center")?.unwrap_or([0.0; 3]);
            let radius = object.float(path, "radius")?.unwrap_or(1.0);
            if !(radius > 0.0) {
                return Err(invalid(
                    path,
                    object.line,
                    &object.label,
                    "radius must be positive",
                ));
            }
            Geometry::Sphere { centre, radius }
        }
        "rectangle" => Geometry::Rectangle {
            to_world: object.transform(path, "to_world")?.unwrap_or_default(),
        },
        "obj" => {
            let filename = object.text(path, "filename")?;
            let filename = object.required(path, "a <string name=\"filename\">", filename)?;
            let face_normals = object.boolean(path, "face_normals")?.unwrap_or(false);
            let to_world = object.transform(path, "to_world")?.unwrap_or_default();
            let folder = path.parent().unwrap_or(Path::new(""));
            let file = folder.join(&filename);
            let triangles = obj_triangles(&file, &to_world).map_err(|message| {
                SceneFileError::new(
                    &file,
                    Some(object.line),
                    ErrorKind::Obj {
                        element: object.label.clone(),
                        message,
                    },
                )
            })?;
            Geometry::Mesh {
                filename: PathBuf::from(filename),
                triangles,
                face_normals,
            }
        }
        _ => {
            return Err(object.unsupported(
                path,
                "not in the subset this reader knows (shapes: sphere, rectangle, obj)",
            ));
        }
    };
    if object.boolean(path, "flip_normals")? == Some(true) {
        return Err(object.unsupported(path, "flip_normals is not in the subset this reader knows"));
    }
    let reflectance = match object.child(path, "bsdf")? {
        Some(bsdf) => diffuse(bsdf, path)?,
        None => [0.5; 3],
    };
    let radiance = match object.child(path, "emitter")? {
        Some(mut emitter) => {
            if emitter.kind != "area" {
                return Err(emitter.unsupported(path, "a shape's emitter must be area"));
            }
            let radiance = emitter.rgb(path, "radiance")?;
            let radiance = emitter.required(path, "an <rgb name=\"radiance\">", radiance)?;
            emitter.done(path)?;
            Some(radiance)
        }
        None => None,
    };
    let line = object.line;
    object.done(path)?;
    Ok(Shape {
        geometry,
        reflectance,
        radiance,
        line,
    })
}

fn diffuse(mut bsdf: Object, path: &Path) -> Result<Vec3, SceneFileError> {
    if bsdf.kind != "diffuse" {
        return Err(bsdf.unsupported(path, "not in the subset this reader knows (BSDFs: diffuse)"));
    }
    let reflectance = bsdf.rgb(path, "reflectance")?.unwrap_or([0.5; 3]);
    bsdf.done(path)?;
    Ok(reflectance)
}

pub(super) fn point_emitter(
    mut object: Object,
    path: &Path,
) -> Result<PointEmitter, SceneFileError> {
    match object.kind.as_str() {
        "point" => {}
        "area" => {
            return Err(object.unsupported(
                path,
                "an area emitter goes inside the <shape> it lights from",
            ));
        }
        _ => {
            return Err(object.unsupported(
                path,
                "not in the subset this reader knows (emitters: point; area inside a shape)",
            ));
        }
    }
    let position = object.point(path, "position")?;
    let position = object.required(path, "a <point name=\"position\">", position)?;
    let intensity = object.rgb(path, "intensity")?;
    let intensity = object.required(path, "an <rgb name=\"intensity\">", intensity)?;
    let line = object.line;
    object.done(path)?;
    Ok(PointEmitter {
        position,
        intensity,
        line,
    })
}

/// The triangles of the OBJ file `file`, transformed by `to_world`; the
/// loader's message, or "no triangles", when it does not load.
fn obj_triangles(file: &Path, to_world: &Transform) -> Result<Vec<[Vec3; 3]>, String> {
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: false,
        ignore_points: true,
        ignore_lines: true,
    };
    // The materials are not read: the scene file gives the BSDF.
    let (models, _materials) = tobj::load_obj(file, &options).map_err(|err| err.to_string())?;
    let mut triangles = Vec::new();
    for model in &models {
        let mesh = &model.mesh;
        let vertex = |i: u32| -> Result<Vec3, String> {
            let at = 3 * i as usize;
            let p = mesh
                .positions
                .get(at..at + 3)
                .ok_or("a face names a missing vertex")?;
            Ok(to_world.point([p[0], p[1], p[2]]))
        };
        for face in mesh.indices.chunks_exact(3) {
            triangles.push([vertex(face[0])?, vertex(face[1])?, vertex(face[2])?]);
        }
    }
    if triangles.is_empty() {
        return Err("no triangles".into());
    }
    if triangles.iter().flatten().flatten().any(|c| !c.is_finite()) {
        return Err("a vertex is not finite".into());
    }
    Ok(triangles)
}
