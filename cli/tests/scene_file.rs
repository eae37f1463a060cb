//! Scene files in Mitsuba 3's format: each element of the subset read,
//! each class of error reported with its file and line, the built-in
//! scene written and read back the same, and `ris render --scene` and
//! `--export-scene`. No statistical tests.

mod binary;

use std::fs;
use std::path::{Path, PathBuf};

use binary::{json, ris, scratch};
use ris_cli::lighting::{Camera, Scene};
use ris_cli::scene_file::{
    ErrorKind, Geometry, SceneFile, SceneFileError, scene_files, write_scene,
};

/// A sensor of 40 × 20 pixels at 8 spp, looking down at the origin from
/// (0, −7, 5), with the fov along y and a ground of half-side 100.
const SENSOR: &str = r#"<sensor type="perspective">
        <string name="fov_axis" value="y"/>
        <float name="fov" value="50"/>
        <transform name="to_world">
            <lookat origin="0, -7, 5" target="0, 0, 0" up="0, 0, 1"/>
        </transform>
        <film type="hdrfilm">
            <integer name="width" value="40"/>
            <integer name="height" value="20"/>
            <rfilter type="box"/>
        </film>
        <sampler type="independent">
            <integer name="sample_count" value="8"/>
        </sampler>
    </sensor>
    <shape type="rectangle">
        <transform name="to_world"><scale value="100"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.7"/></bsdf>
    </shape>"#;

/// A scene file of `SENSOR` and the ground, then `body`: the sensor
/// starts on line 2, the body on line 21.
fn scene(body: &str) -> String {
    format!("<scene version=\"3.0.0\">\n    {SENSOR}\n    {body}\n</scene>\n")
}

/// The line of `body`'s first line in `scene(body)`.
const BODY_LINE: u32 = 21;

fn parse(text: &str) -> Result<SceneFile, SceneFileError> {
    SceneFile::parse(text, Path::new("test.xml"))
}

fn loaded(text: &str) -> Result<ris_cli::scene_file::Loaded, SceneFileError> {
    parse(text)?.to_scene()
}

fn close(a: [f64; 3], b: [f64; 3], tolerance: f64) -> bool {
    (0..3).all(|i| (a[i] - b[i]).abs() <= tolerance * (1.0 + b[i].abs()))
}

/// The sensor's camera, film and sample count are read as Mitsuba
/// defines them, and the line count of `scene` is what `BODY_LINE` says.
#[test]
fn the_sensor_is_read() {
    let file = parse(&scene("<!-- body -->")).unwrap();
    assert_eq!(
        (
            file.sensor.width,
            file.sensor.height,
            file.sensor.sample_count
        ),
        (40, 20, 8)
    );
    assert_eq!(file.sensor.line, 2);
    let text = scene("<!-- body -->");
    let line = text
        .lines()
        .position(|l| l.contains("<!-- body -->"))
        .unwrap()
        + 1;
    assert_eq!(line as u32, BODY_LINE);
    let with_light = scene(
        r#"<emitter type="point"><point name="position" value="0, 0, 2"/><rgb name="intensity" value="1"/></emitter>"#,
    );
    let camera = *loaded(&with_light).unwrap().scene.camera();
    let expected = Camera::look_at(
        [0.0, -7.0, 5.0],
        [0.0; 3],
        [0.0, 0.0, 1.0],
        25f64.to_radians().tan(),
    )
    .unwrap();
    assert!(
        close(camera.eye, expected.eye, 1e-12) && close(camera.forward, expected.forward, 1e-12)
    );
    assert!(close(camera.up, expected.up, 1e-12) && close(camera.right, expected.right, 1e-12));
    assert!((camera.half_fov_tan - expected.half_fov_tan).abs() < 1e-12);
    // fov along x: the vertical tangent is the horizontal's times h/w.
    let along_x = with_light.replace(r#"<string name="fov_axis" value="y"/>"#, "");
    let camera = *loaded(&along_x).unwrap().scene.camera();
    assert!((camera.half_fov_tan - 25f64.to_radians().tan() * 20.0 / 40.0).abs() < 1e-12);
}

/// Every `fov_axis` spans the side it names: along y the tangent is
/// itself, along x it is scaled by h/w, along the diagonal by
/// h/√(w² + h²); on the 40 × 20 film the smaller side is y, the larger x.
#[test]
fn every_fov_axis_spans_its_side() {
    let light = r#"<emitter type="point"><point name="position" value="0, 0, 2"/><rgb name="intensity" value="1"/></emitter>"#;
    let tan = 25f64.to_radians().tan();
    for (axis, expected) in [
        ("y", tan),
        ("x", tan * 20.0 / 40.0),
        (
            "diagonal",
            tan * 20.0 / (40.0f64 * 40.0 + 20.0 * 20.0).sqrt(),
        ),
        ("smaller", tan),
        ("larger", tan * 20.0 / 40.0),
    ] {
        let text = scene(light).replace(
            r#"<string name="fov_axis" value="y"/>"#,
            &format!(r#"<string name="fov_axis" value="{axis}"/>"#),
        );
        let camera = *loaded(&text).unwrap().scene.camera();
        assert!((camera.half_fov_tan - expected).abs() < 1e-12, "{axis}");
    }
}

/// A `matrix` step is the affine map it lists, row by row, and a
/// projective one is refused.
#[test]
fn a_matrix_is_read_row_by_row() {
    let body = r#"<shape type="rectangle"><transform name="to_world">
        <matrix value="2 0 0 1  0 3 0 2  0 0 1 3  0 0 0 1"/>
    </transform></shape>"#;
    let file = parse(&scene(body)).unwrap();
    let Geometry::Rectangle { to_world } = &file.shapes[1].geometry else {
        panic!("{:?}", file.shapes[1])
    };
    assert!(close(
        to_world.point([1.0, 1.0, 1.0]),
        [3.0, 5.0, 4.0],
        1e-12
    ));
    let projective = scene(body).replace("0 0 0 1\"", "0 0 1 1\"");
    assert!(matches!(
        error_of(&projective).kind,
        ErrorKind::Invalid { .. }
    ));
}

/// Spheres take Mitsuba's defaults, rectangles and meshes their
/// transforms, BSDFs come inline or by reference, and emitters nest in
/// shapes; `$name` takes its default.
#[test]
fn every_element_of_the_subset_is_read() {
    let dir = scratch("scene-file", "elements");
    fs::write(
        dir.join("quad.obj"),
        "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n",
    )
    .unwrap();
    let text = format!(
        "<scene version=\"3.0.0\">\n<default name=\"r\" value=\"0.25\"/>\n{SENSOR}\n{}",
        r#"<bsdf type="diffuse" id="grey"><rgb name="reflectance" value="0.1, 0.2, 0.3"/></bsdf>
<integrator type="direct"><integer name="emitter_samples" value="2"/></integrator>
<shape type="sphere"/>
<shape type="sphere">
    <point name="center" x="1" y="2" z="3"/>
    <float name="radius" value="$r"/>
    <ref id="grey"/>
    <emitter type="area"><rgb name="radiance" value="4"/></emitter>
</shape>
<shape type="rectangle">
    <transform name="to_world">
        <rotate x="1" angle="90"/>
        <translate value="0, 0, 2"/>
    </transform>
</shape>
<shape type="obj">
    <string name="filename" value="quad.obj"/>
    <transform name="to_world"><scale x="2"/><translate x="1"/></transform>
    <emitter type="area"><rgb name="radiance" value="1, 2, 3"/></emitter>
</shape>
<emitter type="point">
    <point name="position" value="1 2 3"/>
    <rgb name="intensity" value="5, 6, 7"/>
</emitter>
</scene>"#
    );
    let file = SceneFile::parse(&text, &dir.join("scene.xml")).unwrap();
    let shapes = &file.shapes;
    assert_eq!(shapes.len(), 5);
    // The ground of SENSOR, then the body's.
    assert_eq!(
        shapes[1].geometry,
        Geometry::Sphere {
            centre: [0.0; 3],
            radius: 1.0
        }
    );
    assert_eq!(
        (shapes[1].reflectance, shapes[1].radiance),
        ([0.5; 3], None)
    );
    assert_eq!(
        shapes[2].geometry,
        Geometry::Sphere {
            centre: [1.0, 2.0, 3.0],
            radius: 0.25
        }
    );
    assert_eq!(
        (shapes[2].reflectance, shapes[2].radiance),
        ([0.1, 0.2, 0.3], Some([4.0; 3]))
    );
    let Geometry::Rectangle { to_world } = &shapes[3].geometry else {
        panic!("{:?}", shapes[3])
    };
    // Rotated a quarter turn about x, then lifted: local +y goes to +z.
    assert!(close(
        to_world.point([0.0, 1.0, 0.0]),
        [0.0, 0.0, 3.0],
        1e-12
    ));
    let Geometry::Mesh {
        filename,
        triangles,
        ..
    } = &shapes[4].geometry
    else {
        panic!("{:?}", shapes[4])
    };
    assert_eq!(filename, Path::new("quad.obj"));
    // The quad, triangulated; x scaled by 2, then moved by 1.
    assert_eq!(triangles.len(), 2);
    assert!(
        close(triangles[0][1], [3.0, 0.0, 0.0], 1e-12),
        "{triangles:?}"
    );
    assert_eq!(shapes[4].radiance, Some([1.0, 2.0, 3.0]));
    assert_eq!(file.point_lights.len(), 1);
    assert_eq!(file.point_lights[0].position, [1.0, 2.0, 3.0]);
    assert_eq!(file.point_lights[0].intensity, [5.0, 6.0, 7.0]);
    fs::remove_dir_all(dir).unwrap();
}

/// The error of `text`, with its line.
fn error_of(text: &str) -> SceneFileError {
    match loaded(text) {
        Ok(_) => panic!("read and built:\n{text}"),
        Err(err) => err,
    }
}

/// An element, a plugin type or a parameter outside the subset is an
/// Unsupported error naming the element, the file and its line.
#[test]
fn what_is_outside_the_subset_is_an_error() {
    for (body, element) in [
        (r#"<shape type="cube"/>"#, r#"<shape type="cube">"#),
        (r#"<texture type="bitmap"/>"#, r#"<texture type="bitmap">"#),
        (r#"<emitter type="envmap"/>"#, r#"<emitter type="envmap">"#),
        (
            r#"<integrator type="path"/>"#,
            r#"<integrator type="path">"#,
        ),
        (
            r#"<shape type="sphere"><bsdf type="conductor"/></shape>"#,
            r#"<bsdf type="conductor">"#,
        ),
        (
            r#"<shape type="sphere"><float name="sharpness" value="1"/></shape>"#,
            r#"<shape type="sphere">"#,
        ),
        (
            r#"<shape type="sphere"><spectrum name="x" value="1"/></shape>"#,
            r#"<spectrum name="x">"#,
        ),
    ] {
        let err = error_of(&scene(body));
        assert!(
            matches!(err.kind, ErrorKind::Unsupported { .. }),
            "{body}: {err:?}"
        );
        assert_eq!(err.line, Some(BODY_LINE), "{body}: {err}");
        let message = err.to_string();
        assert!(
            message.starts_with(&format!("test.xml:{BODY_LINE}: {element}")),
            "{message}"
        );
    }
}

/// A required parameter or attribute that is missing is a Missing error
/// naming it.
#[test]
fn a_missing_value_is_an_error() {
    for (body, name) in [
        (
            r#"<emitter type="point"><rgb name="intensity" value="1"/></emitter>"#,
            "position",
        ),
        (r#"<shape type="obj"/>"#, "filename"),
        (
            r#"<shape type="sphere"><float name="radius" value="$big"/></shape>"#,
            "$big",
        ),
        (
            r#"<shape type="sphere"><float value="1"/></shape>"#,
            "the attribute name",
        ),
        (
            r#"<shape type="sphere"><emitter type="area"/></shape>"#,
            "radiance",
        ),
    ] {
        let err = error_of(&scene(body));
        assert!(
            matches!(err.kind, ErrorKind::Missing { .. }),
            "{body}: {err:?}"
        );
        assert_eq!(err.line, Some(BODY_LINE), "{body}: {err}");
        assert!(err.to_string().contains(name), "{err}");
    }
    let no_fov = scene("").replace(r#"<float name="fov" value="50"/>"#, "");
    assert!(matches!(error_of(&no_fov).kind, ErrorKind::Missing { .. }));
    let err = error_of("<scene version=\"3.0.0\"/>");
    assert!(err.to_string().contains("perspective"), "{err}");
}

/// A value that is not a finite number of the kind asked for is a Number
/// error with the text found.
#[test]
fn a_malformed_number_is_an_error() {
    for body in [
        r#"<shape type="sphere"><float name="radius" value="1.x"/></shape>"#,
        r#"<shape type="sphere"><float name="radius" value="nan"/></shape>"#,
        r#"<shape type="sphere"><float name="radius" value="1e999"/></shape>"#,
        r#"<shape type="sphere"><point name="center" value="1, 2"/></shape>"#,
        r#"<emitter type="point"><point name="position" x="one"/><rgb name="intensity" value="1"/></emitter>"#,
        r#"<shape type="sphere"><integer name="radius" value="1.5"/></shape>"#,
    ] {
        let err = error_of(&scene(body));
        assert!(
            matches!(err.kind, ErrorKind::Number { .. }),
            "{body}: {err:?}"
        );
        assert_eq!(err.line, Some(BODY_LINE), "{body}: {err}");
    }
}

/// An OBJ file that does not load (missing, without triangles, or with a
/// face past its vertices) is an Obj error naming the OBJ file.
#[test]
fn an_obj_that_does_not_load_is_an_error() {
    let dir = scratch("scene-file", "obj");
    fs::write(dir.join("empty.obj"), "# nothing\n").unwrap();
    fs::write(dir.join("past.obj"), "v 0 0 0\nv 1 0 0\nf 1 2 9\n").unwrap();
    for name in ["missing.obj", "empty.obj", "past.obj"] {
        let body = format!(r#"<shape type="obj"><string name="filename" value="{name}"/></shape>"#);
        let err = SceneFile::parse(&scene(&body), &dir.join("scene.xml")).unwrap_err();
        assert!(matches!(err.kind, ErrorKind::Obj { .. }), "{name}: {err:?}");
        assert_eq!(
            (err.file.clone(), err.line),
            (dir.join(name), Some(BODY_LINE)),
            "{err}"
        );
    }
    fs::remove_dir_all(dir).unwrap();
}

/// Text that is not well-formed XML is an Xml error with the parser's
/// position; a file that cannot be read is an Io error.
#[test]
fn bad_xml_and_unreadable_files_are_errors() {
    let err = parse("<scene version=\"3.0.0\">\n<shape type=\"sphere\">\n</scene>").unwrap_err();
    assert!(matches!(err.kind, ErrorKind::Xml(_)), "{err:?}");
    assert!(err.to_string().contains("3:"), "{err}");
    let err = SceneFile::read(Path::new("/nonexistent/scene.xml")).unwrap_err();
    assert!(matches!(err.kind, ErrorKind::Io(_)), "{err:?}");
    assert!(
        err.to_string().starts_with("/nonexistent/scene.xml: "),
        "{err}"
    );
}

/// Values that are numbers but cannot be used are Invalid errors.
#[test]
fn unusable_values_are_errors() {
    for body in [
        r#"<shape type="sphere"><float name="radius" value="-1"/></shape>"#,
        r#"<shape type="sphere"><bsdf type="diffuse"><rgb name="reflectance" value="-0.1"/></bsdf></shape>"#,
        r#"<shape type="rectangle"><transform name="to_world"><lookat origin="0,0,0" target="0,0,0"/></transform></shape>"#,
        r#"<shape type="rectangle"><transform name="to_world"><rotate angle="3"/></transform></shape>"#,
        r#"<shape type="sphere"><bsdf type="diffuse"/><bsdf type="diffuse"/></shape>"#,
    ] {
        let err = error_of(&scene(body));
        assert!(
            matches!(err.kind, ErrorKind::Invalid { .. }),
            "{body}: {err:?}"
        );
        assert!(err.line.is_some_and(|l| l >= BODY_LINE), "{body}: {err}");
    }
    let scaled = scene(r#"<emitter type="point"><point name="position" value="0,0,2"/><rgb name="intensity" value="1"/></emitter>"#)
        .replace("<lookat", "<scale value=\"2\"/><lookat");
    let err = error_of(&scaled);
    assert!(
        matches!(err.kind, ErrorKind::Invalid { .. }) && err.line == Some(2),
        "{err:?}"
    );
    let dark = scene(
        r#"<emitter type="point"><point name="position" value="0,0,2"/><rgb name="intensity" value="0"/></emitter>"#,
    );
    assert!(matches!(error_of(&dark).kind, ErrorKind::Invalid { .. }));
}

/// What the demo's geometry cannot render yet is a NotRendered error
/// naming the element: never dropped. Among them: a mesh without face
/// normals (with or without an emitter), an emitting mesh that reflects
/// or reaches the ground, a mesh of another grey than the ground's, and
/// an emitting mesh beside a point light.
#[test]
fn what_the_demo_cannot_render_is_an_error() {
    let dir = scratch("scene-file", "not-rendered");
    fs::write(dir.join("tri.obj"), "v 0 0 1\nv 1 0 1\nv 0 1 1\nf 1 2 3\n").unwrap();
    let light = r#"<emitter type="point"><point name="position" value="0,0,2"/><rgb name="intensity" value="1"/></emitter>"#;
    let sphere_light = r#"<shape type="sphere"><point name="center" value="0,0,2"/><float name="radius" value="0.1"/><bsdf type="diffuse"><rgb name="reflectance" value="0"/></bsdf><emitter type="area"><rgb name="radiance" value="1"/></emitter></shape>"#;
    fs::write(dir.join("low.obj"), "v 0 0 1\nv 1 0 1\nv 0 1 0\nf 1 2 3\n").unwrap();
    let faceted = r#"<boolean name="face_normals" value="true"/>"#;
    let black = r#"<bsdf type="diffuse"><rgb name="reflectance" value="0"/></bsdf>"#;
    let glow = r#"<emitter type="area"><rgb name="radiance" value="1"/></emitter>"#;
    let grey = r#"<bsdf type="diffuse"><rgb name="reflectance" value="0.7"/></bsdf>"#;
    for (body, element) in [
        (format!(r#"<shape type="obj"><string name="filename" value="tri.obj"/>{grey}</shape>{light}"#), "obj"),
        (format!(r#"<shape type="obj"><string name="filename" value="tri.obj"/>{black}{glow}</shape>"#), "obj"),
        (format!(r#"<shape type="obj"><string name="filename" value="tri.obj"/>{faceted}{glow}</shape>"#), "obj"),
        (format!(r#"<shape type="obj"><string name="filename" value="low.obj"/>{faceted}{black}{glow}</shape>"#), "obj"),
        (format!(r#"<shape type="obj"><string name="filename" value="tri.obj"/>{faceted}<bsdf type="diffuse"><rgb name="reflectance" value="0.3"/></bsdf></shape>{light}"#), "obj"),
        (format!(r#"<shape type="obj"><string name="filename" value="tri.obj"/>{faceted}{black}{glow}</shape>{light}"#), "point"),
        (format!(r#"<shape type="rectangle"><transform name="to_world"><translate z="1"/></transform></shape>{light}"#), "rectangle"),
        (r#"<shape type="rectangle"><transform name="to_world"><translate z="1"/></transform><bsdf type="diffuse"><rgb name="reflectance" value="0"/></bsdf><emitter type="area"><rgb name="radiance" value="1"/></emitter></shape>"#.to_string(), "rectangle"),
        (format!("{light}{sphere_light}"), "point"),
        (r#"<shape type="sphere"><point name="center" value="0,0,2"/><float name="radius" value="0.1"/><emitter type="area"><rgb name="radiance" value="1"/></emitter></shape>"#.to_string(), "sphere"),
        (format!(r#"<shape type="sphere"><bsdf type="diffuse"><rgb name="reflectance" value="0.3"/></bsdf></shape>{light}"#), "sphere"),
        (r#"<emitter type="point"><point name="position" value="0,0,-1"/><rgb name="intensity" value="1"/></emitter>"#.to_string(), "point"),
    ] {
        let err = SceneFile::parse(&scene(&body), &dir.join("scene.xml")).unwrap().to_scene().unwrap_err();
        assert!(matches!(err.kind, ErrorKind::NotRendered { .. }), "{body}: {err:?}");
        assert!(err.to_string().contains(&format!("type=\"{element}\"")), "{err}");
        assert!(err.to_string().contains("not rendered yet"), "{err}");
        assert!(err.line.is_some_and(|l| l >= BODY_LINE), "{err}");
    }
    // No ground; a ground the camera sees past; a grey that is not grey.
    let no_ground = scene(light)
        .replace(r#"<shape type="rectangle">"#, r#"<shape type="sphere">"#)
        .replace(
            r#"<transform name="to_world"><scale value="100"/></transform>"#,
            "",
        );
    let small_ground = scene(light).replace(r#"<scale value="100"/>"#, r#"<scale value="3"/>"#);
    let coloured = scene(light).replace(r#"value="0.7""#, r#"value="0.7, 0.6, 0.7""#);
    let skyward = scene(light).replace(r#"target="0, 0, 0""#, r#"target="0, 10, 5""#);
    for text in [no_ground, small_ground, coloured, skyward] {
        let err = error_of(&text);
        assert!(matches!(err.kind, ErrorKind::NotRendered { .. }), "{err:?}");
    }
    fs::remove_dir_all(dir).unwrap();
}

/// The scene `scene`, written at `size` and `spp` and read back, is the
/// same scene: the lights' positions and radii and the occluders exactly
/// (each number is written in its shortest round-trip form), intensities
/// and the camera to 1e-12, and the same reference image to 1e-9.
fn round_trip(scene: &Scene, size: (usize, usize), spp: usize) {
    let text = write_scene(scene, size, spp, "round trip -- checked").unwrap();
    let read = parse(&text).unwrap().to_scene().unwrap();
    assert_eq!((read.size, read.spp), (size, spp));
    let back = &read.scene;
    assert_eq!(back.lights().len(), scene.lights().len());
    for (a, b) in back.lights().iter().zip(scene.lights()) {
        assert_eq!((a.position, a.radius), (b.position, b.radius));
        assert!(close(a.intensity, b.intensity, 1e-12), "{a:?} vs {b:?}");
        assert!(
            (a.power - b.power).abs() <= 1e-12 * b.power,
            "{a:?} vs {b:?}"
        );
    }
    assert_eq!(back.occluders(), scene.occluders());
    assert_eq!(back.albedo(), scene.albedo());
    let (a, b) = (back.camera(), scene.camera());
    assert_eq!(a.eye, b.eye);
    for (u, v) in [(a.forward, b.forward), (a.right, b.right), (a.up, b.up)] {
        assert!(close(u, v, 1e-12), "{a:?} vs {b:?}");
    }
    assert!((a.half_fov_tan - b.half_fov_tan).abs() < 1e-12);
    let (x, y) = (back.reference(24, 16), scene.reference(24, 16));
    for (p, q) in x.pixels.iter().zip(&y.pixels) {
        assert!(close(*p, *q, 1e-9), "{p:?} vs {q:?}");
    }
}

/// The built-in scene, with point lights and with spherical ones, and
/// at a later frame of moving lights, reads back the same.
#[test]
fn the_built_in_scene_reads_back_the_same() {
    round_trip(&Scene::new(50, 3), (64, 48), 32);
    round_trip(&Scene::new(8, 2).with_light_radius(0.2), (32, 32), 4);
    round_trip(&Scene::new(20, 1).at_frame(7), (16, 40), 1);
    // A scene read from a file writes back the same too.
    let text = write_scene(&Scene::new(5, 9), (20, 20), 2, "").unwrap();
    round_trip(
        &parse(&text).unwrap().to_scene().unwrap().scene,
        (20, 20),
        2,
    );
}

fn path_str(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// `--export-scene` writes the scene of the run's flags at the frame its
/// image shows, which `--scene` renders to the same image as the built-in
/// scene at the same seed.
#[test]
fn the_command_exports_and_renders_a_scene() {
    let dir = scratch("scene-file", "command");
    let xml: PathBuf = dir.join("scene.xml");
    let flags = [
        "--lights",
        "6",
        "--light-radius",
        "0.1",
        "--size",
        "12x10",
        "--spp",
        "3",
    ];
    let mut args = vec!["render", "--export-scene", path_str(&xml), "--json"];
    args.extend(flags);
    args.extend(["--motion", "--frames", "4"]);
    let report = json(&args);
    assert_eq!(report["frame"], 3);
    assert_eq!(
        (report["lights"].as_u64(), report["spp"].as_u64()),
        (Some(6), Some(3))
    );
    let read = SceneFile::read(&xml).unwrap().to_scene().unwrap();
    let moved = Scene::new(6, 1).with_light_radius(0.1).at_frame(3);
    assert_eq!(read.scene.lights()[5].position, moved.lights()[5].position);
    assert_eq!((read.size, read.spp), ((12, 10), 3));
    // The file's scene renders as the built-in one at frame 0: the same
    // PNG for the same seed.
    let still = dir.join("still.xml");
    let mut args = vec!["render", "--export-scene", path_str(&still)];
    args.extend(flags);
    assert!(ris(&args).status.success());
    let (a, b) = (dir.join("a.png"), dir.join("b.png"));
    let mut built_in = vec!["render", "--out", path_str(&a), "--json"];
    built_in.extend(flags);
    let from_file = [
        "render",
        "--scene",
        path_str(&still),
        "--out",
        path_str(&b),
        "--json",
    ];
    let (x, y) = (json(&built_in), json(&from_file));
    assert_eq!(fs::read(&a).unwrap(), fs::read(&b).unwrap());
    assert_eq!(
        (y["width"].as_u64(), y["spp"].as_u64(), y["lights"].as_u64()),
        (Some(12), Some(3), Some(6))
    );
    // A sphere's intensity comes back as π r² L: the same to rounding.
    let (p, q) = (x["mse"].as_f64().unwrap(), y["mse"].as_f64().unwrap());
    assert!((p - q).abs() <= 1e-9 * p, "{p} vs {q}");
    fs::remove_dir_all(dir).unwrap();
}

/// `--scene` refuses the flags of the built-in scene and a file it cannot
/// read, with usage status 2 and the file's line; `--export-scene` needs
/// `.xml` and leaves nothing behind when refused.
#[test]
fn the_command_refuses_what_does_not_apply() {
    let dir = scratch("scene-file", "refuses");
    let xml = dir.join("scene.xml");
    fs::write(&xml, scene(r#"<shape type="cube"/>"#)).unwrap();
    let out = ris(&[
        "render",
        "--scene",
        path_str(&xml),
        "--out",
        path_str(&dir.join("x.png")),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let message = String::from_utf8_lossy(&out.stderr);
    assert!(
        message.contains(&format!("scene.xml:{BODY_LINE}: <shape type=\"cube\">")),
        "{message}"
    );
    fs::write(&xml, scene(r#"<emitter type="point"><point name="position" value="0,0,2"/><rgb name="intensity" value="1"/></emitter>"#)).unwrap();
    for flags in [
        ["--lights", "3"],
        ["--light-radius", "0.1"],
        ["--reference", "r.png"],
    ] {
        let mut args = vec!["render", "--scene", path_str(&xml)];
        args.extend(flags);
        let out = ris(&args);
        assert_eq!(out.status.code(), Some(2), "{flags:?}");
        assert!(
            String::from_utf8_lossy(&out.stderr).contains(flags[0]),
            "{flags:?}"
        );
    }
    let wrong = dir.join("scene.txt");
    let out = ris(&[
        "render",
        "--lights",
        "3",
        "--export-scene",
        path_str(&wrong),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(!wrong.exists());
    // A write that fails is status 1, never reported as done.
    let nowhere = dir.join("missing-folder/scene.xml");
    let out = ris(&[
        "render",
        "--lights",
        "3",
        "--export-scene",
        path_str(&nowhere),
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--export-scene"));
    assert!(out.stdout.is_empty());
    // So is a write that fails after the checks: a full device.
    let out = ris(&["render", "--lights", "3", "--export-scene", "/dev/full"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("/dev/full"));
    assert!(out.stdout.is_empty());
    fs::remove_dir_all(dir).unwrap();
}

/// `--export-scene -` writes the file to standard output, whole, and its
/// report to standard error; `--json` beside it is refused.
#[test]
fn the_scene_can_go_to_standard_output() {
    let out = ris(&[
        "render",
        "--lights",
        "3",
        "--size",
        "8x8",
        "--export-scene",
        "-",
    ]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let read = parse(&text).unwrap().to_scene().unwrap();
    assert_eq!((read.scene.lights().len(), read.size), (3, (8, 8)));
    assert!(String::from_utf8_lossy(&out.stderr).contains("written to standard output"));
    let out = ris(&["render", "--lights", "3", "--export-scene", "-", "--json"]);
    assert_eq!(out.status.code(), Some(2));
}

/// A mesh none of whose triangles has an area is an Invalid error; a
/// mesh with face normals renders: the occluder's triangles shade and
/// shadow, the emitter's are its lights.
#[test]
fn meshes_with_face_normals_render() {
    let dir = scratch("scene-file", "meshes");
    fs::write(dir.join("flat.obj"), "v 0 0 1\nv 1 0 1\nv 2 0 1\nf 1 2 3\n").unwrap();
    fs::write(
        dir.join("light.obj"),
        "v 0 0 2\nv 0 1 2\nv 1 0 2\nf 1 2 3\n",
    )
    .unwrap();
    fs::write(
        dir.join("block.obj"),
        "v 0 0 1\nv 1 0 1\nv 0 1 1\nf 1 2 3\n",
    )
    .unwrap();
    let faceted = r#"<boolean name="face_normals" value="true"/>"#;
    let emitter = r#"<bsdf type="diffuse"><rgb name="reflectance" value="0"/></bsdf><emitter type="area"><rgb name="radiance" value="1, 2, 3"/></emitter>"#;
    let flat = format!(
        r#"<shape type="obj"><string name="filename" value="flat.obj"/>{faceted}{emitter}</shape>"#
    );
    let err = SceneFile::parse(&scene(&flat), &dir.join("scene.xml"))
        .unwrap()
        .to_scene()
        .unwrap_err();
    assert!(matches!(err.kind, ErrorKind::Invalid { .. }), "{err:?}");
    let body = format!(
        r#"<shape type="obj"><string name="filename" value="light.obj"/>{faceted}{emitter}</shape>
    <shape type="obj"><string name="filename" value="block.obj"/>{faceted}<bsdf type="diffuse"><rgb name="reflectance" value="0.7"/></bsdf></shape>"#
    );
    let read = SceneFile::parse(&scene(&body), &dir.join("scene.xml"))
        .unwrap()
        .to_scene()
        .unwrap();
    let meshes = read.scene.meshes().unwrap();
    assert_eq!((read.scene.light_count(), meshes.triangles().len()), (1, 2));
    assert_eq!(meshes.radiance(0), [1.0, 2.0, 3.0]);
    // The light faces down (its vertices turn clockwise seen from above).
    assert_eq!(meshes.triangles()[0].normal, [0.0, 0.0, -1.0]);
    let image = read.scene.reference(8, 8);
    assert!(
        image
            .pixels
            .iter()
            .flatten()
            .all(|c| c.is_finite() && *c >= 0.0)
    );
    assert!(image.pixels.iter().any(|p| p[2] > 0.0));
    fs::remove_dir_all(dir).unwrap();
}

/// The emissive-mesh scene, written with its OBJ files and read back, is
/// the same scene: every triangle exactly (its vertices are written in
/// their shortest round-trip form), the same radiances, and the same
/// reference image to 1e-9; `write_scene` alone refuses it, for it
/// cannot hold the OBJ files.
#[test]
fn the_mesh_scene_reads_back_the_same() {
    let scene = Scene::with_mesh_lights(300, 4);
    assert!(write_scene(&scene, (20, 16), 2, "").is_err());
    let dir = scratch("scene-file", "mesh-round-trip");
    let files = scene_files(&scene, (20, 16), 2, "round trip", "bulbs").unwrap();
    for (name, text) in &files.obj {
        fs::write(dir.join(name), text).unwrap();
    }
    let path = dir.join("bulbs.xml");
    fs::write(&path, &files.xml).unwrap();
    let read = SceneFile::read(&path).unwrap().to_scene().unwrap();
    let (a, b) = (read.scene.meshes().unwrap(), scene.meshes().unwrap());
    assert_eq!(a.triangles(), b.triangles());
    assert_eq!(a.shapes(), b.shapes());
    assert_eq!(read.scene.light_count(), scene.light_count());
    let (x, y) = (read.scene.reference(20, 16), scene.reference(20, 16));
    for (p, q) in x.pixels.iter().zip(&y.pixels) {
        assert!(close(*p, *q, 1e-9), "{p:?} vs {q:?}");
    }
    fs::remove_dir_all(dir).unwrap();
}

/// `ris render --mesh-lights N --export-scene` writes the scene file and
/// its OBJ files beside it, which `--scene` renders to the same PNG as
/// the built-in mesh scene; standard output cannot take the OBJ files,
/// and `--lights` does not apply.
#[test]
fn the_command_exports_the_mesh_scene() {
    let dir = scratch("scene-file", "mesh-command");
    let xml = dir.join("bulbs.xml");
    let flags = ["--mesh-lights", "200", "--size", "12x10", "--spp", "2"];
    let mut args = vec!["render", "--export-scene", path_str(&xml), "--json"];
    args.extend(flags);
    let report = json(&args);
    assert!(report["lights"].as_u64().unwrap() >= 200, "{report}");
    for k in 0..9 {
        assert!(dir.join(format!("bulbs-mesh{k}.obj")).is_file(), "{k}");
    }
    let (a, b) = (dir.join("a.png"), dir.join("b.png"));
    let mut built_in = vec!["render", "--out", path_str(&a)];
    built_in.extend(flags);
    assert!(ris(&built_in).status.success());
    let from_file = ["render", "--scene", path_str(&xml), "--out", path_str(&b)];
    assert!(ris(&from_file).status.success());
    assert_eq!(fs::read(&a).unwrap(), fs::read(&b).unwrap());
    let mut to_stdout = vec!["render", "--export-scene", "-"];
    to_stdout.extend(flags);
    let out = ris(&to_stdout);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("OBJ files"));
    // BSDF candidates can hit emitting triangles: mis applies, to the
    // built-in mesh scene and to a file's.
    let mis = dir.join("mis.png");
    let mut mis_args = vec!["render", "--method", "mis", "--out", path_str(&mis)];
    mis_args.extend(flags);
    assert!(ris(&mis_args).status.success());
    let from_file = [
        "render",
        "--scene",
        path_str(&xml),
        "--method",
        "mis",
        "--out",
        path_str(&mis),
    ];
    assert!(ris(&from_file).status.success());
    let with_lights = ris(&["render", "--mesh-lights", "200", "--lights", "5"]);
    assert_eq!(with_lights.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&with_lights.stderr).contains("--lights does not apply"));
    fs::remove_dir_all(dir).unwrap();
}
