//! Why a scene file cannot be read, or not rendered: one error type that
//! names the file, the line and the element.

use std::fmt;
use std::io;
use std::path::PathBuf;

/// Why a scene file was refused: the file, the line of the element at
/// fault (where the XML parser gives one), and what is wrong.
///
/// # Example
///
/// ```
/// use ris_cli::scene_file::{ErrorKind, SceneFile};
///
/// let err = SceneFile::parse(
///     "<scene version=\"3.0.0\">\n  <shape type=\"cube\"/>\n</scene>",
///     "cube.xml".as_ref(),
/// )
/// .unwrap_err();
/// assert_eq!(err.line, Some(2));
/// assert!(matches!(err.kind, ErrorKind::Unsupported { .. }));
/// assert_eq!(
///     err.to_string(),
///     "cube.xml:2: <shape type=\"cube\">: not in the subset this reader knows (shapes: sphere, rectangle, obj)"
/// );
/// ```
#[derive(Debug)]
pub struct SceneFileError {
    /// The file: the scene file, or the OBJ file it names.
    pub file: PathBuf,
    /// The line of the element at fault, from 1, where there is one.
    pub line: Option<u32>,
    /// What is wrong.
    pub kind: ErrorKind,
}

/// What is wrong with a scene file.
#[derive(Debug)]
#[non_exhaustive]
pub enum ErrorKind {
    /// The file cannot be read.
    Io(io::Error),
    /// The text is not well-formed XML (the parser's message, with its
    /// line and column).
    Xml(String),
    /// An element, a plugin type or a parameter outside the subset.
    Unsupported {
        /// The element, as `<shape type="cube">`.
        element: String,
        /// What is not supported, and what is.
        what: String,
    },
    /// A required parameter or attribute is missing.
    Missing {
        /// The element.
        element: String,
        /// The parameter or attribute.
        name: String,
    },
    /// A value that is not a number of the kind asked for (or not
    /// finite).
    Number {
        /// The element.
        element: String,
        /// The parameter or attribute.
        name: String,
        /// The text found.
        value: String,
    },
    /// A value that is a number but cannot be used (a negative radius, a
    /// degenerate `lookat`, a zero-sized film).
    Invalid {
        /// The element.
        element: String,
        /// Why.
        why: String,
    },
    /// An OBJ file that does not load.
    Obj {
        /// The element that names it.
        element: String,
        /// The loader's message.
        message: String,
    },
    /// Read, but outside what the demo's geometry renders (a ground
    /// plane, spheres and meshes with face normals; point lights,
    /// spherical lights or emitting triangles).
    NotRendered {
        /// The element.
        element: String,
        /// Why, and what would be.
        why: String,
    },
}

impl SceneFileError {
    pub(crate) fn new(file: impl Into<PathBuf>, line: Option<u32>, kind: ErrorKind) -> Self {
        SceneFileError {
            file: file.into(),
            line,
            kind,
        }
    }
}

impl fmt::Display for SceneFileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
        }
        match &self.kind {
            ErrorKind::Io(err) => write!(f, ": {err}"),
            ErrorKind::Xml(message) => write!(f, ": not well-formed XML: {message}"),
            ErrorKind::Unsupported { element, what } => write!(f, ": {element}: {what}"),
            ErrorKind::Missing { element, name } => write!(f, ": {element}: needs {name}"),
            ErrorKind::Number {
                element,
                name,
                value,
            } => write!(f, ": {element}: {name} is not a finite number: {value:?}"),
            ErrorKind::Invalid { element, why } => write!(f, ": {element}: {why}"),
            ErrorKind::Obj { element, message } => {
                write!(f, ": {element}: the OBJ file does not load: {message}")
            }
            ErrorKind::NotRendered { element, why } => {
                write!(f, ": {element}: not rendered yet: {why}")
            }
        }
    }
}

impl std::error::Error for SceneFileError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match &self.kind {
            ErrorKind::Io(err) => Some(err),
            _ => None,
        }
    }
}
