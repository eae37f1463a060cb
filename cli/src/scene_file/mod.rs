//! Scene files in the subset of Mitsuba 3's XML format that the demo
//! needs: read ([`SceneFile::read`]), rendered ([`SceneFile::to_scene`])
//! and written ([`write_scene`]).
//!
//! The subset:
//!
//! - `<scene version="…">`, with `<default name="…" value="…"/>`
//!   parameters substituted for `$name` in any attribute;
//! - one `<sensor type="perspective">`: `fov` (degrees), `fov_axis` (`x`,
//!   `y`, `diagonal`, `smaller`, `larger`; `x` by default), a `to_world`
//!   `<transform>` (`lookat`, `translate`, `rotate`, `scale`, `matrix`),
//!   an `<film type="hdrfilm">` with `width` and `height` and at most a box
//!   `<rfilter>`, and a `<sampler>` with `sample_count`;
//! - `<integrator type="direct">`, with `emitter_samples` and
//!   `bsdf_samples`, which do not change the image;
//! - shapes `sphere` (`center`, `radius`), `rectangle` (`to_world`) and
//!   `obj` (`filename`, relative to the scene file; `to_world`), each with
//!   a `diffuse` BSDF (rgb or float `reflectance`), inline or by `<ref
//!   id>` to a top-level `<bsdf id>`, and at most one nested
//!   `<emitter type="area">` (`radiance`); every triangle of an emitting
//!   mesh is a light;
//! - `<emitter type="point">` with `position` and `intensity`.
//!
//! Anything else (another plugin type, an unknown parameter, a missing
//! required value, a malformed number, an OBJ file that does not load) is
//! a [`SceneFileError`] naming the file, the line and the element. Where
//! Mitsuba has a default (a sphere's `center` and `radius`, a film's size,
//! a diffuse `reflectance` of 0.5, a BSDF a shape lacks) the reader takes
//! it.

mod build;
mod element;
mod error;
mod plugins;
mod read;
mod transform;
mod write;

use std::path::{Path, PathBuf};

pub use build::Loaded;
pub use error::{ErrorKind, SceneFileError};
pub use transform::Transform;
pub use write::{SceneFiles, scene_files, write_scene};

use crate::lighting::Vec3;

/// A scene file, read: its sensor, its shapes and its point emitters, in
/// the order of the file.
///
/// # Algorithm
///
/// The XML is parsed by `roxmltree`, OBJ files by `tobj` (triangulated,
/// in f64); each element is turned into its typed value here, every
/// parameter consumed by name, so that one the reader does not know is an
/// error rather than ignored. Transforms compose as Mitsuba composes them
/// ([`Transform`]).
///
/// # Performance
///
/// Linear in the file's size and the meshes' triangles; a mesh keeps its
/// triangles, 72 bytes each. No random numbers.
///
/// # Example
///
/// ```
/// use ris_cli::scene_file::{Geometry, SceneFile};
///
/// let text = r#"<scene version="3.0.0">
///     <default name="spp" value="16"/>
///     <sensor type="perspective">
///         <float name="fov" value="45"/>
///         <transform name="to_world">
///             <lookat origin="0, -7, 5" target="0, 0, 0" up="0, 0, 1"/>
///         </transform>
///         <film type="hdrfilm">
///             <integer name="width" value="32"/>
///             <integer name="height" value="24"/>
///         </film>
///         <sampler type="independent">
///             <integer name="sample_count" value="$spp"/>
///         </sampler>
///     </sensor>
///     <shape type="sphere">
///         <point name="center" value="0, 0, 1"/>
///         <float name="radius" value="0.5"/>
///     </shape>
///     <emitter type="point">
///         <point name="position" value="1, 2, 3"/>
///         <rgb name="intensity" value="10"/>
///     </emitter>
/// </scene>"#;
/// let file = SceneFile::parse(text, "scene.xml".as_ref())?;
/// assert_eq!((file.sensor.width, file.sensor.height, file.sensor.sample_count), (32, 24, 16));
/// assert_eq!(file.shapes[0].geometry, Geometry::Sphere { centre: [0.0, 0.0, 1.0], radius: 0.5 });
/// assert_eq!(file.shapes[0].reflectance, [0.5; 3]);
/// assert_eq!(file.point_lights[0].intensity, [10.0; 3]);
/// # Ok::<(), ris_cli::scene_file::SceneFileError>(())
/// ```
///
/// # Errors
///
/// [`SceneFileError`], naming the file and the line, for anything outside
/// the subset (see the module's docs).
#[derive(Debug, Clone, PartialEq)]
pub struct SceneFile {
    /// The file it was read from.
    pub path: PathBuf,
    /// The camera, its film and its sample count.
    pub sensor: Sensor,
    /// The shapes.
    pub shapes: Vec<Shape>,
    /// The point emitters.
    pub point_lights: Vec<PointEmitter>,
}

/// A perspective sensor with its film and sampler.
#[derive(Debug, Clone, PartialEq)]
pub struct Sensor {
    /// Camera to world: the camera looks along local +z, local +y is up
    /// and local +x is the image's left.
    pub to_world: Transform,
    /// The field of view, in degrees, along `fov_axis`.
    pub fov: f64,
    /// The image axis `fov` spans.
    pub fov_axis: FovAxis,
    /// The film's width in pixels.
    pub width: usize,
    /// The film's height in pixels.
    pub height: usize,
    /// Samples per pixel.
    pub sample_count: usize,
    /// The sensor's line in the file.
    pub line: u32,
}

/// The image axis a perspective sensor's `fov` spans.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FovAxis {
    /// The width.
    X,
    /// The height.
    Y,
    /// The diagonal.
    Diagonal,
    /// The shorter side.
    Smaller,
    /// The longer side.
    Larger,
}

/// A shape, its BSDF and its emitter.
#[derive(Debug, Clone, PartialEq)]
pub struct Shape {
    /// Its geometry.
    pub geometry: Geometry,
    /// The diffuse reflectance, RGB (Mitsuba's 0.5 when the shape has no
    /// BSDF).
    pub reflectance: Vec3,
    /// The radiance of its area emitter, RGB, if it has one.
    pub radiance: Option<Vec3>,
    /// Its line in the file.
    pub line: u32,
}

/// A shape's geometry, in world space.
#[derive(Debug, Clone, PartialEq)]
pub enum Geometry {
    /// A sphere.
    Sphere {
        /// Its centre.
        centre: Vec3,
        /// Its radius.
        radius: f64,
    },
    /// Mitsuba's rectangle: the square [−1, 1]² of the plane z = 0, normal
    /// +z, mapped by `to_world`.
    Rectangle {
        /// Its transform.
        to_world: Transform,
    },
    /// A triangle mesh from an OBJ file, transformed to the world.
    Mesh {
        /// The OBJ file, as found (relative to the scene file's folder).
        filename: PathBuf,
        /// Its triangles, each three vertices, counter-clockwise about the
        /// front.
        triangles: Vec<[Vec3; 3]>,
        /// Whether it is shaded with its face normals (`face_normals`,
        /// false by default): otherwise Mitsuba interpolates vertex
        /// normals, the file's or its own.
        face_normals: bool,
    },
}

/// A point emitter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointEmitter {
    /// Where it is.
    pub position: Vec3,
    /// Its radiant intensity, RGB.
    pub intensity: Vec3,
    /// Its line in the file.
    pub line: u32,
}

impl SceneFile {
    /// Reads the scene file at `path`, and the OBJ files it names.
    ///
    /// # Errors
    ///
    /// [`SceneFileError`]: the file cannot be read ([`ErrorKind::Io`]), or
    /// anything of [`parse`](Self::parse).
    pub fn read(path: &Path) -> Result<SceneFile, SceneFileError> {
        let text = std::fs::read_to_string(path)
            .map_err(|err| SceneFileError::new(path, None, ErrorKind::Io(err)))?;
        SceneFile::parse(&text, path)
    }

    /// Reads the scene in `text`, as if from the file `path` (which names
    /// the file in errors and the folder of relative OBJ file names).
    ///
    /// # Errors
    ///
    /// [`SceneFileError`] for anything outside the subset (see the
    /// module's docs).
    pub fn parse(text: &str, path: &Path) -> Result<SceneFile, SceneFileError> {
        read::parse(text, path)
    }
}
