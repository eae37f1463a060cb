//! Agreement with Mitsuba 3: the demo's exact light and Mitsuba's own
//! render of the same exported scene file, in linear radiance.
//!
//! Three scenes are written by `write_scene` (or `scene_files`, with the
//! OBJ files of the emissive-mesh scene) and compared with the demo's
//! scene itself, so that a fault of the writer fails the test; two more,
//! `tests/mitsuba/handwritten.xml` and `tests/mitsuba/panel.xml` (open
//! meshes, one-sided), are read by `SceneFile`, and their demo's scene
//! is what the reader makes of them. Each file is rendered by
//! Mitsuba (`scalar_rgb`,
//! the `direct` integrator, a box filter) in P = 32 independent passes of
//! S spp each, by `tests/mitsuba/render.py`. The demo's reference takes
//! each pixel's centre, Mitsuba's box filter its whole square; so the
//! demo's side is `Scene::reference_box_filtered`, its exact light at one
//! uniform point of each pixel per pass (seed j for pass j), also
//! unbiased for the pixel's mean over its area.
//!
//! The statistic: for each 4 × 4 block of pixels and each channel, pass
//! j gives the difference D_j of the two block means. Under agreement
//! the D_j are independent with mean 0 and, being means of 16·S Mitsuba
//! samples and 16 demo points, close to normal, so that `t = D̄ /
//! (s_D / √P)` follows Student's t with P − 1 = 31 degrees of freedom.
//! Each |t| is held to the two-sided quantile at ALPHA = 1e-6. Tests in
//! this file: 3 exported scenes × 64 blocks × 3 channels, a hand-written
//! file's 60 blocks × 3 channels and the panel's 64 × 3, 948 t-tests, so
//! that a false alarm anywhere has probability at most 9.48e-4
//! (Bonferroni).
//!
//! The agreement tests need Mitsuba (`pip install -r
//! cli/tests/mitsuba/requirements.txt`) and are ignored by default; run
//! them with `RIS_MITSUBA_PYTHON=<python> cargo test --release -p ris-cli
//! --test mitsuba -- --ignored` (docs/scenes.md).

#[path = "../../tests/common/mod.rs"]
mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use ris_cli::lighting::{Scene, Vec3};
use ris_cli::scene_file::{SceneFile, scene_files, write_scene};

/// P: independent passes of each side.
const PASSES: usize = 32;
/// The image of the exported scenes: small, so that the passes stay
/// cheap.
const SIZE: (usize, usize) = (32, 32);
/// Pixels per side of a block.
const BLOCK: usize = 4;
/// Strata per side of a partially occluded spherical light, per pass
/// (and, squared, the samples per pixel of the triangle lights).
const STRATA: usize = 4;
/// Mitsuba's samples per pixel and pass of the emissive-mesh scene.
const MESH_SPP: usize = 256;

/// `P(|T| ≥ t)` for Student's t with `df` degrees of freedom:
/// `I_x(df/2, 1/2)` at `x = df / (df + t²)`, the regularised incomplete
/// beta function by Simpson's rule (its integrand is smooth on [0, x] for
/// `df ≥ 2`).
fn t_two_sided(t: f64, df: usize) -> f64 {
    let (a, b) = (df as f64 / 2.0, 0.5);
    let x = df as f64 / (df as f64 + t * t);
    let ln_beta = common::ln_gamma(a) + common::ln_gamma(b) - common::ln_gamma(a + b);
    let integrand = |w: f64| ((a - 1.0) * w.ln() + (b - 1.0) * (1.0 - w).ln() - ln_beta).exp();
    common::simpson(integrand, 0.0, x, 20_000)
}

/// The `t` with `P(|T| ≥ t) = alpha`.
fn t_critical(df: usize, alpha: f64) -> f64 {
    common::critical_value(|t| t_two_sided(t, df), alpha)
}

/// The quantile matches the tables: t₃₁ at 0.05 two-sided is 2.0395, at
/// 0.001 it is 3.6335.
#[test]
fn the_t_quantile_matches_the_tables() {
    assert!((t_critical(31, 0.05) - 2.0395).abs() < 1e-3);
    assert!((t_critical(31, 0.001) - 3.6335).abs() < 1e-3);
}

/// A `.npy` file of little-endian f64 in C order: its shape and values.
fn read_npy(path: &Path) -> (Vec<usize>, Vec<f64>) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(&bytes[..6], b"\x93NUMPY", "not a .npy file");
    let (len, start) = match bytes[6] {
        1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
        _ => (
            u32::from_le_bytes(bytes[8..12].try_into().unwrap()) as usize,
            12,
        ),
    };
    let header = std::str::from_utf8(&bytes[start..start + len]).unwrap();
    assert!(header.contains("'descr': '<f8'"), "{header}");
    assert!(header.contains("'fortran_order': False"), "{header}");
    let shape_text = header
        .split("'shape': (")
        .nth(1)
        .unwrap()
        .split(')')
        .next()
        .unwrap();
    let shape: Vec<usize> = shape_text
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| s.parse().unwrap())
        .collect();
    let data: Vec<f64> = bytes[start + len..]
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect();
    assert_eq!(data.len(), shape.iter().product::<usize>(), "{header}");
    (shape, data)
}

/// The reader takes the shape and the values of a file numpy writes
/// (`np.save` of `np.arange(6.0).reshape(1, 2, 3)`, its bytes).
#[test]
fn npy_files_read_back() {
    let mut bytes = b"\x93NUMPY\x01\x00".to_vec();
    let mut header = "{'descr': '<f8', 'fortran_order': False, 'shape': (1, 2, 3), }".to_string();
    while !(10 + header.len() + 1).is_multiple_of(64) {
        header.push(' ');
    }
    header.push('\n');
    bytes.extend((header.len() as u16).to_le_bytes());
    bytes.extend(header.as_bytes());
    for i in 0..6 {
        bytes.extend((i as f64).to_le_bytes());
    }
    let path = std::env::temp_dir().join(format!("ris-npy-{}.npy", std::process::id()));
    std::fs::write(&path, bytes).unwrap();
    let (shape, data) = read_npy(&path);
    std::fs::remove_file(&path).unwrap();
    assert_eq!(shape, [1, 2, 3]);
    assert_eq!(data, [0.0, 1.0, 2.0, 3.0, 4.0, 5.0]);
}

/// Mitsuba's P passes of the scene file at `path`, of `size`, S spp
/// each, as P images of linear RGB, row-major; its `.npy` goes to `out`.
fn mitsuba_passes(path: &Path, out: &Path, size: (usize, usize), spp: usize) -> Vec<Vec<Vec3>> {
    let python = std::env::var("RIS_MITSUBA_PYTHON").unwrap_or_else(|_| "python3".into());
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/mitsuba/render.py");
    let status = Command::new(&python)
        .arg(&script)
        .arg(path)
        .arg(out)
        .args(["--passes", &PASSES.to_string(), "--spp", &spp.to_string()])
        .status()
        .unwrap_or_else(|e| {
            panic!("{python}: {e} (set RIS_MITSUBA_PYTHON to a Python with Mitsuba)")
        });
    assert!(status.success(), "{python} {}: {status}", script.display());
    let (shape, data) = read_npy(out);
    assert_eq!(shape, [PASSES, size.1, size.0, 3]);
    data.chunks_exact(size.0 * size.1 * 3)
        .map(|pass| pass.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect())
        .collect()
}

/// The worst block and channel: its |t|, the block, the channel and the
/// two sides' means over the passes.
#[derive(Debug)]
#[allow(dead_code)] // Read through Debug, in the failure's message.
struct Worst {
    t: f64,
    block: (usize, usize),
    channel: usize,
    mitsuba: f64,
    demo: f64,
}

/// A scratch folder for scene `name`.
fn folder(name: &str) -> PathBuf {
    let folder = std::env::temp_dir().join(format!("ris-mitsuba-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&folder).unwrap();
    folder
}

/// Renders the scene file at `path` with Mitsuba at `spp` per pass, and
/// `scene`, the demo's scene of that file, with its box-filtered
/// reference, both at `size`, and returns the largest |t| of every
/// block and channel (see the file's docs).
fn worst_disagreement(path: &Path, scene: &Scene, size: (usize, usize), spp: usize) -> Worst {
    let out = std::env::temp_dir().join(format!("ris-mitsuba-{}-passes.npy", std::process::id()));
    let mitsuba = mitsuba_passes(path, &out, size, spp);
    std::fs::remove_file(&out).unwrap();
    let demo: Vec<Vec<Vec3>> = (0..PASSES as u64)
        .map(|j| scene.reference_box_filtered(size, STRATA, j).pixels)
        .collect();
    let mut worst = Worst {
        t: 0.0,
        block: (0, 0),
        channel: 0,
        mitsuba: 0.0,
        demo: 0.0,
    };
    for by in 0..size.1 / BLOCK {
        for bx in 0..size.0 / BLOCK {
            for channel in 0..3 {
                let block_mean = |image: &[Vec3]| {
                    let mut sum = 0.0;
                    for y in by * BLOCK..(by + 1) * BLOCK {
                        for x in bx * BLOCK..(bx + 1) * BLOCK {
                            sum += image[y * size.0 + x][channel];
                        }
                    }
                    sum / (BLOCK * BLOCK) as f64
                };
                let m: Vec<f64> = mitsuba.iter().map(|p| block_mean(p)).collect();
                let d: Vec<f64> = demo.iter().map(|p| block_mean(p)).collect();
                let diff: Vec<f64> = m.iter().zip(&d).map(|(a, b)| a - b).collect();
                let n = PASSES as f64;
                let mean = diff.iter().sum::<f64>() / n;
                let var = diff.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
                let t = if var > 0.0 {
                    mean.abs() / (var / n).sqrt()
                } else if mean == 0.0 {
                    0.0
                } else {
                    f64::INFINITY
                };
                if t > worst.t {
                    worst = Worst {
                        t,
                        block: (bx, by),
                        channel,
                        mitsuba: m.iter().sum::<f64>() / n,
                        demo: d.iter().sum::<f64>() / n,
                    };
                }
            }
        }
    }
    worst
}

/// Asserts that Mitsuba's render of the file at `path` agrees with the
/// demo's `scene` in every block and channel.
fn assert_agrees(name: &str, path: &Path, scene: &Scene, size: (usize, usize), spp: usize) {
    let critical = t_critical(PASSES - 1, common::ALPHA);
    let worst = worst_disagreement(path, scene, size, spp);
    eprintln!(
        "{name}: worst |t| {:.3} of at most {critical:.3}: {worst:?}",
        worst.t
    );
    assert!(
        worst.t <= critical,
        "{name}: |t| {:.3} > {critical:.3}: {worst:?}",
        worst.t
    );
}

/// The built-in scene, 1 000 point lights of seed 1 over the ground and
/// the five occluders: Mitsuba's render and the demo's exact light agree
/// in every block and channel. Mitsuba picks one of the 1 000 lights
/// uniformly, their powers spanning three decades, so that its samples
/// have heavy tails: at 64 spp a pass the worst |t| was 4.26 (a block
/// mean 15 % low, within the noise), at 512 it is 2.4, the D_j closer to
/// normal.
#[test]
#[ignore = "needs Mitsuba 3: RIS_MITSUBA_PYTHON=<python> ... -- --ignored (docs/scenes.md)"]
fn mitsuba_agrees_on_the_built_in_scene() {
    assert_exported_agrees("built-in", &Scene::new(1000, 1), 512);
}

/// Sixteen spherical lights of radius 0.25 (penumbrae, lights the camera
/// sees, and BSDF sampling in Mitsuba's MIS): Mitsuba's render and the
/// demo's reference agree in every block and channel.
#[test]
#[ignore = "needs Mitsuba 3: RIS_MITSUBA_PYTHON=<python> ... -- --ignored (docs/scenes.md)"]
fn mitsuba_agrees_with_spherical_lights() {
    assert_exported_agrees("spheres", &Scene::new(16, 1).with_light_radius(0.25), 64);
}

/// A scene file written by hand, with what the exporter never writes
/// (`fov` along x, a 40 × 24 film, a rotated and scaled ground, a BSDF
/// by reference, float reflectances): the demo's scene of it, as the
/// reader reads it, and Mitsuba's render of the file agree in every block
/// and channel.
#[test]
#[ignore = "needs Mitsuba 3: RIS_MITSUBA_PYTHON=<python> ... -- --ignored (docs/scenes.md)"]
fn mitsuba_agrees_on_a_handwritten_file() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/mitsuba/handwritten.xml");
    let read = SceneFile::read(&path).unwrap().to_scene().unwrap();
    assert_eq!(read.size, (40, 24));
    assert_agrees("handwritten", &path, &read.scene, read.size, read.spp);
}

/// Exports `scene` at `SIZE` and `spp` and asserts that Mitsuba's render
/// of the file agrees with the demo's scene itself, so that a fault of
/// the writer shows as a fault of the file.
fn assert_exported_agrees(name: &str, scene: &Scene, spp: usize) {
    let folder = folder(name);
    let path = folder.join("scene.xml");
    std::fs::write(&path, write_scene(scene, SIZE, spp, name).unwrap()).unwrap();
    assert_agrees(name, &path, scene, SIZE, spp);
    std::fs::remove_dir_all(&folder).unwrap();
}

/// Open meshes, `tests/mitsuba/panel.xml`: an emitting square that faces
/// the camera and a wall that turns its front away from it. Mitsuba's
/// area emitter and diffuse BSDF are one-sided, so the ground behind the
/// panel is dark and the camera sees the wall's back black; the demo's
/// scene of the file, as the reader reads it, and Mitsuba's render agree
/// in every block and channel. (In the closed bulbs of the mesh scene a
/// back face is never seen, by the camera or by a lit point: the demo
/// emitting from both sides passed the emissive-mesh test, and failed
/// this one with |t| = 211; shading the wall's back as a diffuse surface
/// failed it with |t| = 27.9.) Its worst |t| at 64 spp was 2.78.
#[test]
#[ignore = "needs Mitsuba 3: RIS_MITSUBA_PYTHON=<python> ... -- --ignored (docs/scenes.md)"]
fn mitsuba_agrees_on_one_sided_meshes() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/mitsuba/panel.xml");
    let read = SceneFile::read(&path).unwrap().to_scene().unwrap();
    assert_agrees("panel", &path, &read.scene, read.size, read.spp);
}

/// The built-in scene of emissive meshes, 10 080 emitting triangles in
/// eight bulbs over the ground and a torus of 2 304 occluding triangles,
/// exported with its OBJ files: Mitsuba's render and the demo's
/// reference agree in every block and channel. Mitsuba picks one of the
/// eight bulbs uniformly and a triangle in proportion to area, with BSDF
/// samples under MIS, so that its samples have heavy tails: at 64 spp a
/// pass the worst |t| was 2.77, in a block whose two means differed by
/// 28 %; at 256 it is 2.83, where they differ by 3 %. The
/// demo's side takes 16 guided samples per pixel and pass. Shown to
/// fail: the writer doubling the first bulb's radiance gave |t| = 24.5.
#[test]
#[ignore = "needs Mitsuba 3: RIS_MITSUBA_PYTHON=<python> ... -- --ignored (docs/scenes.md)"]
fn mitsuba_agrees_on_emissive_meshes() {
    let scene = Scene::with_mesh_lights(10_000, 1);
    assert!(scene.light_count() >= 10_000);
    let folder = folder("meshes");
    let path = folder.join("meshes.xml");
    let files = scene_files(&scene, SIZE, MESH_SPP, "meshes", "meshes").unwrap();
    for (name, text) in &files.obj {
        std::fs::write(folder.join(name), text).unwrap();
    }
    std::fs::write(&path, files.xml).unwrap();
    assert_agrees("meshes", &path, &scene, SIZE, MESH_SPP);
    std::fs::remove_dir_all(&folder).unwrap();
}
