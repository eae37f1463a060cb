//! `ris render`: direct lighting from many lights, RIS against light
//! sampling at equal time and at equal shadow-ray count.

use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

use indicatif::ProgressBar;
use ris::reuse::ReuseWeights;
use ris_cli::lighting::{Frames, Image, Method, Presample, Profile, Reuse, Scene, Visibility};
use serde::Serialize;

use crate::error::CliError;
use crate::image::{encode_8bit, exposure_of};
use crate::output::{self, Channel, Target};
use crate::progress;

mod all;
mod check;
mod convergence;
mod error_image;
mod profile;
mod scene_file;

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
    /// RIS, temporal reuse of the pixel's previous frame, then spatial
    /// reuse (over --frames).
    Spatiotemporal,
    /// RIS over light and BSDF candidates, balance heuristic (spherical
    /// lights: --light-radius).
    Mis,
    /// Every method, at equal time (one spatiotemporal chain per pixel
    /// and frame) and at equal shadow-ray count.
    All,
}

/// Flags of `ris render`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// L, the number of lights (at most 1048576).
    #[arg(long, default_value = "1000", value_parser = super::args::at_most::<{ check::MAX_LIGHTS }>, allow_negative_numbers = true)]
    lights: usize,
    /// Make every light a sphere of this radius (0 to 0.25; 0 for point
    /// lights), so that BSDF candidates can hit them; at most 64 lights.
    #[arg(long, default_value = "0", value_parser = light_radius, allow_negative_numbers = true)]
    light_radius: f64,
    /// The estimator, or `all` to compare them.
    #[arg(long, value_enum, default_value = "ris")]
    method: MethodName,
    /// M, candidate lights per estimate (at most 65536).
    #[arg(long, default_value = "32", value_parser = super::args::at_most::<{ check::MAX_CANDIDATES }>, allow_negative_numbers = true)]
    m: usize,
    /// BSDF candidates per estimate for `mis`, beside the --m light
    /// candidates (at most 65536).
    #[arg(long, default_value = "8", value_parser = super::args::at_most::<{ check::MAX_CANDIDATES }>, allow_negative_numbers = true)]
    bsdf_m: usize,
    /// K, draws per candidate set for `ris-k`, each with its shadow ray.
    #[arg(long, default_value = "4", value_parser = super::args::at_most::<{ check::MAX_DRAWS }>, allow_negative_numbers = true)]
    draws: usize,
    /// Estimates per pixel; chains per pixel for the reuses (for `all`:
    /// light sampling's at equal rays, which sets the shadow-ray budget,
    /// the time budget being one spatiotemporal chain per pixel and frame;
    /// at most 1048576).
    #[arg(long, default_value = "64", value_parser = super::args::at_most::<{ check::MAX_SPP }>, allow_negative_numbers = true)]
    spp: usize,
    /// M of the fresh reservoirs of `reuse` and `spatiotemporal` (--m when
    /// not given): reuse gathers candidates across pixels and frames, so
    /// that it needs fewer of its own (at most 65536).
    #[arg(long, value_parser = super::args::at_most::<{ check::MAX_CANDIDATES }>, allow_negative_numbers = true)]
    reuse_m: Option<usize>,
    /// Neighbours combined per pixel by `reuse` and `spatiotemporal` (at
    /// most 256).
    #[arg(long, default_value = "5", value_parser = super::args::at_most::<{ check::MAX_NEIGHBOURS }>, allow_negative_numbers = true)]
    neighbours: usize,
    /// The reuse radius in pixels (0 to 8192).
    #[arg(long, default_value = "10", value_parser = radius, allow_negative_numbers = true)]
    radius: f64,
    /// The MIS weights of every reuse: constant (1/ΣM, biased where
    /// targets differ in support), z (1/Z), balance (O(k²) evaluations) or
    /// pairwise (O(k)).
    #[arg(long, value_enum, default_value = "pairwise")]
    reuse_weights: WeightsName,
    /// Visibility reuse (RTXDI's): off; biased (every stored sample
    /// shadow-tested and an occluded one dropped, one more ray per pixel,
    /// darker at shadow edges); or unbiased (as biased, with the
    /// neighbours' visibility in the MIS weights, one ray per neighbour's
    /// target evaluation).
    #[arg(long, value_enum, default_value = "off")]
    visibility: VisibilityName,
    /// RTXDI's boiling filter of this strength, in (0, 1] (RTXDI's
    /// default is 0.2): after the fresh (and temporal) pass, a reservoir
    /// whose W exceeds (10/strength − 9) times its 16×16 tile's mean
    /// nonzero W loses its sample. Biased. Off when not given.
    #[arg(long, value_parser = strength, allow_negative_numbers = true)]
    boiling_filter: Option<f64>,
    /// RTXDI's permutation sampling for temporal reuse: each pixel takes
    /// the previous frame's reservoir of a pixel within 3, permuted per
    /// frame.
    #[arg(long)]
    permutation_sampling: bool,
    /// RTXDI's light presampling for the reuses' fresh candidates, as S,T:
    /// each frame S tiles of T lights drawn in proportion to power, each
    /// 8×8 block of pixels drawing its candidates from one tile (S 1 to
    /// 1024, T 1 to 16384, S·T at most 1048576). Unbiased. Off when not
    /// given.
    #[arg(long, value_parser = presample)]
    presample: Option<Presample>,
    /// Print the cost profile of a chain per pixel and frame (for --method
    /// reuse and spatiotemporal): candidates, target evaluations,
    /// combination bookkeeping and shadow rays, in counts and ns, and in
    /// --json. A calibration pass adds about the target evaluations' time,
    /// outside the profile and the reported seconds. No reference is
    /// rendered, and no MSE reported.
    #[arg(long)]
    profile: bool,
    /// The M-cap of reuse, in units of --m: a previous frame's reservoir,
    /// and every combination, stands for at most this many times M
    /// candidates (at most 4294967295).
    #[arg(long, default_value = "20", value_parser = cap, allow_negative_numbers = true)]
    cap: u32,
    /// F, the frames rendered; the image and its error are the last
    /// frame's. Only `spatiotemporal` carries anything between frames (at
    /// most 1024).
    #[arg(long, default_value = "1", value_parser = super::args::at_most::<{ check::MAX_FRAMES }>, allow_negative_numbers = true)]
    frames: usize,
    /// Move every light along a seeded path between frames.
    #[arg(long)]
    motion: bool,
    /// Extra busy work per shadow ray, in nanoseconds: a stand-in for
    /// tracing against real geometry (the scene's five spheres cost
    /// little); 0 to 1000000, and at most 10¹² ns in the whole run.
    #[arg(long, default_value = "0", value_parser = nanoseconds, allow_negative_numbers = true)]
    shadow_ray_ns: f64,
    /// The image size, as WIDTHxHEIGHT, each side 1 to 8192 pixels; every
    /// run at most 10¹⁰ work units and 4 GiB, estimated before it starts.
    #[arg(long, default_value = "256x256", value_parser = size)]
    size: (usize, usize),
    /// The seed of the lights' placement and of the estimates.
    #[arg(long, default_value = "1", value_parser = super::args::seed, allow_negative_numbers = true)]
    seed: u64,
    /// Where to write the PNG (a name ending in `.png`, or in no
    /// extension), `-` for standard output (the table then goes to
    /// standard error); for `all`, a file path: the equal-time
    /// images, their error images (`-<method>-error`) and the tone-mapped
    /// reference go beside it, suffixed with the method; for
    /// --convergence, the plot goes beside it (`-convergence.svg`).
    #[arg(long, default_value = "out.png")]
    out: PathBuf,
    /// A reference image made by an earlier `--method all` (16-bit PNG
    /// with its scale, named `.png`); rendered and written there when it
    /// does not exist.
    #[arg(long)]
    reference: Option<PathBuf>,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    json: bool,
    /// Render every method of `all` at 1, 2, 4, … spp up to --spp, each
    /// timed and its MSE against the reference (as for `all`), and plot MSE
    /// against seconds, log–log, to `<out>-convergence.svg` beside --out.
    #[arg(long, conflicts_with = "method")]
    convergence: bool,
    /// Render the scene of this Mitsuba 3 scene file (docs/scenes.md says
    /// which subset) in place of the built-in one: its camera, and its
    /// film size and sample count unless --size or --spp are given;
    /// --lights and --light-radius do not apply.
    #[arg(long)]
    scene: Option<PathBuf>,
    /// Render the built-in scene of emissive meshes in place of the point
    /// lights: eight tessellated bulbs of at least this many triangles in
    /// all (at most 1048576), every triangle a light, over the ground and
    /// a tessellated torus (docs/scenes.md); --lights and --light-radius
    /// do not apply. With --motion the bulbs move, each whole.
    #[arg(long, conflicts_with = "scene", value_parser = super::args::at_most::<{ check::MAX_LIGHTS }>, allow_negative_numbers = true)]
    mesh_lights: Option<usize>,
    /// Whether the scene's lights are emitting triangles (of
    /// --mesh-lights or of --scene's file): set by the scene's loading.
    #[arg(skip)]
    triangle_lights: bool,
    /// Write the scene this run would render, as a Mitsuba 3 scene file
    /// (a name ending in `.xml`, or `-`), and render nothing: the lights
    /// of the frame the image shows (the last of --frames with --motion,
    /// else frame 0), at --size and --spp.
    #[arg(long)]
    export_scene: Option<PathBuf>,
}

/// The names of the MIS weights of reuse.
#[derive(Debug, Clone, Copy, PartialEq, clap::ValueEnum)]
enum WeightsName {
    /// 1/ΣM: the cheapest; biased where the pixels' targets differ in
    /// support.
    Constant,
    /// 1/Z: unbiased.
    Z,
    /// The generalised balance heuristic: unbiased, O(k²) evaluations.
    Balance,
    /// Pairwise MIS with the pixel as canonical: unbiased, O(k).
    Pairwise,
}

/// `--visibility`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum VisibilityName {
    /// No visibility reuse.
    Off,
    /// Stored samples shadow-tested, occluded ones dropped; biased.
    Biased,
    /// As biased, with visibility in the MIS weights: unbiased.
    Unbiased,
}

impl VisibilityName {
    fn visibility(self) -> Visibility {
        match self {
            VisibilityName::Off => Visibility::Off,
            VisibilityName::Biased => Visibility::Biased,
            VisibilityName::Unbiased => Visibility::Unbiased,
        }
    }
}

impl WeightsName {
    fn weights(self) -> ReuseWeights {
        match self {
            WeightsName::Constant => ReuseWeights::Constant,
            WeightsName::Z => ReuseWeights::Z,
            WeightsName::Balance => ReuseWeights::Balance,
            WeightsName::Pairwise => ReuseWeights::Pairwise,
        }
    }
}

fn strength(text: &str) -> Result<f64, String> {
    let s: f64 = text
        .parse()
        .map_err(|_| format!("{text:?} is not a number"))?;
    if s > 0.0 && s <= 1.0 {
        Ok(s)
    } else {
        Err(format!("{text} is not in (0, 1]"))
    }
}

fn presample(text: &str) -> Result<Presample, String> {
    let Some((s, t)) = text.split_once(',') else {
        return Err("must be S,T: S tiles of T lights, such as 128,1024".into());
    };
    let parse = |n: &str, what: &str| {
        n.trim()
            .parse::<usize>()
            .map_err(|_| format!("{what} {n:?} is not a whole number"))
    };
    Presample::new(parse(s, "S")?, parse(t, "T")?)
}

fn cap(text: &str) -> Result<u32, String> {
    // At most u32::MAX, so that the cast is exact.
    super::args::at_most::<{ u32::MAX as u64 }>(text).map(|c| c as u32)
}

fn nanoseconds(text: &str) -> Result<f64, String> {
    bounded(
        text,
        check::MAX_SHADOW_RAY_NS,
        "a number of nanoseconds, 0 or more",
    )
}

fn radius(text: &str) -> Result<f64, String> {
    bounded(text, check::MAX_RADIUS, "a number of pixels, 0 or more")
}

/// A number from 0 to `max`: "too large (at most max)" past it.
fn bounded(text: &str, max: f64, what: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(x) if (0.0..=max).contains(&x) => Ok(x),
        Ok(x) if x > max => Err(format!("too large (at most {max})")),
        _ => Err(format!("must be {what}")),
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
            _ if too_many_pixels(w) || too_many_pixels(h) => {
                Err("too large (at most 8192 pixels a side)".into())
            }
            _ => Err("each side must be 1 to 8192 pixels".into()),
        },
        None => Err("must be WIDTHxHEIGHT, such as 256x256".into()),
    }
}

/// Whether `side` is a whole number past 8192, however many digits.
fn too_many_pixels(side: &str) -> bool {
    let side = side.trim();
    !side.is_empty()
        && side.bytes().all(|b| b.is_ascii_digit())
        && side.parse::<u64>().map_or(true, |n| n > 8192)
}

/// The report of one method's render.
#[derive(Debug, Serialize)]
struct Single {
    method: &'static str,
    lights: usize,
    light_radius: f64,
    width: usize,
    height: usize,
    spp: usize,
    frames: usize,
    motion: bool,
    /// The MIS weights of reuse; `null` for a method without reuse.
    reuse_weights: Option<&'static str>,
    /// The visibility reuse (`off`, `biased`, `unbiased`); `null` for a
    /// method without reuse.
    visibility: Option<&'static str>,
    /// The boiling filter's strength; `null` without one.
    boiling_filter: Option<f64>,
    /// Seconds per frame.
    seconds: f64,
    /// The last frame's shadow rays.
    shadow_rays: u64,
    /// Target evaluations over every frame rendered.
    target_evaluations: u64,
    /// The mean squared error of the last frame against the exact
    /// reference; `null` with --profile, which renders no reference.
    mse: Option<f64>,
    /// Light presampling's S and T; `null` without it.
    presample: Option<[usize; 2]>,
    /// With --profile, the cost of a chain per pixel and frame; its
    /// seconds are then the profile's total, without its calibration.
    profile: Option<Profile>,
    /// Where the PNG went: its path, or `-` for standard output.
    out: String,
}

impl Args {
    fn method(&self, name: MethodName) -> Method {
        let weights = self.reuse_weights.weights();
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
                weights: ris::mis::MisWeights::Balance,
            },
            MethodName::Reuse | MethodName::All | MethodName::Spatiotemporal => {
                Method::Reuse(Reuse {
                    candidates: self.reuse_m.unwrap_or(self.m),
                    neighbours: self.neighbours,
                    radius: self.radius,
                    cap: self.cap,
                    weights,
                    temporal: name == MethodName::Spatiotemporal,
                    visibility: self.visibility.visibility(),
                    boiling: self.boiling_filter,
                    permutation: self.permutation_sampling,
                    presample: self.presample,
                })
            }
        }
    }

    fn frames(&self) -> Frames {
        Frames {
            count: self.frames,
            motion: self.motion,
        }
    }

    /// The boiling filter's strength for a method that reuses, else
    /// `None`.
    fn boiling_filter_of(&self, name: MethodName) -> Option<f64> {
        self.reuse_weights_of(name).and(self.boiling_filter)
    }

    /// The visibility reuse's name for a method that reuses, else `None`.
    fn visibility_of(&self, name: MethodName) -> Option<&'static str> {
        (self.reuse_weights_of(name).is_some()).then(|| self.visibility.visibility().name())
    }

    /// The MIS weights' name for a method that reuses, else `None`.
    fn reuse_weights_of(&self, name: MethodName) -> Option<&'static str> {
        matches!(name, MethodName::Reuse | MethodName::Spatiotemporal)
            .then(|| self.reuse_weights.weights().name())
    }
}

/// The method's name as `--method` takes it.
fn value_name(name: MethodName) -> &'static str {
    match name {
        MethodName::All => "all",
        other => label(other),
    }
}

fn label(name: MethodName) -> &'static str {
    match name {
        MethodName::Is => "is",
        MethodName::Ris => "ris",
        MethodName::RisK => "ris-k",
        MethodName::Mis => "mis",
        MethodName::Reuse | MethodName::All => "reuse",
        MethodName::Spatiotemporal => "spatiotemporal",
    }
}

/// Renders and times one image (the last of --frames), its rows counted
/// on `bar` under `message`; the seconds are per frame rendered.
fn timed(
    scene: &Scene,
    method: Method,
    args: &Args,
    (spp, seed): (usize, u64),
    (bar, message): (&ProgressBar, &str),
) -> (Image, f64) {
    bar.reset();
    bar.set_message(message.to_string());
    let progress = |rows: u64, total: u64| {
        bar.set_length(total);
        bar.inc(rows);
    };
    let start = Instant::now();
    let frames = args.frames();
    let image = scene.render_frames(method, args.size, spp, frames, seed, &progress);
    (
        image,
        start.elapsed().as_secs_f64() / frames_rendered(method, args) as f64,
    )
}

/// The frames `method` renders of `--frames`: all of them for temporal
/// reuse, else only the last.
fn frames_rendered(method: Method, args: &Args) -> usize {
    match method {
        Method::Reuse(Reuse { temporal: true, .. }) => args.frames().count,
        _ => 1,
    }
}

/// Runs the command.
///
/// `given` names the flags given on the command line (by clap id): one that
/// the method does not use is an error.
pub fn run(args: &Args, given: &[String]) -> Result<(), CliError> {
    let (args, scene) = scene_file::scene_of(args, given)?;
    let args = &args;
    check::applies(args, given)?;
    if args.light_radius > 0.0 && args.lights > MAX_AREA_LIGHTS {
        let what = match args.scene {
            Some(_) => "--scene's spherical lights must be",
            None => "--light-radius needs --lights",
        };
        return Err(CliError::usage(format!(
            "{what} {MAX_AREA_LIGHTS} or fewer: spherical lights are intersected one by one"
        )));
    }
    if let Some(path) = &args.export_scene {
        let target = Target::new("--export-scene", path).with_format("xml");
        output::json_alone(args.json, &[&target])?;
        target.check()?;
        return scene_file::export(&scene, args, &target);
    }
    let out = Target::new("--out", &args.out).with_format("png");
    output::json_alone(args.json, &[&out])?;
    let scene = scene.with_shadow_ray_cost(args.shadow_ray_ns);
    check::need(args, &scene)?;
    let bar = progress::bar(
        args.json,
        0,
        "{msg:<19} {wide_bar} {pos}/{len} rows, {elapsed}",
    )?;
    let result = if args.convergence {
        convergence::run(&scene, args, &out, &bar)
    } else if args.method == MethodName::All {
        all::run_all(&scene, args, &out, &bar)
    } else {
        run_one(&scene, args, &out, &bar)
    };
    bar.finish_and_clear();
    result
}

/// One method's image, written to `--out`, and its error against the
/// reference.
fn run_one(scene: &Scene, args: &Args, out: &Target, bar: &ProgressBar) -> Result<(), CliError> {
    out.check()?;
    let reference_to = all::reference_target(args)?;
    // A profile measures cost, not error: no reference, whose every light
    // at every pixel would dwarf the chain at 10⁵ lights.
    let reference = match args.profile {
        true => None,
        false => Some(all::reference(scene, args, reference_to.as_ref(), bar)?),
    };
    let name = label(args.method);
    let (image, seconds, cost) = if args.profile {
        let (image, seconds, cost) = profile::profiled(scene, args, bar);
        (image, seconds, Some(cost))
    } else {
        let method = args.method(args.method);
        let (image, seconds) = timed(scene, method, args, (args.spp, args.seed), (bar, name));
        (image, seconds, None)
    };
    bar.finish_and_clear();
    out.write(&encode_8bit(&image, exposure_of(&image))?)?;
    let report = Single {
        method: name,
        lights: args.lights,
        light_radius: args.light_radius,
        width: image.width,
        height: image.height,
        spp: args.spp,
        frames: args.frames,
        motion: args.motion,
        reuse_weights: args.reuse_weights_of(args.method),
        visibility: args.visibility_of(args.method),
        boiling_filter: args.boiling_filter_of(args.method),
        seconds,
        shadow_rays: image.shadow_rays,
        target_evaluations: image.target_evaluations,
        mse: reference.as_ref().map(|r| image.mse(r)),
        presample: args.presample.map(|p| [p.tiles(), p.size()]),
        profile: cost,
        out: out.to_string(),
    };
    if args.json {
        return output::print_json(&report);
    }
    Channel::beside(&[out]).print(|text| {
        writeln!(
            text,
            "{}: {} spp, frame {} of {}, {:.3} s per frame, {} shadow rays, {} target evaluations, MSE {}, written to {}",
            report.method,
            report.spp,
            report.frames,
            report.frames,
            report.seconds,
            report.shadow_rays,
            report.target_evaluations,
            report.mse.map_or("not measured (--profile)".into(), |m| format!("{m:.4e}")),
            out.place()
        )?;
        match &report.profile {
            Some(cost) => profile::print(cost, text),
            None => Ok(()),
        }
    })
}
