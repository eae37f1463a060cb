//! The reader: XML elements to typed values, each parameter consumed by
//! name so that whatever is left is an error.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use roxmltree::{Document, Node};

use super::{
    ErrorKind, FovAxis, Geometry, PointEmitter, SceneFile, SceneFileError, Sensor, Shape,
    Transform,
};
use crate::lighting::Vec3;

/// A parameter's value.
#[derive(Debug, Clone)]
enum Value {
    Float(f64),
    Integer(i64),
    Boolean(bool),
    Text(String),
    Point(Vec3),
    Rgb(Vec3),
    Transform(Transform),
}

/// One parameter: its name, value and line.
#[derive(Debug, Clone)]
struct Property {
    name: String,
    value: Value,
    line: u32,
}

/// An element of a plugin (`<shape type="sphere">`), its parameters and
/// nested plugins not yet consumed.
#[derive(Debug, Clone)]
struct Object {
    /// `<shape type="sphere">`, for messages.
    label: String,
    tag: String,
    kind: String,
    line: u32,
    properties: Vec<Property>,
    children: Vec<Object>,
}

/// The reading of one file: its path, its text's defaults and its named
/// BSDFs.
struct Reader<'a> {
    path: &'a Path,
    doc: &'a Document<'a>,
    defaults: HashMap<String, String>,
    bsdfs: HashMap<String, Object>,
}

/// Reads the scene of `text`, from the file `path`.
pub(super) fn parse(text: &str, path: &Path) -> Result<SceneFile, SceneFileError> {
    let doc = Document::parse(text)
        .map_err(|err| SceneFileError::new(path, None, ErrorKind::Xml(err.to_string())))?;
    let mut reader = Reader {
        path,
        doc: &doc,
        defaults: HashMap::new(),
        bsdfs: HashMap::new(),
    };
    let root = doc.root_element();
    if root.tag_name().name() != "scene" {
        return Err(reader.unsupported(root, "the root must be <scene>"));
    }
    reader.attribute(root, "version")?;
    let elements: Vec<Node> = root.children().filter(Node::is_element).collect();
    for node in elements.iter().filter(|n| n.tag_name().name() == "default") {
        let name = reader.required(*node, "name")?;
        let value = reader.required(*node, "value")?;
        reader.defaults.entry(name).or_insert(value);
    }
    let (mut sensors, mut shapes, mut point_lights) = (Vec::new(), Vec::new(), Vec::new());
    for node in elements {
        match node.tag_name().name() {
            "default" => {}
            "bsdf" => {
                let Some(id) = reader.attribute(node, "id")? else {
                    return Err(reader.missing(node, "an id (a top-level BSDF is used by <ref id>)"));
                };
                let object = reader.object(node)?;
                reader.bsdfs.insert(id, object);
            }
            "integrator" => integrator(reader.object(node)?, path)?,
            "sensor" => sensors.push(sensor(reader.object(node)?, path)?),
            "shape" => shapes.push(shape(reader.object(node)?, path)?),
            "emitter" => point_lights.push(point_emitter(reader.object(node)?, path)?),
            _ => {
                return Err(reader.unsupported(
                    node,
                    "not in the subset this reader knows (in <scene>: default, integrator, sensor, shape, bsdf, emitter)",
                ));
            }
        }
    }
    if sensors.len() > 1 {
        let line = sensors[1].line;
        return Err(invalid(path, line, "<sensor>", "the scene has more than one sensor"));
    }
    let Some(sensor) = sensors.pop() else {
        return Err(SceneFileError::new(
            path,
            None,
            ErrorKind::Missing {
                element: "<scene>".into(),
                name: "a <sensor type=\"perspective\">".into(),
            },
        ));
    };
    Ok(SceneFile {
        path: path.to_path_buf(),
        sensor,
        shapes,
        point_lights,
    })
}

impl Reader<'_> {
    fn line(&self, node: Node) -> u32 {
        self.doc.text_pos_at(node.range().start).row
    }

    fn label(node: Node) -> String {
        match node.attribute("type") {
            Some(kind) => format!("<{} type=\"{kind}\">", node.tag_name().name()),
            None => match node.attribute("name") {
                Some(name) => format!("<{} name=\"{name}\">", node.tag_name().name()),
                None => format!("<{}>", node.tag_name().name()),
            },
        }
    }

    fn error(&self, node: Node, kind: ErrorKind) -> SceneFileError {
        SceneFileError::new(self.path, Some(self.line(node)), kind)
    }

    fn unsupported(&self, node: Node, what: &str) -> SceneFileError {
        let element = Reader::label(node);
        self.error(
            node,
            ErrorKind::Unsupported {
                element,
                what: what.into(),
            },
        )
    }

    fn missing(&self, node: Node, name: &str) -> SceneFileError {
        let element = Reader::label(node);
        self.error(
            node,
            ErrorKind::Missing {
                element,
                name: name.into(),
            },
        )
    }

    /// The attribute `name`, its `$parameters` replaced by their defaults.
    fn attribute(&self, node: Node, name: &str) -> Result<Option<String>, SceneFileError> {
        let Some(text) = node.attribute(name) else {
            return Ok(None);
        };
        let mut out = String::new();
        let mut rest = text;
        while let Some(at) = rest.find('$') {
            out.push_str(&rest[..at]);
            let after = &rest[at + 1..];
            let end = after
                .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
                .unwrap_or(after.len());
            let key = &after[..end];
            let Some(value) = self.defaults.get(key) else {
                return Err(self.missing(node, &format!("a <default name=\"{key}\"> for ${key}")));
            };
            out.push_str(value);
            rest = &after[end..];
        }
        out.push_str(rest);
        Ok(Some(out))
    }

    fn required(&self, node: Node, name: &str) -> Result<String, SceneFileError> {
        self.attribute(node, name)?
            .ok_or_else(|| self.missing(node, &format!("the attribute {name}")))
    }

    /// A finite number of attribute `name`.
    fn number(&self, node: Node, name: &str, text: &str) -> Result<f64, SceneFileError> {
        match text.trim().parse::<f64>() {
            Ok(x) if x.is_finite() => Ok(x),
            _ => Err(self.error(
                node,
                ErrorKind::Number {
                    element: Reader::label(node),
                    name: name.into(),
                    value: text.into(),
                },
            )),
        }
    }

    /// `n` numbers separated by commas or spaces.
    fn numbers(&self, node: Node, name: &str, text: &str, n: usize) -> Result<Vec<f64>, SceneFileError> {
        let parts: Vec<&str> = text
            .split(|c: char| c == ',' || c.is_whitespace())
            .filter(|s| !s.is_empty())
            .collect();
        if parts.len() != n {
            return Err(self.error(
                node,
                ErrorKind::Number {
                    element: Reader::label(node),
                    name: format!("{name} (of {n} numbers)"),
                    value: text.into(),
                },
            ));
        }
        parts.iter().map(|p| self.number(node, name, p)).collect()
    }

    /// A 3-vector: `value="x, y, z"`, or the attributes x, y and z (each
    /// `missing` when absent).
    fn vector(&self, node: Node, missing: f64) -> Result<Vec3, SceneFileError> {
        if let Some(value) = self.attribute(node, "value")? {
            let v = self.numbers(node, "value", &value, 3)?;
            return Ok([v[0], v[1], v[2]]);
        }
        let mut out = [missing; 3];
        for (i, axis) in ["x", "y", "z"].iter().enumerate() {
            if let Some(text) = self.attribute(node, axis)? {
                out[i] = self.number(node, axis, &text)?;
            }
        }
        Ok(out)
    }

    /// An element that is a plugin, its parameters and nested plugins
    /// parsed, `<ref id>` replaced by the BSDF it names.
    fn object(&self, node: Node) -> Result<Object, SceneFileError> {
        let mut object = Object {
            label: Reader::label(node),
            tag: node.tag_name().name().into(),
            kind: self.attribute(node, "type")?.unwrap_or_default(),
            line: self.line(node),
            properties: Vec::new(),
            children: Vec::new(),
        };
        for child in node.children().filter(Node::is_element) {
            let tag = child.tag_name().name();
            match tag {
                "bsdf" | "emitter" | "film" | "sampler" | "rfilter" => {
                    object.children.push(self.object(child)?);
                }
                "ref" => {
                    let id = self.required(child, "id")?;
                    let Some(bsdf) = self.bsdfs.get(&id) else {
                        return Err(self.missing(child, &format!("a <bsdf id=\"{id}\"> before it")));
                    };
                    object.children.push(Object {
                        line: self.line(child),
                        ..bsdf.clone()
                    });
                }
                _ => {
                    let name = self.required(child, "name")?;
                    let value = self.value(child)?;
                    object.properties.push(Property {
                        name,
                        value,
                        line: self.line(child),
                    });
                }
            }
        }
        Ok(object)
    }

    /// The value of a parameter element (`<float name value>`, …).
    fn value(&self, node: Node) -> Result<Value, SceneFileError> {
        let text = || self.required(node, "value");
        Ok(match node.tag_name().name() {
            "float" => Value::Float(self.number(node, "value", &text()?)?),
            "integer" => {
                let value = text()?;
                Value::Integer(value.trim().parse::<i64>().map_err(|_| {
                    self.error(
                        node,
                        ErrorKind::Number {
                            element: Reader::label(node),
                            name: "value (an integer)".into(),
                            value: value.clone(),
                        },
                    )
                })?)
            }
            "boolean" => match text()?.trim() {
                "true" => Value::Boolean(true),
                "false" => Value::Boolean(false),
                other => {
                    let what = format!("value must be true or false, not {other:?}");
                    return Err(self.unsupported(node, &what));
                }
            },
            "string" => Value::Text(text()?),
            "point" | "vector" => Value::Point(self.vector(node, 0.0)?),
            "rgb" => {
                let value = text()?;
                let parts = value.split(|c: char| c == ',' || c.is_whitespace());
                Value::Rgb(if parts.filter(|s| !s.is_empty()).count() == 1 {
                    [self.number(node, "value", &value)?; 3]
                } else {
                    let v = self.numbers(node, "value", &value, 3)?;
                    [v[0], v[1], v[2]]
                })
            }
            "transform" => Value::Transform(self.transform(node)?),
            _ => {
                return Err(self.unsupported(
                    node,
                    "not in the subset this reader knows (parameters: float, integer, boolean, string, point, vector, rgb, transform; plugins: bsdf, emitter, film, sampler, rfilter, ref)",
                ));
            }
        })
    }

    /// A `<transform>`: its steps composed in order.
    fn transform(&self, node: Node) -> Result<Transform, SceneFileError> {
        let mut out = Transform::default();
        for step in node.children().filter(Node::is_element) {
            let invalid = |why: &str| {
                self.error(
                    step,
                    ErrorKind::Invalid {
                        element: Reader::label(step),
                        why: why.into(),
                    },
                )
            };
            let m = match step.tag_name().name() {
                "translate" => Transform::translate(self.vector(step, 0.0)?),
                "scale" => match self.attribute(step, "value")? {
                    Some(v) if !v.contains(',') && v.split_whitespace().count() == 1 => {
                        Transform::scale([self.number(step, "value", &v)?; 3])
                    }
                    _ => Transform::scale(self.vector(step, 1.0)?),
                },
                "rotate" => {
                    let angle = self.required(step, "angle")?;
                    let angle = self.number(step, "angle", &angle)?;
                    Transform::rotate(self.vector(step, 0.0)?, angle)
                        .ok_or_else(|| invalid("the rotation's axis is zero"))?
                }
                "matrix" => {
                    let v = self.numbers(step, "value", &self.required(step, "value")?, 16)?;
                    let mut m = Transform::default();
                    for (i, row) in m.m.iter_mut().enumerate() {
                        row.copy_from_slice(&v[4 * i..4 * i + 4]);
                    }
                    if m.m[3] != [0.0, 0.0, 0.0, 1.0] {
                        return Err(invalid("a projective matrix: the last row must be 0 0 0 1"));
                    }
                    m
                }
                "lookat" => {
                    let point = |name: &str| -> Result<Vec3, SceneFileError> {
                        let v = self.numbers(step, name, &self.required(step, name)?, 3)?;
                        Ok([v[0], v[1], v[2]])
                    };
                    let up = match self.attribute(step, "up")? {
                        Some(_) => point("up")?,
                        None => [0.0, 1.0, 0.0],
                    };
                    Transform::look_at(point("origin")?, point("target")?, up).ok_or_else(|| {
                        invalid("the target is the origin, or up is parallel to the view")
                    })?
                }
                _ => {
                    return Err(self.unsupported(
                        step,
                        "not in the subset this reader knows (translate, scale, rotate, matrix, lookat)",
                    ));
                }
            };
            out = out.then(&m);
        }
        if !out.is_finite() {
            return Err(self.error(
                node,
                ErrorKind::Invalid {
                    element: Reader::label(node),
                    why: "the transform overflows".into(),
                },
            ));
        }
        Ok(out)
    }
}

fn invalid(path: &Path, line: u32, element: &str, why: &str) -> SceneFileError {
    SceneFileError::new(
        path,
        Some(line),
        ErrorKind::Invalid {
            element: element.into(),
            why: why.into(),
        },
    )
}

impl Object {
    fn take(&mut self, name: &str) -> Option<Property> {
        let at = self.properties.iter().position(|p| p.name == name)?;
        Some(self.properties.remove(at))
    }

    fn wrong(&self, path: &Path, p: &Property, kind: &str) -> SceneFileError {
        SceneFileError::new(
            path,
            Some(p.line),
            ErrorKind::Unsupported {
                element: self.label.clone(),
                what: format!("{} must be {kind}", p.name),
            },
        )
    }

    fn float(&mut self, path: &Path, name: &str) -> Result<Option<f64>, SceneFileError> {
        let Some(p) = self.take(name) else {
            return Ok(None);
        };
        match p.value {
            Value::Float(x) => Ok(Some(x)),
            Value::Integer(i) => Ok(Some(i as f64)),
            _ => Err(self.wrong(path, &p, "a <float>")),
        }
    }

    /// A count of at least 1 (a size, a sample count).
    fn count(&mut self, path: &Path, name: &str) -> Result<Option<usize>, SceneFileError> {
        let Some(p) = self.take(name) else {
            return Ok(None);
        };
        match p.value {
            Value::Integer(i) if i >= 1 => usize::try_from(i)
                .map(Some)
                .map_err(|_| self.wrong(path, &p, "a smaller <integer>")),
            Value::Integer(_) => Err(invalid(path, p.line, &self.label, &format!("{name} must be at least 1"))),
            _ => Err(self.wrong(path, &p, "an <integer>")),
        }
    }

    fn boolean(&mut self, path: &Path, name: &str) -> Result<Option<bool>, SceneFileError> {
        let Some(p) = self.take(name) else {
            return Ok(None);
        };
        match p.value {
            Value::Boolean(b) => Ok(Some(b)),
            _ => Err(self.wrong(path, &p, "a <boolean>")),
        }
    }

    fn text(&mut self, path: &Path, name: &str) -> Result<Option<String>, SceneFileError> {
        let Some(p) = self.take(name) else {
            return Ok(None);
        };
        match p.value {
            Value::Text(s) => Ok(Some(s)),
            _ => Err(self.wrong(path, &p, "a <string>")),
        }
    }

    fn point(&mut self, path: &Path, name: &str) -> Result<Option<Vec3>, SceneFileError> {
        let Some(p) = self.take(name) else {
            return Ok(None);
        };
        match p.value {
            Value::Point(v) => Ok(Some(v)),
            _ => Err(self.wrong(path, &p, "a <point>")),
        }
    }

    /// An RGB value (or a float, grey), each channel 0 or more.
    fn rgb(&mut self, path: &Path, name: &str) -> Result<Option<Vec3>, SceneFileError> {
        let Some(p) = self.take(name) else {
            return Ok(None);
        };
        let rgb = match p.value {
            Value::Rgb(v) => v,
            Value::Float(x) => [x; 3],
            _ => return Err(self.wrong(path, &p, "an <rgb> or a <float>")),
        };
        if rgb.iter().any(|c| *c < 0.0) {
            return Err(invalid(path, p.line, &self.label, &format!("{name} must not be negative")));
        }
        Ok(Some(rgb))
    }

    fn transform(&mut self, path: &Path, name: &str) -> Result<Option<Transform>, SceneFileError> {
        let Some(p) = self.take(name) else {
            return Ok(None);
        };
        match p.value {
            Value::Transform(t) => Ok(Some(t)),
            _ => Err(self.wrong(path, &p, "a <transform>")),
        }
    }

    /// The one nested plugin of tag `tag`, if any.
    fn child(&mut self, path: &Path, tag: &str) -> Result<Option<Object>, SceneFileError> {
        let mut found = self.children.iter().filter(|c| c.tag == tag).map(|c| c.line);
        if let (Some(_), Some(line)) = (found.next(), found.next()) {
            return Err(invalid(path, line, &self.label, &format!("more than one <{tag}>")));
        }
        let at = self.children.iter().position(|c| c.tag == tag);
        Ok(at.map(|at| self.children.remove(at)))
    }

    /// An error for the first parameter or nested plugin left unread.
    fn done(self, path: &Path) -> Result<(), SceneFileError> {
        let left = self
            .properties
            .first()
            .map(|p| (p.line, format!("the parameter {:?}", p.name)))
            .or_else(|| self.children.first().map(|c| (c.line, c.label.clone())));
        match left {
            None => Ok(()),
            Some((line, what)) => Err(SceneFileError::new(
                path,
                Some(line),
                ErrorKind::Unsupported {
                    element: self.label,
                    what: format!("{what} is not in the subset this reader knows"),
                },
            )),
        }
    }

    fn unsupported(&self, path: &Path, what: &str) -> SceneFileError {
        SceneFileError::new(
            path,
            Some(self.line),
            ErrorKind::Unsupported {
                element: self.label.clone(),
                what: what.into(),
            },
        )
    }

    fn required<T>(&self, path: &Path, name: &str, value: Option<T>) -> Result<T, SceneFileError> {
        value.ok_or_else(|| {
            SceneFileError::new(
                path,
                Some(self.line),
                ErrorKind::Missing {
                    element: self.label.clone(),
                    name: name.into(),
                },
            )
        })
    }
}

/// `<integrator type="direct">`: its sample counts change only the noise.
fn integrator(mut object: Object, path: &Path) -> Result<(), SceneFileError> {
    if object.kind != "direct" {
        return Err(object.unsupported(path, "not in the subset this reader knows (integrators: direct)"));
    }
    object.count(path, "emitter_samples")?;
    object.count(path, "bsdf_samples")?;
    object.done(path)
}

fn sensor(mut object: Object, path: &Path) -> Result<Sensor, SceneFileError> {
    if object.kind != "perspective" {
        return Err(object.unsupported(path, "not in the subset this reader knows (sensors: perspective)"));
    }
    let fov = object.float(path, "fov")?;
    let fov = object.required(path, "a <float name=\"fov\">", fov)?;
    if !(fov > 0.0 && fov < 180.0) {
        return Err(invalid(path, object.line, &object.label, "fov must lie strictly between 0 and 180 degrees"));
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
            return Err(filter.unsupported(path, "not in the subset this reader knows (reconstruction filters: box)"));
        }
        filter.done(path)?;
    }
    film.done(path)?;
    Ok((width, height))
}

fn sampler(mut sampler: Object, path: &Path) -> Result<usize, SceneFileError> {
    if !matches!(sampler.kind.as_str(), "independent" | "stratified" | "multijitter" | "orthogonal" | "ldsampler") {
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

fn shape(mut object: Object, path: &Path) -> Result<Shape, SceneFileError> {
    let geometry = match object.kind.as_str() {
        "sphere" => {
            let centre = object.point(path, "center")?.unwrap_or([0.0; 3]);
            let radius = object.float(path, "radius")?.unwrap_or(1.0);
            if !(radius > 0.0) {
                return Err(invalid(path, object.line, &object.label, "radius must be positive"));
            }
            Geometry::Sphere { centre, radius }
        }
        "rectangle" => Geometry::Rectangle {
            to_world: object.transform(path, "to_world")?.unwrap_or_default(),
        },
        "obj" => {
            let filename = object.text(path, "filename")?;
            let filename = object.required(path, "a <string name=\"filename\">", filename)?;
            object.boolean(path, "face_normals")?;
            let to_world = object.transform(path, "to_world")?.unwrap_or_default();
            let folder = path.parent().unwrap_or(Path::new(""));
            let file = folder.join(&filename);
            let triangles = obj_triangles(&file, &to_world)
                .map_err(|message| SceneFileError::new(&file, Some(object.line), ErrorKind::Obj { element: object.label.clone(), message }))?;
            Geometry::Mesh {
                filename: PathBuf::from(filename),
                triangles,
            }
        }
        _ => return Err(object.unsupported(path, "not in the subset this reader knows (shapes: sphere, rectangle, obj)")),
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

fn point_emitter(mut object: Object, path: &Path) -> Result<PointEmitter, SceneFileError> {
    match object.kind.as_str() {
        "point" => {}
        "area" => return Err(object.unsupported(path, "an area emitter goes inside the <shape> it lights from")),
        _ => return Err(object.unsupported(path, "not in the subset this reader knows (emitters: point; area inside a shape)")),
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
            let p = mesh.positions.get(at..at + 3).ok_or("a face names a missing vertex")?;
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
