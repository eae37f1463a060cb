//! `ris render`: direct lighting from many lights, RIS against light
//! sampling at equal time and at equal shadow-ray count.

use std::fs::File;
use std::path::{Path, PathBuf};
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};
use ris_cli::lighting::{Image, Method, Scene, luminance};
use serde::Serialize;

/// The methods `ris render` knows.
#[derive(Debug, Clone, Copy, PartialEq, clap::ValueEnum)]
enum MethodName {
    /// Light sampling: one light ∝ power, one shadow ray.
    Is,
    /// RIS over M candidate lights, one shadow ray.
    Ris,
    /// RIS with K draws, K shadow rays.
    RisK,
    /// RIS then spatial reuse over neighbouring pixels.
    Reuse,
    /// RIS over light and BSDF candidates, balance heuristic (spherical
    /// lights: --light-radius).
    Mis,
    /// Every method, at equal time and at equal shadow-ray count.
    All,
}

/// Flags of `ris render`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// L, the number of lights.
    #[arg(long, default_value = "1000", value_parser = super::args::positive, allow_negative_numbers = true)]
    lights: usize,
    /// Make every light a sphere of this radius (0 to 0.25; 0 for point
    /// lights), so that BSDF candidates can hit them; at most 64 lights.
    #[arg(long, default_value = "0", value_parser = light_radius, allow_negative_numbers = true)]
    light_radius: f64,
    /// The estimator, or `all` to compare them.
    #[arg(long, value_enum, default_value = "ris")]
    method: MethodName,
    /// M, candidate lights per estimate.
    #[arg(long, default_value = "32", value_parser = super::args::positive, allow_negative_numbers = true)]
    m: usize,
    /// BSDF candidates per estimate for `mis`, beside the --m light
    /// candidates.
    #[arg(long, default_value = "8", value_parser = super::args::positive, allow_negative_numbers = true)]
    bsdf_m: usize,
    /// K, draws per candidate set for `ris-k`: 1, 2, 4 or 8.
    #[arg(long, default_value = "4", value_parser = draws, allow_negative_numbers = true)]
    draws: usize,
    /// Estimates per pixel (for `all`: light sampling's, which sets the
    /// time and shadow-ray budgets).
    #[arg(long, default_value = "64", value_parser = super::args::positive, allow_negative_numbers = true)]
    spp: usize,
    /// Neighbours merged per pixel by `reuse`.
    #[arg(long, default_value = "5", value_parser = super::args::positive, allow_negative_numbers = true)]
    neighbours: usize,
    /// The reuse radius in pixels.
    #[arg(long, default_value = "10")]
    radius: f64,
    /// Normalise reuse by 1/ΣM (biased) instead of 1/Z.
    #[arg(long)]
    biased: bool,
    /// Extra busy work per shadow ray, in nanoseconds: a stand-in for
    /// tracing against real geometry (the scene's five spheres cost little).
    #[arg(long, default_value = "0", value_parser = nanoseconds, allow_negative_numbers = true)]
    shadow_ray_ns: f64,
    /// The image size, as WIDTHxHEIGHT.
    #[arg(long, default_value = "256x256", value_parser = size)]
    size: (usize, usize),
    /// The seed of the lights' placement and of the estimates.
    #[arg(long, default_value = "1", value_parser = super::args::seed, allow_negative_numbers = true)]
    seed: u64,
    /// Where to write the PNG (for `all`, the equal-time images and the
    /// tone-mapped reference go beside it, suffixed with the method).
    #[arg(long, default_value = "out.png")]
    out: PathBuf,
    /// A reference image made by an earlier `--method all` (16-bit PNG
    /// with its scale); rendered and written there when it does not exist.
    #[arg(long)]
    reference: Option<PathBuf>,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    json: bool,
}

fn nanoseconds(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(x) if x >= 0.0 && x.is_finite() => Ok(x),
        _ => Err("must be a number of nanoseconds, 0 or more".into()),
    }
}

fn light_radius(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(r) if (0.0..=MAX_LIGHT_RADIUS).contains(&r) => Ok(r),
        _ => Err(format!("must be a radius from 0 to {MAX_LIGHT_RADIUS}")),
    }
}

/// The largest --light-radius: lights stand at least 0.3 above the ground.
const MAX_LIGHT_RADIUS: f64 = 0.25;
/// The most spherical lights: they are intersected one by one.
const MAX_AREA_LIGHTS: usize = 64;

fn draws(text: &str) -> Result<usize, String> {
    match text.trim().parse::<usize>() {
        Ok(k @ (1 | 2 | 4 | 8)) => Ok(k),
        _ => Err("must be 1, 2, 4 or 8".into()),
    }
}

fn size(text: &str) -> Result<(usize, usize), String> {
    let parse = |s: &str| {
        s.trim()
            .parse::<usize>()
            .ok()
            .filter(|&n| (1..=8192).contains(&n))
    };
    match text.split_once(['x', 'X']) {
        Some((w, h)) => match (parse(w), parse(h)) {
            (Some(w), Some(h)) => Ok((w, h)),
            _ => Err("each side must be 1 to 8192 pixels".into()),
        },
        None => Err("must be WIDTHxHEIGHT, such as 256x256".into()),
    }
}

#[derive(Debug, Serialize)]
struct Row {
    method: &'static str,
    /// "time" or "rays": which budget the row is matched to.
    equal: &'static str,
    spp: usize,
    seconds: f64,
    shadow_rays: u64,
    mse: f64,
    relative_mse: f64,
    mse_vs_is: f64,
}

#[derive(Debug, Serialize)]
struct Report {
    lights: usize,
    light_radius: f64,
    rows: Vec<Row>,
}

impl Args {
    fn method(&self, name: MethodName) -> Method {
        match name {
            MethodName::Is => Method::LightSampling,
            MethodName::Ris => Method::Ris { candidates: self.m },
            MethodName::RisK => Method::RisK {
                candidates: self.m,
                draws: self.draws,
            },
            MethodName::Mis => Method::Mis {
                light_candidates: self.m,
                bsdf_candidates: self.bsdf_m,
                weights: ris::MisWeights::Balance,
            },
            MethodName::Reuse | MethodName::All => Method::Reuse {
                candidates: self.m,
                neighbours: self.neighbours,
                radius: self.radius,
                cap: 20 * self.m as u64,
                biased: self.biased,
            },
        }
    }
}

fn label(name: MethodName, biased: bool) -> &'static str {
    match (name, biased) {
        (MethodName::Is, _) => "is",
        (MethodName::Ris, _) => "ris",
        (MethodName::RisK, _) => "ris-k",
        (MethodName::Mis, _) => "mis",
        (MethodName::Reuse | MethodName::All, false) => "reuse",
        (MethodName::Reuse | MethodName::All, true) => "reuse-biased",
    }
}

/// Renders and times one image.
fn timed(
    scene: &Scene,
    method: Method,
    (w, h): (usize, usize),
    spp: usize,
    seed: u64,
) -> (Image, f64) {
    let start = Instant::now();
    let image = scene.render(method, w, h, spp, seed);
    (image, start.elapsed().as_secs_f64())
}

/// Runs the command.
pub fn run(args: &Args) -> Result<(), String> {
    if !(args.radius >= 0.0 && args.radius.is_finite()) {
        return Err("--radius must be a number of pixels, 0 or more".into());
    }
    if args.light_radius > 0.0 && args.lights > MAX_AREA_LIGHTS {
        return Err(format!(
            "--light-radius needs --lights {MAX_AREA_LIGHTS} or fewer: spherical lights are intersected one by one"
        ));
    }
    super::output::check_writable(&args.out)?;
    let scene = Scene::new(args.lights, args.seed)
        .with_light_radius(args.light_radius)
        .with_shadow_ray_cost(args.shadow_ray_ns);
    if args.method != MethodName::All {
        let (image, seconds) = timed(
            &scene,
            args.method(args.method),
            args.size,
            args.spp,
            args.seed,
        );
        let exposure = exposure_of(&image);
        super::output::write_whole(&args.out, &encode_8bit(&image, exposure)?)?;
        println!(
            "{}: {} spp, {:.3} s, {} shadow rays, written to {}",
            label(args.method, args.biased),
            args.spp,
            seconds,
            image.shadow_rays,
            args.out.display()
        );
        return Ok(());
    }
    let reference = reference(&scene, args)?;
    let exposure = exposure_of(&reference);
    super::output::write_whole(
        &beside(&args.out, "reference"),
        &encode_8bit(&reference, exposure)?,
    )?;
    let mut names = vec![
        MethodName::Is,
        MethodName::Ris,
        MethodName::RisK,
        MethodName::Reuse,
    ];
    // BSDF candidates never meet a point light.
    if scene.has_area_lights() {
        names.push(MethodName::Mis);
    }
    let bar = ProgressBar::new(2 * names.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("rendering {bar:40} {pos}/{len}")
            .map_err(|e| e.to_string())?,
    );
    // Light sampling at --spp sets both budgets.
    let (is_image, is_seconds) = timed(
        &scene,
        Method::LightSampling,
        args.size,
        args.spp,
        args.seed,
    );
    let rays_budget = is_image.shadow_rays;
    let mut rows = Vec::new();
    let mut push =
        |name: MethodName, equal: &'static str, spp: usize, image: &Image, seconds: f64| {
            let mse = image.mse(&reference);
            rows.push((name, equal, spp, seconds, image.shadow_rays, mse));
        };
    for name in names {
        let method = args.method(name);
        // Equal time: time one spp, then take as many as fit the budget.
        let spp = if name == MethodName::Is {
            args.spp
        } else {
            // The faster of two timings of one spp: the first may be slowed
            // by cold caches.
            let one = (0..2)
                .map(|i| timed(&scene, method, args.size, 1, args.seed ^ (1 + i)).1)
                .fold(f64::INFINITY, f64::min);
            ((is_seconds / one.max(1e-9)).round() as usize).max(1)
        };
        let (image, seconds) = if name == MethodName::Is {
            (is_image.clone(), is_seconds)
        } else {
            timed(&scene, method, args.size, spp, args.seed.wrapping_add(7))
        };
        let path = beside(&args.out, label(name, args.biased));
        super::output::write_whole(&path, &encode_8bit(&image, exposure)?)?;
        push(name, "time", spp, &image, seconds);
        bar.inc(1);
        // Equal shadow rays: spp · K per pixel against light sampling's spp.
        let per = match method {
            Method::RisK { draws, .. } => draws,
            _ => 1,
        };
        if args.spp.is_multiple_of(per) {
            let spp = args.spp / per;
            let (image, seconds) =
                timed(&scene, method, args.size, spp, args.seed.wrapping_add(11));
            debug_assert_eq!(image.shadow_rays, rays_budget);
            push(name, "rays", spp, &image, seconds);
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    let is_mse = |equal: &str| {
        rows.iter()
            .find(|r| r.0 == MethodName::Is && r.1 == equal)
            .map(|r| r.5)
            .unwrap_or(f64::NAN)
    };
    let mean_square: f64 = reference
        .pixels
        .iter()
        .map(|p| p.iter().map(|c| c * c).sum::<f64>())
        .sum::<f64>()
        / (3 * reference.pixels.len()) as f64;
    let report = Report {
        lights: args.lights,
        light_radius: args.light_radius,
        rows: rows
            .iter()
            .map(|&(name, equal, spp, seconds, shadow_rays, mse)| Row {
                method: label(name, args.biased),
                equal,
                spp,
                seconds,
                shadow_rays,
                mse,
                relative_mse: mse / mean_square,
                mse_vs_is: mse / is_mse(equal),
            })
            .collect(),
    };
    if args.json {
        super::output::print_json(&report)?;
    } else {
        let (kind, reference) = if scene.has_area_lights() {
            (
                format!("spherical lights of radius {}", args.light_radius),
                "exact where unoccluded, 16x16 strata per penumbra",
            )
        } else {
            ("point lights".to_string(), "every light at every pixel")
        };
        println!(
            "{} {kind}, {}x{}, +{} ns per shadow ray; reference: {reference}; light sampling at {} spp sets the budgets",
            args.lights, args.size.0, args.size.1, args.shadow_ray_ns, args.spp
        );
        println!(
            "{:<13} {:>5} {:>5} {:>9} {:>12} {:>11} {:>9}",
            "method", "equal", "spp", "seconds", "shadow rays", "MSE", "MSE/IS"
        );
        for r in &report.rows {
            println!(
                "{:<13} {:>5} {:>5} {:>9.3} {:>12} {:>11.4e} {:>9.3}",
                r.method, r.equal, r.spp, r.seconds, r.shadow_rays, r.mse, r.mse_vs_is
            );
        }
    }
    Ok(())
}

/// `out.png` → `out-<suffix>.png`.
fn beside(out: &Path, suffix: &str) -> PathBuf {
    let stem = out
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    out.with_file_name(format!("{stem}-{suffix}.png"))
}

/// The exact reference, loaded from `--reference` when it exists there,
/// else rendered (and written there).
fn reference(scene: &Scene, args: &Args) -> Result<Image, String> {
    let (w, h) = args.size;
    if let Some(path) = &args.reference
        && path.exists()
    {
        let (image, made_for) = decode_16bit(path)?;
        if (image.width, image.height) != (w, h) {
            return Err(format!(
                "--reference {}: its size differs from --size",
                path.display()
            ));
        }
        if made_for != scene_key(args) {
            return Err(format!(
                "--reference {}: made for another scene ({made_for}), not {}",
                path.display(),
                scene_key(args)
            ));
        }
        return Ok(image);
    }
    let image = scene.reference(w, h);
    if let Some(path) = &args.reference {
        super::output::write_whole(path, &encode_16bit(&image, &scene_key(args))?)?;
    }
    Ok(image)
}

/// What a reference depends on besides its size: the lights' number,
/// radius and placement.
fn scene_key(args: &Args) -> String {
    format!(
        "lights={} light-radius={} seed={}",
        args.lights, args.light_radius, args.seed
    )
}

/// The exposure that maps an image's mean luminance to mid-grey.
fn exposure_of(image: &Image) -> f64 {
    let mean =
        image.pixels.iter().map(|&p| luminance(p)).sum::<f64>() / image.pixels.len().max(1) as f64;
    if mean > 0.0 { 0.5 / mean } else { 1.0 }
}

/// 8-bit sRGB-ish PNG: Reinhard tone mapping of the exposed radiance.
fn encode_8bit(image: &Image, exposure: f64) -> Result<Vec<u8>, String> {
    let data: Vec<u8> = image
        .pixels
        .iter()
        .flat_map(|p| {
            p.map(|c| {
                let v = c * exposure;
                ((v / (1.0 + v)).max(0.0).powf(1.0 / 2.2) * 255.0 + 0.5) as u8
            })
        })
        .collect();
    encode(image.width, image.height, png::BitDepth::Eight, &data, None)
}

/// 16-bit linear PNG with its scale and its scene in text chunks: a
/// reference that can be read back to 1/65535 of its brightest pixel.
fn encode_16bit(image: &Image, scene: &str) -> Result<Vec<u8>, String> {
    let top = image
        .pixels
        .iter()
        .flat_map(|p| p.iter().copied())
        .fold(0.0f64, f64::max)
        .max(1e-300);
    let data: Vec<u8> = image
        .pixels
        .iter()
        .flat_map(|p| p.map(|c| ((c / top).clamp(0.0, 1.0) * 65535.0).round() as u16))
        .flat_map(u16::to_be_bytes)
        .collect();
    encode(
        image.width,
        image.height,
        png::BitDepth::Sixteen,
        &data,
        Some((top, scene)),
    )
}

fn encode(
    width: usize,
    height: usize,
    depth: png::BitDepth,
    data: &[u8],
    reference: Option<(f64, &str)>,
) -> Result<Vec<u8>, String> {
    let mut bytes = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut bytes, width as u32, height as u32);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(depth);
        if let Some((top, scene)) = reference {
            encoder
                .add_text_chunk("ris-scale".into(), format!("{top:e}"))
                .map_err(|e| e.to_string())?;
            encoder
                .add_text_chunk("ris-scene".into(), scene.into())
                .map_err(|e| e.to_string())?;
        }
        let mut writer = encoder.write_header().map_err(|e| e.to_string())?;
        writer.write_image_data(data).map_err(|e| e.to_string())?;
    }
    Ok(bytes)
}

/// A reference and the scene it was made for.
fn decode_16bit(path: &Path) -> Result<(Image, String), String> {
    let error = |e: &dyn std::fmt::Display| format!("--reference {}: {e}", path.display());
    let file = File::open(path).map_err(|e| error(&e))?;
    let mut reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .map_err(|e| error(&e))?;
    let top: f64 = reader
        .info()
        .uncompressed_latin1_text
        .iter()
        .find(|t| t.keyword == "ris-scale")
        .and_then(|t| t.text.parse().ok())
        .ok_or_else(|| error(&"not a reference written by ris render"))?;
    let scene = reader
        .info()
        .uncompressed_latin1_text
        .iter()
        .find(|t| t.keyword == "ris-scene")
        .map(|t| t.text.clone())
        .ok_or_else(|| error(&"a reference without its scene: delete it to render it anew"))?;
    let (width, height) = (reader.info().width as usize, reader.info().height as usize);
    let mut data = vec![
        0;
        reader
            .output_buffer_size()
            .ok_or_else(|| error(&"too large"))?
    ];
    reader.next_frame(&mut data).map_err(|e| error(&e))?;
    let pixels = data
        .chunks_exact(6)
        .map(|px| {
            let c =
                |i: usize| u16::from_be_bytes([px[2 * i], px[2 * i + 1]]) as f64 / 65535.0 * top;
            [c(0), c(1), c(2)]
        })
        .collect();
    Ok((
        Image {
            width,
            height,
            pixels,
            shadow_rays: 0,
        },
        scene,
    ))
}
