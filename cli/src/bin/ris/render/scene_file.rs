//! `ris render --scene FILE.xml` and `--export-scene FILE.xml`: scenes in
//! Mitsuba 3's format, read in place of the built-in scene, and the scene
//! a run renders written out.

use std::io::Write;
use std::path::Path;

use ris_cli::lighting::Scene;
use ris_cli::scene_file::{SceneFile, scene_files};
use serde::Serialize;

use super::Args;
use crate::error::CliError;
use crate::output::{self, Channel, Target};

/// The flags that describe the built-in scene, by clap id, which a scene
/// file replaces.
const BUILT_IN_ONLY: [&str; 2] = ["lights", "light_radius"];

/// The run's flags and scene: the built-in scene of `--lights`,
/// `--light-radius` and `--seed`, or `--scene`'s, whose film size and
/// sample count stand for `--size` and `--spp` unless those are given.
/// The flags returned describe the scene (`lights` its count,
/// `light_radius` its largest light's radius), so that the checks and
/// reports that read them speak of it.
pub fn scene_of(args: &Args, given: &[String]) -> Result<(Args, Scene), CliError> {
    let refuse = |with: &str, why: &str| match BUILT_IN_ONLY
        .iter()
        .find(|f| given.iter().any(|g| g == *f))
    {
        Some(flag) => Err(CliError::usage(format!(
            "--{} does not apply with {with}: {why}",
            flag.replace('_', "-")
        ))),
        None => Ok(()),
    };
    if let Some(triangles) = args.mesh_lights {
        refuse("--mesh-lights", "the bulbs' triangles are the lights")?;
        let scene = Scene::with_mesh_lights(triangles, args.seed);
        let mut args = args.clone();
        args.lights = scene.light_count();
        args.triangle_lights = true;
        return Ok((args, scene));
    }
    let Some(path) = &args.scene else {
        let scene = Scene::new(args.lights, args.seed).with_light_radius(args.light_radius);
        return Ok((args.clone(), scene));
    };
    refuse("--scene", "the scene file gives the lights")?;
    if args.reference.is_some() {
        return Err(CliError::usage(
            "--reference does not apply with --scene: a stored reference names the built-in scene it was made for",
        ));
    }
    let loaded = SceneFile::read(path)
        .and_then(|file| file.to_scene())
        .map_err(|err| CliError::usage(format!("--scene: {err}")))?;
    let mut args = args.clone();
    if !given.iter().any(|g| g == "size") {
        args.size = loaded.size;
    }
    if !given.iter().any(|g| g == "spp") {
        args.spp = loaded.spp;
    }
    args.lights = loaded.scene.light_count();
    args.triangle_lights = loaded.scene.triangle_light_count() > 0;
    let lights = loaded.scene.lights();
    args.light_radius = lights.iter().map(|l| l.radius).fold(0.0, f64::max);
    Ok((args, loaded.scene))
}

/// The report of `--export-scene --json`.
#[derive(Debug, Serialize)]
struct Exported {
    /// Where the scene file went: its path, or `-`.
    export_scene: String,
    /// The frame written.
    frame: usize,
    lights: usize,
    width: usize,
    height: usize,
    spp: usize,
}

/// The frame whose scene the run's image shows: the last of `--frames`
/// when the lights move, else frame 0.
pub fn frame_shown(args: &Args) -> usize {
    if args.motion { args.frames - 1 } else { 0 }
}

/// Writes `scene` at the frame the run's image shows, at `--size` and
/// `--spp`, to `--export-scene` as a Mitsuba 3 scene file, whole or not
/// at all, and reports it.
pub fn export(scene: &Scene, args: &Args, target: &Target) -> Result<(), CliError> {
    let frame = frame_shown(args);
    let source = match (&args.scene, args.mesh_lights) {
        (Some(path), _) => format!("the scene of {}", path.display()),
        (None, Some(triangles)) => format!(
            "the built-in scene of emissive meshes, {} triangles asked for, {} made, seed {}",
            triangles, args.lights, args.seed
        ),
        (None, None) => format!(
            "the built-in scene of {} lights, light radius {}, seed {}",
            args.lights, args.light_radius, args.seed
        ),
    };
    let note = format!(
        "Written by ris render: {source}, at frame {frame}{}, {}x{} pixels, {} spp.",
        if args.motion {
            " (the lights move between frames; this is the last one rendered)"
        } else {
            ""
        },
        args.size.0,
        args.size.1,
        args.spp
    );
    let stem = match target.path() {
        Some(path) => path
            .file_stem()
            .map_or("scene".into(), |s| s.to_string_lossy()),
        None => "scene".into(),
    };
    let files = scene_files(&scene.at_frame(frame), args.size, args.spp, &note, &stem)
        .map_err(|why| CliError::usage(format!("--export-scene: {why}")))?;
    // The meshes first, beside the scene file: a scene file written names
    // only OBJ files written whole.
    if !files.obj.is_empty() {
        let Some(path) = target.path() else {
            return Err(CliError::usage(
                "--export-scene: a scene with meshes needs a file, not -, for its OBJ files go beside it",
            ));
        };
        let folder = path.parent().unwrap_or(Path::new(""));
        for (name, text) in &files.obj {
            let obj = Target::new("--export-scene", &folder.join(name)).with_format("obj");
            obj.check()?;
            obj.write(text.as_bytes())?;
        }
    }
    target.write(files.xml.as_bytes())?;
    let report = Exported {
        export_scene: target.to_string(),
        frame,
        lights: scene.light_count(),
        width: args.size.0,
        height: args.size.1,
        spp: args.spp,
    };
    if args.json {
        return output::print_json(&report);
    }
    Channel::beside(&[target]).print(|text| {
        writeln!(
            text,
            "the scene at frame {frame} ({} lights, {}x{}, {} spp) written to {}",
            report.lights,
            report.width,
            report.height,
            report.spp,
            target.place()
        )
    })
}
