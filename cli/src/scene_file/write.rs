//! The demo's scene written as a Mitsuba 3 scene file.

use std::fmt::Write;

use super::build::ground_corners;
use crate::lighting::{Scene, Vec3, add};

/// How much larger than the patch of ground the camera sees the exported
/// ground rectangle is: room for a renderer's rounding at its edges.
const GROUND_MARGIN: f64 = 1.25;

/// The scene `scene` rendered at `size` (width, height) with `spp`
/// samples per pixel, as the text of a Mitsuba 3 scene file that
/// [`SceneFile`](super::SceneFile) reads back to the same scene, with
/// `note` as a comment at its top.
///
/// # Algorithm
///
/// The camera becomes a perspective sensor (`fov_axis` y, `fov = 2
/// atan t`, a `lookat` from the eye along its forward, with its up), its
/// film a box-filtered `hdrfilm` and its sample count the `$spp` default;
/// the ground a rectangle in z = 0 scaled to 1.25 times the largest
/// coordinate of the ground the camera sees (the demo's ground is
/// infinite, but nothing else of it is seen or lit); the occluders
/// spheres; point lights point emitters of their intensity, spherical
/// lights spheres with an area emitter of radiance `I / (π r²)` and a
/// black diffuse BSDF (the demo's lights only emit); every surface a
/// diffuse BSDF of the scene's grey albedo; and the integrator `direct`.
/// Numbers are written in the shortest form that reads back to the same
/// `f64`.
///
/// # Performance
///
/// About 200 bytes per light. No random numbers.
///
/// # Example
///
/// ```
/// use ris_cli::lighting::Scene;
/// use ris_cli::scene_file::{SceneFile, write_scene};
///
/// let scene = Scene::new(3, 1);
/// let text = write_scene(&scene, (64, 48), 16, "three lights").unwrap();
/// let read = SceneFile::parse(&text, "scene.xml".as_ref()).unwrap().to_scene().unwrap();
/// assert_eq!(read.scene.lights()[2].position, scene.lights()[2].position);
/// assert_eq!((read.size, read.spp), ((64, 48), 16));
/// ```
///
/// # Errors
///
/// When the camera sees past the ground's horizon: no finite rectangle
/// then stands for the infinite ground (the message says so); and, for
/// `write_scene`, when the scene has meshes, which need their OBJ files
/// ([`scene_files`]).
pub fn write_scene(
    scene: &Scene,
    size: (usize, usize),
    spp: usize,
    note: &str,
) -> Result<String, String> {
    if scene.meshes().is_some() {
        return Err(
            "the scene has triangle meshes, which go in OBJ files beside the scene file (scene_files)"
                .into(),
        );
    }
    scene_files(scene, size, spp, note, "").map(|files| files.xml)
}

/// A scene written as files: the scene file's text, and each mesh's OBJ
/// file, by name (relative to the scene file's folder), made by
/// [`scene_files`] (whose example shows it). The caller writes the OBJ
/// files first, so that a scene file written names only whole ones.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneFiles {
    /// The scene file.
    pub xml: String,
    /// The OBJ files it names, as (file name, text).
    pub obj: Vec<(String, String)>,
}

/// The scene `scene` as [`write_scene`] writes it, and its triangle
/// meshes too: mesh k as the OBJ file `{stem}-mesh{k}.obj`, one vertex
/// line per corner of each triangle (in the shortest form that reads back
/// to the same `f64`, so that the triangles read back exactly), named by
/// a `<shape type="obj">` with `face_normals` (the demo shades with face
/// normals) and either the scene's diffuse BSDF, or a black one and an
/// area emitter of the mesh's radiance.
///
/// # Performance
///
/// About 200 bytes per light or triangle. No random numbers.
///
/// # Example
///
/// ```
/// use ris_cli::lighting::Scene;
/// use ris_cli::scene_file::scene_files;
///
/// let scene = Scene::with_mesh_lights(100, 1);
/// let files = scene_files(&scene, (32, 24), 4, "bulbs", "bulbs").unwrap();
/// assert_eq!(files.obj.len(), 9);
/// assert_eq!(files.obj[8].0, "bulbs-mesh8.obj");
/// assert!(files.xml.contains(r#"<string name="filename" value="bulbs-mesh0.obj"/>"#));
/// ```
///
/// # Errors
///
/// As [`write_scene`].
pub fn scene_files(
    scene: &Scene,
    (width, height): (usize, usize),
    spp: usize,
    note: &str,
    stem: &str,
) -> Result<SceneFiles, String> {
    let camera = scene.camera();
    let corners = ground_corners(camera, (width, height)).ok_or(
        "the camera sees past the ground's horizon: no rectangle stands for the infinite ground",
    )?;
    let reach = corners
        .iter()
        .flat_map(|c| [c[0].abs(), c[1].abs()])
        .fold(0.0, f64::max);
    let half = (reach * GROUND_MARGIN).ceil().max(1.0);
    let mut out = String::new();
    // `--` may not appear in an XML comment.
    let note = note.replace("--", "- -");
    let fov = 2.0 * camera.half_fov_tan.atan().to_degrees();
    let target = add(camera.eye, camera.forward);
    // Writing into a String cannot fail.
    let _ = write!(
        out,
        r#"<?xml version="1.0" encoding="utf-8"?>
<!-- {note} -->
<scene version="3.0.0">
    <default name="spp" value="{spp}"/>
    <integrator type="direct"/>
    <sensor type="perspective">
        <string name="fov_axis" value="y"/>
        <float name="fov" value="{fov}"/>
        <transform name="to_world">
            <lookat origin="{}" target="{}" up="{}"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="{width}"/>
            <integer name="height" value="{height}"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <bsdf type="diffuse" id="surface">
        <rgb name="reflectance" value="{albedo}"/>
    </bsdf>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="{half}" y="{half}"/>
        </transform>
        <ref id="surface"/>
    </shape>
"#,
        triple(camera.eye),
        triple(target),
        triple(camera.up),
        albedo = scene.albedo(),
    );
    for sphere in scene.occluders() {
        let _ = write!(
            out,
            r#"    <shape type="sphere">
        <point name="center" value="{}"/>
        <float name="radius" value="{}"/>
        <ref id="surface"/>
    </shape>
"#,
            triple(sphere.centre),
            sphere.radius
        );
    }
    for light in scene.lights() {
        let _ = if light.radius == 0.0 {
            write!(
                out,
                r#"    <emitter type="point">
        <point name="position" value="{}"/>
        <rgb name="intensity" value="{}"/>
    </emitter>
"#,
                triple(light.position),
                triple(light.intensity)
            )
        } else {
            write!(
                out,
                r#"    <shape type="sphere">
        <point name="center" value="{}"/>
        <float name="radius" value="{}"/>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0"/>
        </bsdf>
        <emitter type="area">
            <rgb name="radiance" value="{}"/>
        </emitter>
    </shape>
"#,
                triple(light.position),
                light.radius,
                triple(light.radiance())
            )
        };
    }
    let mut obj = Vec::new();
    for (k, (range, radiance)) in scene
        .meshes()
        .map_or(&[][..], |m| m.shapes())
        .iter()
        .enumerate()
    {
        let meshes = scene.meshes().expect("a mesh was listed");
        let name = format!("{stem}-mesh{k}.obj");
        let mut text = format!("# {note}\n");
        for t in &meshes.triangles()[range.clone()] {
            for v in t.vertices() {
                let _ = writeln!(text, "v {} {} {}", v[0], v[1], v[2]);
            }
        }
        for f in 0..range.len() {
            let _ = writeln!(text, "f {} {} {}", 3 * f + 1, 3 * f + 2, 3 * f + 3);
        }
        let material = match radiance {
            None => r#"        <ref id="surface"/>"#.to_string(),
            Some(l) => format!(
                r#"        <bsdf type="diffuse">
            <rgb name="reflectance" value="0"/>
        </bsdf>
        <emitter type="area">
            <rgb name="radiance" value="{}"/>
        </emitter>"#,
                triple(*l)
            ),
        };
        let _ = write!(
            out,
            r#"    <shape type="obj">
        <string name="filename" value="{name}"/>
        <boolean name="face_normals" value="true"/>
{material}
    </shape>
"#
        );
        obj.push((name, text));
    }
    out.push_str("</scene>\n");
    Ok(SceneFiles { xml: out, obj })
}

/// `x, y, z`, each in the shortest form that reads back to itself.
fn triple(v: Vec3) -> String {
    format!("{}, {}, {}", v[0], v[1], v[2])
}
