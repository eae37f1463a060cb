//! `ris render --method all`: every method at equal time and at equal
//! shadow-ray count, against the exact reference.
//!
//! The time budget is that of reuse as renderers run it: one chain of
//! spatiotemporal reuse per pixel and frame (fresh candidates, the
//! temporal combination with the capped history, the spatial one, one
//! shadow ray), its seconds per frame measured on its own equal-time row.
//! Both reuses' equal-time rows run one chain per pixel; every other
//! method times one spp and renders as many as fit that budget. Light
//! sampling at `--spp` sets the shadow-ray budget of the equal-ray rows,
//! where the reuses run that many independent chains per pixel.
//!
//! Beside `--out` go the tone-mapped reference (`out-reference.png`), each
//! method's equal-time image (`out-<method>.png`) and its false-colour
//! error image (`out-<method>-error.png`, see [`error_image`]: absolute
//! luminance error on one viridis scale for the whole run, stated in the
//! table's header and as `error_scale` in `--json`).

use std::io::{self, Write};
use std::path::{Path, PathBuf};

use indicatif::ProgressBar;
use ris_cli::lighting::{Image, Method, Scene, Visibility};
use serde::Serialize;

use super::error_image::{self, encode_error};
use super::{Args, MethodName, frames_rendered, label, timed};
use crate::error::CliError;
use crate::image::{decode_16bit, encode_8bit, encode_16bit, exposure_of};
use crate::output::{self, Channel, Target};

/// How far past its budget, as a fraction of it, an equal-time row may
/// run before the table marks it: one spp is the fewest a method renders,
/// and the timing of one spp, scaled, misses by a few percent.
const OVER_BUDGET: f64 = 0.25;

/// The spp of a method whose one spp took `one` seconds per frame, at
/// the budget of `budget` seconds per frame: the nearest whole number, at
/// least 1.
fn spp_within(budget: f64, one: f64) -> usize {
    ((budget / one.max(1e-9)).round() as usize).max(1)
}

/// A row as measured, before the report names it.
struct Measured {
    name: MethodName,
    equal: &'static str,
    spp: usize,
    one_spp: Option<f64>,
    seconds: f64,
    shadow_rays: u64,
    evaluations: f64,
    mse: f64,
}

/// One row of `--method all`: a method at one budget.
#[derive(Debug, Serialize)]
struct Row {
    method: &'static str,
    /// The MIS weights of reuse; `null` for a method without reuse.
    reuse_weights: Option<&'static str>,
    /// The visibility reuse (`off`, `biased`, `unbiased`); `null` for a
    /// method without reuse.
    visibility: Option<&'static str>,
    /// The boiling filter's strength; `null` without one.
    boiling_filter: Option<f64>,
    /// "time" or "rays": which budget the row is matched to.
    equal: &'static str,
    /// Estimates per pixel; for the reuses, independent chains per pixel
    /// (1 at equal time).
    spp: usize,
    /// For an equal-time row of a method that is not reuse, the faster of
    /// two timings of one spp, in seconds per frame: its spp is
    /// `budget_seconds / one_spp_seconds`, rounded, at least 1.
    one_spp_seconds: Option<f64>,
    /// Seconds per frame.
    seconds: f64,
    /// For an equal-time row, whether `seconds` exceeds the budget by more
    /// than [`OVER_BUDGET`].
    over_budget: bool,
    /// The last frame's shadow rays.
    shadow_rays: u64,
    /// Target evaluations per frame: over every frame rendered, divided
    /// by the frames rendered (all of `--frames` for temporal reuse, the
    /// last alone for the rest).
    target_evaluations_per_frame: f64,
    mse: f64,
    relative_mse: f64,
    mse_vs_is: f64,
}

/// The report of `--method all`.
#[derive(Debug, Serialize)]
struct Report {
    lights: usize,
    light_radius: f64,
    frames: usize,
    motion: bool,
    /// The top of the error images' colour scale, shared by every method:
    /// `|lum(pixel) − lum(reference)|` at yellow, the 99th percentile of
    /// light sampling's errors at `--spp`, its equal-ray row (see
    /// [`error_image`]).
    error_scale: f64,
    /// The method whose one chain per pixel and frame sets the equal-time
    /// budget: spatiotemporal reuse, as renderers run it.
    budget_method: &'static str,
    /// Its chains per pixel and frame: 1.
    budget_chains: usize,
    /// The equal-time budget: that chain's seconds per frame (its own
    /// equal-time row).
    budget_seconds: f64,
    /// Light sampling's spp, `--spp`, which sets the shadow-ray budget of
    /// the equal-ray rows.
    rays_budget_spp: usize,
    /// The reuses' light presampling, S and T; `null` without it.
    presample: Option<[usize; 2]>,
    rows: Vec<Row>,
}

/// The methods of `--method all` and `--convergence`, light sampling (the
/// baseline) first: one list, so that a method added here shows up in both.
pub(super) fn methods(scene: &Scene) -> Vec<MethodName> {
    let mut names = vec![
        MethodName::Is,
        MethodName::Ris,
        MethodName::RisK,
        MethodName::Reuse,
        MethodName::Spatiotemporal,
    ];
    // BSDF candidates never meet a point light.
    if scene.has_area_lights() {
        names.push(MethodName::Mis);
    }
    names
}

/// `--reference` as a target, checked: `-` is refused (it is read back
/// later, so it must be a file).
pub(super) fn reference_target(args: &Args) -> Result<Option<Target>, CliError> {
    let target = args
        .reference
        .as_deref()
        .map(|path| Target::new("--reference", path).with_format("png"));
    if let Some(target) = &target {
        if target.is_stdout() {
            return Err(CliError::usage("--reference -: give it a file path"));
        }
        target.check()?;
    }
    Ok(target)
}

/// Every method at equal time and at equal shadow-ray count against the
/// reference, each image written beside `--out`.
pub fn run_all(
    scene: &Scene,
    args: &Args,
    out: &Target,
    bar: &ProgressBar,
) -> Result<(), CliError> {
    let Some(out_path) = out.path() else {
        return Err(CliError::usage(
            "--out -: --method all writes several images beside --out; give it a file path",
        ));
    };
    let image_at = |suffix: &str| Target::new("--out", &beside(out_path, suffix));
    // Every image's path, checked before the long run.
    let names = methods(scene);
    image_at("reference").check()?;
    for &name in &names {
        image_at(label(name)).check()?;
        image_at(&format!("{}-error", label(name))).check()?;
    }
    let reference_to = reference_target(args)?;
    let reference = reference(scene, args, reference_to.as_ref(), bar)?;
    let exposure = exposure_of(&reference);
    image_at("reference").write(&encode_8bit(&reference, exposure)?)?;
    // The time budget: one chain of spatiotemporal reuse per pixel and
    // frame, as renderers run it, its seconds per frame measured.
    let budget_method = args.method(MethodName::Spatiotemporal);
    let budget = timed(
        scene,
        budget_method,
        args,
        (1, args.seed.wrapping_add(7)),
        (bar, "spatiotemporal, one chain: the time budget"),
    );
    let budget_seconds = budget.1;
    // Equal time: both reuses run one chain; every other method times one
    // spp and takes as many as fit the budget.
    let mut equal_time = Vec::new();
    let mut budget = Some(budget);
    for &name in &names {
        let method = args.method(name);
        let label = label(name);
        let (spp, one_spp) = if matches!(name, MethodName::Reuse | MethodName::Spatiotemporal) {
            (1, None)
        } else {
            // The faster of two timings of one spp: the first may be slowed
            // by cold caches.
            let message = format!("{label}, timing 1 spp");
            let one = (0..2)
                .map(|i| {
                    timed(
                        scene,
                        method,
                        args,
                        (1, args.seed ^ (1 + i)),
                        (bar, &message),
                    )
                    .1
                })
                .fold(f64::INFINITY, f64::min);
            (spp_within(budget_seconds, one), Some(one))
        };
        // The budget's own render is spatiotemporal reuse's equal-time row.
        let (image, seconds) = match budget.take_if(|_| name == MethodName::Spatiotemporal) {
            Some(budget) => budget,
            None => {
                let message = format!("{label}, equal time");
                timed(
                    scene,
                    method,
                    args,
                    (spp, args.seed.wrapping_add(7)),
                    (bar, &message),
                )
            }
        };
        equal_time.push((name, spp, one_spp, image, seconds));
    }
    // Light sampling at --spp, the equal-ray row, sets the shadow-ray
    // budget and the error images' scale: a seed fixes both, whatever the
    // timings.
    let is_rays = timed(
        scene,
        Method::LightSampling,
        args,
        (args.spp, args.seed.wrapping_add(11)),
        (bar, "is, the rays budget"),
    );
    let error_scale = error_image::scale_of(&error_image::luminance_errors(&is_rays.0, &reference));
    let mut is_rays = Some(is_rays);
    let mut rows = Vec::new();
    let mut push = |name: MethodName,
                    (equal, spp, one_spp): (&'static str, usize, Option<f64>),
                    image: &Image,
                    seconds: f64| {
        let mse = image.mse(&reference);
        let frames = frames_rendered(args.method(name), args) as f64;
        rows.push(Measured {
            name,
            equal,
            spp,
            one_spp,
            seconds,
            shadow_rays: image.shadow_rays,
            evaluations: image.target_evaluations as f64 / frames,
            mse,
        });
    };
    // Light sampling at --spp sets the shadow-ray budget.
    let mut rays_budget = None;
    for (name, spp, one_spp, image, seconds) in equal_time {
        let method = args.method(name);
        let label = label(name);
        image_at(label).write(&encode_8bit(&image, exposure)?)?;
        image_at(&format!("{label}-error")).write(&encode_error(
            &image,
            &reference,
            error_scale,
        )?)?;
        push(name, ("time", spp, one_spp), &image, seconds);
        // Equal shadow rays: spp · K per pixel against light sampling's
        // --spp; the reuses run spp independent chains.
        let per = match method {
            Method::RisK { draws, .. } => draws,
            _ => 1,
        };
        if args.spp.is_multiple_of(per) {
            let spp = args.spp / per;
            let message = format!("{label}, equal rays");
            let (image, seconds) = match is_rays.take_if(|_| name == MethodName::Is) {
                Some(rendered) => rendered,
                None => timed(
                    scene,
                    method,
                    args,
                    (spp, args.seed.wrapping_add(11)),
                    (bar, &message),
                ),
            };
            let budget = *rays_budget.get_or_insert(image.shadow_rays);
            // At most: an estimate whose candidates all lie below an
            // occluder point's horizon selects nothing and traces nothing.
            debug_assert!(image.shadow_rays <= budget);
            push(name, ("rays", spp, None), &image, seconds);
        }
    }
    bar.finish_and_clear();
    let is_mse = |equal: &str| {
        rows.iter()
            .find(|r| r.name == MethodName::Is && r.equal == equal)
            .map(|r| r.mse)
            .unwrap_or(f64::NAN)
    };
    let mean_square: f64 = reference
        .pixels
        .iter()
        .map(|p| p.iter().map(|c| c * c).sum::<f64>())
        .sum::<f64>()
        / (3 * reference.pixels.len()) as f64;
    let report = Report {
        budget_method: label(MethodName::Spatiotemporal),
        budget_chains: 1,
        budget_seconds,
        rays_budget_spp: args.spp,
        presample: args.presample.map(|p| [p.tiles(), p.size()]),
        lights: args.lights,
        light_radius: args.light_radius,
        frames: args.frames,
        motion: args.motion,
        error_scale,
        rows: rows
            .iter()
            .map(|r| Row {
                method: label(r.name),
                reuse_weights: args.reuse_weights_of(r.name),
                visibility: args.visibility_of(r.name),
                boiling_filter: args.boiling_filter_of(r.name),
                target_evaluations_per_frame: r.evaluations,
                equal: r.equal,
                spp: r.spp,
                one_spp_seconds: r.one_spp,
                seconds: r.seconds,
                over_budget: r.equal == "time" && r.seconds > budget_seconds * (1.0 + OVER_BUDGET),
                shadow_rays: r.shadow_rays,
                mse: r.mse,
                relative_mse: r.mse / mean_square,
                mse_vs_is: r.mse / is_mse(r.equal),
            })
            .collect(),
    };
    if args.json {
        output::print_json(&report)
    } else {
        Channel::Stdout.print(|text| print_table(&report, scene, args, text))
    }
}

fn print_table(
    report: &Report,
    scene: &Scene,
    args: &Args,
    out: &mut impl Write,
) -> io::Result<()> {
    let (kind, reference) = describe(scene, args);
    let motion = if args.motion { ", lights moving" } else { "" };
    let mut visibility = match args.visibility.visibility() {
        Visibility::Off => String::new(),
        v => format!(", visibility reuse {}", v.name()),
    };
    if let Some(strength) = args.boiling_filter {
        visibility += &format!(", boiling filter {strength}");
    }
    if let Some(p) = args.presample {
        visibility += &format!(", presampling {} tiles of {} lights", p.tiles(), p.size());
    }
    writeln!(
        out,
        "{} {kind}, {}x{}, +{} ns per shadow ray; frame {} of {}{motion}; reuse weights {}, cap {} M{visibility}; reference: {reference}; time budget: one chain of spatiotemporal reuse per pixel and frame, {:.3} s/frame (the reuses' equal-time rows run one chain); rays budget: light sampling at {} spp",
        args.lights,
        args.size.0,
        args.size.1,
        args.shadow_ray_ns,
        args.frames,
        args.frames,
        args.reuse_weights.weights().name(),
        args.cap,
        report.budget_seconds,
        args.spp
    )?;
    writeln!(
        out,
        "error images ({}): |lum(pixel) - lum(reference)| on viridis, linear from 0 to {:.4e} (the 99th percentile of is at equal rays; larger errors saturate); the bar under each runs from 0 at the left to that at the right, ticks at quarters",
        beside(&args.out, "<method>-error").display(),
        report.error_scale
    )?;
    writeln!(
        out,
        "{:<15} {:>5} {:>5} {:>10} {:>11} {:>18} {:>11} {:>9}",
        "method", "equal", "spp", "s/frame", "rays/frame", "target evals/frame", "MSE", "MSE/IS"
    )?;
    for r in &report.rows {
        writeln!(
            out,
            "{:<15} {:>5} {:>5} {:>9.3}{} {:>11} {:>18.0} {:>11.4e} {:>9.3}",
            r.method,
            r.equal,
            r.spp,
            r.seconds,
            if r.over_budget { "*" } else { " " },
            r.shadow_rays,
            r.target_evaluations_per_frame,
            r.mse,
            r.mse_vs_is
        )?;
    }
    if report.rows.iter().any(|r| r.over_budget) {
        writeln!(
            out,
            "* over the equal-time budget of {:.3} s/frame by more than {:.0}%: its spp is the fewest it can render (1) or its timing of 1 spp was slowed; its MSE had more time than the budget's chain",
            report.budget_seconds,
            OVER_BUDGET * 100.0
        )?;
    }
    Ok(())
}

/// The lights' kind and how the reference is made, for a table's header.
pub(super) fn describe(scene: &Scene, args: &Args) -> (String, &'static str) {
    if scene.triangle_light_count() > 0 {
        return (
            "emitting mesh triangles".to_string(),
            "stratified over each pixel's guide, 256 samples",
        );
    }
    if scene.has_area_lights() {
        (
            format!("spherical lights of radius {}", args.light_radius),
            "exact where unoccluded, 16x16 strata per penumbra",
        )
    } else {
        ("point lights".to_string(), "every light at every pixel")
    }
}

/// `out.png` → `out-<suffix>.png`.
pub(super) fn beside(out: &Path, suffix: &str) -> PathBuf {
    let stem = out
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    out.with_file_name(format!("{stem}-{suffix}.png"))
}

/// The exact reference of the last frame, loaded from `--reference` when
/// it exists there, else rendered (and written there).
pub(super) fn reference(
    scene: &Scene,
    args: &Args,
    target: Option<&Target>,
    bar: &ProgressBar,
) -> Result<Image, CliError> {
    let (w, h) = args.size;
    if let Some(path) = target.and_then(Target::path)
        && path.exists()
    {
        let (image, made_for) = decode_16bit(path, (w, h))?;
        if made_for != scene_key(args) {
            return Err(CliError::usage(format!(
                "--reference {}: made for another scene ({made_for}), not {}",
                path.display(),
                scene_key(args)
            )));
        }
        return Ok(image);
    }
    bar.reset();
    bar.set_message("the reference");
    let progress = |rows: u64, total: u64| {
        bar.set_length(total);
        bar.inc(rows);
    };
    let last = if args.motion && args.frames > 1 {
        scene.at_frame(args.frames - 1)
    } else {
        scene.clone()
    };
    let image = last.reference_with_progress(w, h, &progress);
    if let Some(target) = target {
        target.write(&encode_16bit(&image, &scene_key(args))?)?;
    }
    Ok(image)
}

/// What a reference depends on besides its size: the lights' number,
/// radius and placement (or the mesh scene's triangles asked for), and
/// the frame they moved to.
fn scene_key(args: &Args) -> String {
    let frame = if args.motion { args.frames - 1 } else { 0 };
    if let Some(triangles) = args.mesh_lights {
        return format!("mesh-lights={triangles} seed={} frame={frame}", args.seed);
    }
    format!(
        "lights={} light-radius={} seed={} frame={frame}",
        args.lights, args.light_radius, args.seed
    )
}
