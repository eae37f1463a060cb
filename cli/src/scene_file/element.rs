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

/// `fn name(&mut self, path, name) -> Result<Option<T>, _>`: the
/// parameter `name` if given, which must be of `Value::variant`.
macro_rules! accessor {
    ($method:ident, $t:ty, $kind:literal, $variant:ident) => {
        pub(super) fn $method(
            &mut self,
            path: &Path,
            name: &str,
        ) -> Result<Option<$t>, SceneFileError> {
            let picked = self.typed(path, name, $kind, |v| match v {
                Value::$variant(x) => Some(x),
                _ => None,
            })?;
            Ok(picked.map(|(x, _)| x))
        }
    };
}

impl Object {
    pub(super) fn take(&mut self, name: &str) -> Option<Property> {
        let at = self.properties.iter().position(|p| p.name == name)?;
        Some(self.properties.remove(at))
    }

    /// The parameter `name`, if given, as `pick` makes it of its value,
    /// with its line: an error naming `kind` when `pick` refuses it.
    fn typed<T>(
        &mut self,
        path: &Path,
        name: &str,
        kind: &str,
        pick: impl FnOnce(Value) -> Option<T>,
    ) -> Result<Option<(T, u32)>, SceneFileError> {
        let Some(p) = self.take(name) else {
            return Ok(None);
        };
        match pick(p.value) {
            Some(value) => Ok(Some((value, p.line))),
            None => Err(SceneFileError::new(
                path,
                Some(p.line),
                ErrorKind::Unsupported {
                    element: self.label.clone(),
                    what: format!("{name} must be {kind}"),
                },
            )),
        }
    }

    /// A float (an integer is taken as one).
    pub(super) fn float(&mut self, path: &Path, name: &str) -> Result<Option<f64>, SceneFileError> {
        let picked = self.typed(path, name, "a <float>", |v| match v {
            Value::Float(x) => Some(x),
            Value::Integer(i) => Some(i as f64),
            _ => None,
        })?;
        Ok(picked.map(|(x, _)| x))
    }

    /// A count of at least 1 (a size, a sample count).
    pub(super) fn count(
        &mut self,
        path: &Path,
        name: &str,
    ) -> Result<Option<usize>, SceneFileError> {
        let picked = self.typed(path, name, "an <integer>", |v| match v {
            Value::Integer(i) => Some(i),
            _ => None,
        })?;
        match picked {
            None => Ok(None),
            Some((i, line)) => match usize::try_from(i) {
                Ok(n) if n >= 1 => Ok(Some(n)),
                _ => Err(invalid(
                    path,
                    line,
                    &self.label,
                    &format!("{name} must be at least 1"),
                )),
            },
        }
    }

    accessor!(boolean, bool, "a <boolean>", Boolean);
    accessor!(text, String, "a <string>", Text);
    accessor!(point, Vec3, "a <point>", Point);

    /// An RGB value (or a float, grey), each channel 0 or more.
    pub(super) fn rgb(&mut self, path: &Path, name: &str) -> Result<Option<Vec3>, SceneFileError> {
        let picked = self.typed(path, name, "an <rgb> or a <float>", |v| match v {
            Value::Rgb(c) => Some(c),
            Value::Float(x) => Some([x; 3]),
            _ => None,
        })?;
        match picked {
            Some((rgb, line)) if rgb.iter().any(|c| *c < 0.0) => Err(invalid(
                path,
                line,
                &self.label,
                &format!("{name} must not be negative"),
            )),
            picked => Ok(picked.map(|(rgb, _)| rgb)),
        }
    }

    accessor!(transform, Transform, "a <transform>", Transform);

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
