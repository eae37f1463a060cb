//! A plugin's element as read: its parameters and nested plugins, taken
//! one by one by name, so that whatever is left over is an error.

use std::path::Path;

use super::{ErrorKind, SceneFileError, Transform};
use crate::lighting::Vec3;

/// A parameter's value.
#[derive(Debug, Clone)]
pub(super) enum Value {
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
pub(super) struct Property {
    pub(super) name: String,
    pub(super) value: Value,
    pub(super) line: u32,
}

/// An element of a plugin (`<shape type="sphere">`), its parameters and
/// nested plugins not yet consumed.
#[derive(Debug, Clone)]
pub(super) struct Object {
    /// `<shape type="sphere">`, for messages.
    pub(super) label: String,
    pub(super) tag: String,
    pub(super) kind: String,
    pub(super) line: u32,
    pub(super) properties: Vec<Property>,
    pub(super) children: Vec<Object>,
}

pub(super) fn invalid(path: &Path, line: u32, element: &str, why: &str) -> SceneFileError {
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
    pub(super) fn take(&mut self, name: &str) -> Option<Property> {
        let at = self.properties.iter().position(|p| p.name == name)?;
        Some(self.properties.remove(at))
    }

    pub(super) fn wrong(&self, path: &Path, p: &Property, kind: &str) -> SceneFileError {
        SceneFileError::new(
            path,
            Some(p.line),
            ErrorKind::Unsupported {
                element: self.label.clone(),
                what: format!("{} must be {kind}", p.name),
            },
        )
    }

    pub(super) fn float(&mut self, path: &Path, name: &str) -> Result<Option<f64>, SceneFileError> {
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
    pub(super) fn count(
        &mut self,
        path: &Path,
        name: &str,
    ) -> Result<Option<usize>, SceneFileError> {
        let Some(p) = self.take(name) else {
            return Ok(None);
        };
        match p.value {
            Value::Integer(i) if i >= 1 => usize::try_from(i)
                .map(Some)
                .map_err(|_| self.wrong(path, &p, "a smaller <integer>")),
            Value::Integer(_) => Err(invalid(
                path,
                p.line,
                &self.label,
                &format!("{name} must be at least 1"),
            )),
            _ => Err(self.wrong(path, &p, "an <integer>")),
        }
    }

    pub(super) fn boolean(
        &mut self,
        path: &Path,
        name: &str,
    ) -> Result<Option<bool>, SceneFileError> {
        let Some(p) = self.take(name) else {
            return Ok(None);
        };
        match p.value {
            Value::Boolean(b) => Ok(Some(b)),
            _ => Err(self.wrong(path, &p, "a <boolean>")),
        }
    }

    pub(super) fn text(
        &mut self,
        path: &Path,
        name: &str,
    ) -> Result<Option<String>, SceneFileError> {
        let Some(p) = self.take(name) else {
            return Ok(None);
        };
        match p.value {
            Value::Text(s) => Ok(Some(s)),
            _ => Err(self.wrong(path, &p, "a <string>")),
        }
    }

    pub(super) fn point(
        &mut self,
        path: &Path,
        name: &str,
    ) -> Result<Option<Vec3>, SceneFileError> {
        let Some(p) = self.take(name) else {
            return Ok(None);
        };
        match p.value {
            Value::Point(v) => Ok(Some(v)),
            _ => Err(self.wrong(path, &p, "a <point>")),
        }
    }

    /// An RGB value (or a float, grey), each channel 0 or more.
    pub(super) fn rgb(&mut self, path: &Path, name: &str) -> Result<Option<Vec3>, SceneFileError> {
        let Some(p) = self.take(name) else {
            return Ok(None);
        };
        let rgb = match p.value {
            Value::Rgb(v) => v,
            Value::Float(x) => [x; 3],
            _ => return Err(self.wrong(path, &p, "an <rgb> or a <float>")),
        };
        if rgb.iter().any(|c| *c < 0.0) {
            return Err(invalid(
                path,
                p.line,
                &self.label,
                &format!("{name} must not be negative"),
            ));
        }
        Ok(Some(rgb))
    }

    pub(super) fn transform(
        &mut self,
        path: &Path,
        name: &str,
    ) -> Result<Option<Transform>, SceneFileError> {
        let Some(p) = self.take(name) else {
            return Ok(None);
        };
        match p.value {
            Value::Transform(t) => Ok(Some(t)),
            _ => Err(self.wrong(path, &p, "a <transform>")),
        }
    }

    /// The one nested plugin of tag `tag`, if any.
    pub(super) fn child(
        &mut self,
        path: &Path,
        tag: &str,
    ) -> Result<Option<Object>, SceneFileError> {
        let mut found = self
            .children
            .iter()
            .filter(|c| c.tag == tag)
            .map(|c| c.line);
        if let (Some(_), Some(line)) = (found.next(), found.next()) {
            return Err(invalid(
                path,
                line,
                &self.label,
                &format!("more than one <{tag}>"),
            ));
        }
        let at = self.children.iter().position(|c| c.tag == tag);
        Ok(at.map(|at| self.children.remove(at)))
    }

    /// An error for the first parameter or nested plugin left unread.
    pub(super) fn done(self, path: &Path) -> Result<(), SceneFileError> {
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

    pub(super) fn unsupported(&self, path: &Path, what: &str) -> SceneFileError {
        SceneFileError::new(
            path,
            Some(self.line),
            ErrorKind::Unsupported {
                element: self.label.clone(),
                what: what.into(),
            },
        )
    }

    pub(super) fn required<T>(
        &self,
        path: &Path,
        name: &str,
        value: Option<T>,
    ) -> Result<T, SceneFileError> {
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
