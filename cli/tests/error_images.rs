//! The error images of `ris render --method all`: one per method, all on
//! the one colour scale that the run states, and checked before the run;
//! and the usage errors of `--convergence`.

mod binary;

use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

use binary::{listing, ris};
use ris_cli::lighting::{Frames, Method, Scene, luminance};

/// The colour map the binary draws with (it depends on nothing else), to
/// read the error images back.
#[path = "../src/bin/ris/colormap.rs"]
#[allow(dead_code)]
mod colormap;

/// A fresh folder for one test.
fn scratch(test: &str) -> PathBuf {
    binary::scratch("errors", test)
}

/// A PNG: its size, its samples scaled to [0, 1], and its text
/// chunks.
struct Png {
    width: usize,
    height: usize,
    samples: Vec<f64>,
    text: Vec<(String, String)>,
}

fn read_png(path: &Path) -> Png {
    let file = fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .unwrap();
    let mut data = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut data).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb, "{}", path.display());
    let samples = match info.bit_depth {
        png::BitDepth::Eight => data[..info.buffer_size()]
            .iter()
            .map(|&b| b as f64 / 255.0)
            .collect(),
        png::BitDepth::Sixteen => data[..info.buffer_size()]
            .chunks_exact(2)
            .map(|b| u16::from_be_bytes([b[0], b[1]]) as f64 / 65535.0)
            .collect(),
        depth => panic!("{}: depth {depth:?}", path.display()),
    };
    let text = reader
        .info()
        .uncompressed_latin1_text
        .iter()
        .map(|t| (t.keyword.clone(), t.text.clone()))
        .collect();
    Png {
        width: info.width as usize,
        height: info.height as usize,
        samples,
        text,
    }
}

/// Rec. 709 luminance.
fn lum(c: &[f64]) -> f64 {
    0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]
}

/// The t in [0, 1] whose viridis colour is nearest an error image's pixel
/// (in 1/900 steps; neighbouring steps differ by at most one level).
fn colour_to_t(pixel: &[f64], table: &[[u8; 3]]) -> f64 {
    let distance = |c: &[u8; 3]| {
        (0..3)
            .map(|i| (c[i] as f64 - pixel[i] * 255.0).powi(2))
            .sum::<f64>()
    };
    let best = (0..table.len())
        .min_by(|&a, &b| distance(&table[a]).total_cmp(&distance(&table[b])))
        .unwrap();
    best as f64 / (table.len() - 1) as f64
}

/// `ris render --method all` writes `out-<method>-error.png` beside every
/// `out-<method>.png`, the same width, its colour bar under it, and every one of them is
/// `viridis(|lum(pixel) − lum(reference)| / scale)` with the one scale the
/// JSON states: the test undoes the equal-time image's tone mapping
/// (Reinhard, gamma 2.2, the reference's exposure 0.5 / its median lit luminance),
/// takes its luminance error against the 16-bit linear reference, and
/// compares it with the colour read back from the error image. Away from
/// near-white pixels (where 8 bits say little about the radiance) the
/// undoing is good to about 1% of a pixel's luminance, far below the
/// scale at 4 spp: the mean gap measured 0.001 of the map for every method,
/// and must be under 0.01, with 99% of pixels within 0.05. A method drawn
/// on its own scale (its own 99th percentile) gave a mean gap of 0.058 for
/// `ris`, and fails. Light sampling's errors at --spp (its equal-ray
/// render, which a seed fixes) set the scale at their 99th percentile,
/// recomputed here from the library's render of the same seed: the
/// nearest rank, with 4 of 480 pixels above it.
#[test]
fn every_error_image_is_on_the_stated_scale() {
    let dir = scratch("scale");
    let out = dir.join("out.png");
    let reference = dir.join("reference.png");
    let args = [
        "render",
        "--method",
        "all",
        "--size",
        "24x20",
        "--lights",
        "30",
        "--spp",
        "4",
        "--json",
        "--out",
        out.to_str().unwrap(),
        "--reference",
        reference.to_str().unwrap(),
    ];
    let run = ris(&args);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    let scale = report["error_scale"].as_f64().unwrap();
    assert!(scale > 0.0 && scale.is_finite(), "{scale}");
    let linear = read_png(&reference);
    let top: f64 = linear
        .text
        .iter()
        .find(|(k, _)| k == "ris-scale")
        .unwrap()
        .1
        .parse()
        .unwrap();
    let reference_pixels: Vec<Vec<f64>> = linear
        .samples
        .chunks_exact(3)
        .map(|c| c.iter().map(|v| v * top).collect())
        .collect();
    // The median lit luminance of the reference sets the exposure.
    let mut lit: Vec<f64> = (reference_pixels.iter().map(|c| lum(c)))
        .filter(|&l| l > 0.0)
        .collect();
    lit.sort_by(f64::total_cmp);
    let exposure = 0.5 / lit[lit.len() / 2];
    let table: Vec<[u8; 3]> = (0..=900)
        .map(|i| colormap::viridis(i as f64 / 900.0))
        .collect();
    let methods: Vec<&str> = report["rows"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|r| r["equal"] == "time")
        .map(|r| r["method"].as_str().unwrap())
        .collect();
    assert_eq!(methods, ["is", "ris", "ris-k", "reuse", "spatiotemporal"]);
    for method in methods {
        let image = read_png(&dir.join(format!("out-{method}.png")));
        let error = read_png(&dir.join(format!("out-{method}-error.png")));
        // The map, then its colour bar: a tick row and 4 rows of bar.
        assert_eq!((error.width, error.height), (24, 20 + 5), "{method}");
        assert_eq!((image.width, image.height), (24, 20), "{method}");
        let mut gaps = Vec::new();
        let mut saturated = 0;
        for ((shown, colour), exact) in image
            .samples
            .chunks_exact(3)
            .zip(error.samples.chunks_exact(3))
            .zip(&reference_pixels)
        {
            let t = colour_to_t(colour, &table);
            if t == 1.0 {
                saturated += 1;
            }
            if shown.iter().any(|&x| x > 0.97) {
                continue;
            }
            let radiance: Vec<f64> = shown
                .iter()
                .map(|&x| {
                    let v = x.powf(2.2);
                    v / (1.0 - v) / exposure
                })
                .collect();
            let expected = ((lum(&radiance) - lum(exact)).abs() / scale).min(1.0);
            gaps.push((expected - t).abs());
        }
        assert!(gaps.len() > 400, "{method}: {} pixels compared", gaps.len());
        let mean_gap = gaps.iter().sum::<f64>() / gaps.len() as f64;
        let near = gaps.iter().filter(|&&g| g < 0.05).count() as f64 / gaps.len() as f64;
        assert!(mean_gap < 0.01, "{method}: mean gap {mean_gap}");
        assert!(near > 0.99, "{method}: {near} of pixels within 0.05");
        // Every method's image is darker than its scale somewhere.
        assert!(saturated < gaps.len(), "{method}: all saturated");
    }
    // The scale is the nearest-rank 99th percentile of light sampling's
    // errors at --spp, its equal-ray render (seed 1 + 11): of 480 pixels
    // the 476th smallest, so that 4 lie above it.
    let scene = Scene::new(30, 1);
    let exact = scene.reference(24, 20);
    let frames = Frames::ONE;
    let is = scene.render_frames(Method::LightSampling, (24, 20), 4, frames, 12, &|_, _| {});
    let mut errors: Vec<f64> = (is.pixels.iter().zip(&exact.pixels))
        .map(|(a, b)| (luminance(*a) - luminance(*b)).abs())
        .collect();
    errors.sort_by(f64::total_cmp);
    assert_eq!(scale, errors[475], "{scale} against {errors:?}");
    assert!(errors[476] > scale, "{errors:?}");
}

/// The text table states the scale in a header line, the same number the
/// JSON gives for the same run (same seed, reference rendered afresh).
#[test]
fn the_table_states_the_scale() {
    let dir = scratch("table");
    let out = dir.join("out.png");
    let args = [
        "render",
        "--method",
        "all",
        "--size",
        "16x16",
        "--lights",
        "20",
        "--spp",
        "4",
        "--out",
        out.to_str().unwrap(),
    ];
    let json = ris(&[&args[..], &["--json"]].concat());
    assert!(json.status.success());
    let report: serde_json::Value = serde_json::from_slice(&json.stdout).unwrap();
    let scale = report["error_scale"].as_f64().unwrap();
    let table = ris(&args);
    assert!(table.status.success());
    let text = String::from_utf8(table.stdout).unwrap();
    let line = text
        .lines()
        .find(|l| l.starts_with("error images"))
        .unwrap_or_else(|| panic!("no scale line in\n{text}"));
    assert!(line.contains("out-<method>-error.png"), "{line}");
    let stated: f64 = line
        .split("linear from 0 to ")
        .nth(1)
        .and_then(|rest| rest.split_whitespace().next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no scale in {line}"));
    assert!(
        (stated / scale - 1.0).abs() < 1e-3,
        "{stated} against {scale}"
    );
    let mut want: Vec<String> = ["is", "ris", "ris-k", "reuse", "spatiotemporal"]
        .iter()
        .flat_map(|m| [format!("out-{m}.png"), format!("out-{m}-error.png")])
        .chain(["out-reference.png".to_string()])
        .collect();
    want.sort();
    assert_eq!(listing(&dir), want);
}

/// An error image's path that cannot be written (here a folder) fails
/// before the long run: status 1, one line naming it, and no image written.
#[test]
fn an_unwritable_error_image_fails_first() {
    let dir = scratch("unwritable");
    fs::create_dir(dir.join("out-ris-error.png")).unwrap();
    let out = dir.join("out.png");
    let run = ris(&[
        "render",
        "--method",
        "all",
        "--size",
        "8x8",
        "--lights",
        "4",
        "--out",
        out.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(1), "{stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    assert!(stderr.contains("out-ris-error.png"), "{stderr}");
    assert!(run.stdout.is_empty());
    assert_eq!(listing(&dir), ["out-ris-error.png"]);
}

/// `--convergence` refuses, as a usage error (status 2, one line on
/// standard error, nothing written): `--out -` (the plot goes beside
/// --out), `--reference -`, and `--method` (it renders every method).
#[test]
fn convergence_usage_errors() {
    let dir = scratch("usage");
    let out = dir.join("out.png");
    let out = out.to_str().unwrap();
    let cases: [(&[&str], &str); 4] = [
        (&["--out", "-"], "--out -"),
        (&["--out", "-", "--json"], "--out -"),
        (&["--out", out, "--reference", "-"], "--reference -"),
        (&["--out", out, "--method", "ris"], "--method"),
    ];
    for (extra, mentions) in cases {
        let args = [
            &["render", "--convergence", "--size", "8x8", "--lights", "4"][..],
            extra,
        ]
        .concat();
        let run = Command::new(env!("CARGO_BIN_EXE_ris"))
            .args(&args)
            .current_dir(&dir)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(2), "{args:?}: {stderr}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "{args:?}: {stderr}");
        assert!(stderr.contains(mentions), "{args:?}: {stderr}");
        assert!(run.stdout.is_empty(), "{args:?}");
        assert!(listing(&dir).is_empty(), "{args:?}: {:?}", listing(&dir));
    }
}
