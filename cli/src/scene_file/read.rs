//! The reader: XML elements to typed values, each parameter consumed by
//! name so that whatever is left is an error.

use std::collections::HashMap;
use std::path::Path;

use roxmltree::{Document, Node};

use super::element::{Object, Property, Value, invalid};
use super::plugins::{integrator, point_emitter, sensor, shape};
use super::{ErrorKind, SceneFile, SceneFileError, Transform};
use crate::lighting::Vec3;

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
                    return Err(
                        reader.missing(node, "an id (a top-level BSDF is used by <ref id>)")
                    );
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
        return Err(invalid(
            path,
            line,
            "<sensor>",
            "the scene has more than one sensor",
        ));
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
    fn numbers(
        &self,
        node: Node,
        name: &str,
        text: &str,
        n: usize,
    ) -> Result<Vec<f64>, SceneFileError> {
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
