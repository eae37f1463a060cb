//! What `ris render` checks before it starts: that every flag given
//! applies to the method, that the method can work with the lights, and
//! that the run's work, busy time and memory stay within their limits.
//!
//! The need is estimated from the flags in work units
//! ([`MAX_WORK`]): per pixel and per estimate, a candidate or target
//! evaluation is one unit and a shadow ray one more per spherical light
//! (they are intersected one by one); the reuse weights of k inputs cost
//! k (constant), 2k (pairwise) or k² (1/Z, balance) evaluations. `all`
//! renders each method at --spp (equal rays) and at about the time of one
//! spatiotemporal chain (counted as light sampling's work, as many
//! estimates as the chain has units), after two timings of 1 spp; `--convergence` renders each at 1, 2, 4, … spp, at most
//! 2·spp in all; the reference evaluates every light at every pixel.

use ris_cli::lighting::Scene;

use super::{Args, MethodName, VisibilityName, WeightsName};
use crate::args::{MAX_MEMORY, MAX_WORK, product, within};
use crate::error::CliError;

/// The most lights (--lights).
pub const MAX_LIGHTS: u64 = 1 << 20;
/// The most candidates per estimate (--m, --bsdf-m, --reuse-m).
pub const MAX_CANDIDATES: u64 = 1 << 16;
/// The most estimates per pixel (--spp).
pub const MAX_SPP: u64 = 1 << 20;
/// The most neighbours per reuse (--neighbours).
pub const MAX_NEIGHBOURS: u64 = 256;
/// The most draws per candidate set: each is a shadow ray.
pub const MAX_DRAWS: u64 = 1024;
/// The most frames (--frames).
pub const MAX_FRAMES: u64 = 1024;
/// The largest reuse radius in pixels (--radius): an image's largest side.
pub const MAX_RADIUS: f64 = 8192.0;
/// The most busy work per shadow ray in nanoseconds (--shadow-ray-ns): 1 ms.
pub const MAX_SHADOW_RAY_NS: f64 = 1e6;
/// The most busy work of a whole run, in nanoseconds: 10¹² ns, about eight
/// minutes on two cores.
pub const MAX_BUSY_NS: u128 = 1_000_000_000_000;

/// Bytes per light and per copy of the scene, at most: the light, its
/// alias-table entry and its power.
const LIGHT_BYTES: u128 = 128;
/// Bytes per pixel that a run of one method keeps, at most: the reference
/// and the image (24 bytes each), the rows in flight and the PNG (64 bytes
/// measured at 1024x1024).
const PIXEL_BYTES: u128 = 128;
/// The same for `all` and `--convergence`, which keep light sampling's
/// image too and write several PNGs (545 bytes measured at 512x512).
const PIXEL_BYTES_ALL: u128 = 1024;
/// Bytes per pixel and per frame that reuse keeps, at most: what the pixel
/// sees and its surface per frame, and two reservoirs.
const REUSE_PIXEL_BYTES: u128 = 320;

/// The flags that only some methods use, by clap id, and those methods
/// (`all` and `--convergence` use every one).
const ONLY_FOR: [(&str, &[MethodName]); 13] = {
    use MethodName::*;
    const REUSE: &[MethodName] = &[Reuse, Spatiotemporal, All];
    [
        ("m", &[Ris, RisK, Mis, Reuse, Spatiotemporal, All]),
        ("bsdf_m", &[Mis, All]),
        ("draws", &[RisK, All]),
        ("reuse_m", REUSE),
        ("neighbours", REUSE),
        ("radius", REUSE),
        ("reuse_weights", REUSE),
        ("visibility", REUSE),
        ("boiling_filter", REUSE),
        ("permutation_sampling", &[Spatiotemporal, All]),
        ("cap", REUSE),
        ("presample", REUSE),
        ("profile", &[Reuse, Spatiotemporal]),
    ]
};

/// The method that runs: `all`'s list under `--convergence`.
fn effective(args: &Args) -> MethodName {
    if args.convergence {
        MethodName::All
    } else {
        args.method
    }
}

/// The name of the method on the command line.
fn method_flag(args: &Args) -> String {
    if args.convergence {
        "--convergence".into()
    } else {
        format!("--method {}", super::value_name(args.method))
    }
}

/// Refuses a flag given (`given`, clap ids) that the method does not use,
/// and `mis` with point lights, which its BSDF candidates cannot hit
/// (spheres and emitting triangles they can).
pub fn applies(args: &Args, given: &[String]) -> Result<(), CliError> {
    let method = effective(args);
    let area = args.light_radius > 0.0 || args.triangle_lights;
    if method == MethodName::Mis && !area {
        return Err(CliError::usage(
            "--method mis needs spherical lights (--light-radius above 0): its BSDF candidates cannot hit point lights",
        ));
    }
    if args.presample.is_some() && args.triangle_lights {
        return Err(CliError::usage(
            "--presample does not apply to emitting triangles: it presamples the scene's point or spherical lights",
        ));
    }
    if args.profile && given.iter().any(|g| g == "reference") {
        return Err(CliError::usage(
            "--reference does not apply with --profile: a profile renders no reference",
        ));
    }
    for (id, users) in ONLY_FOR {
        if !given.iter().any(|g| g == id) {
            continue;
        }
        let flag = format!("--{}", id.replace('_', "-"));
        if !users.contains(&method) {
            let names: Vec<&str> = users.iter().map(|&m| super::value_name(m)).collect();
            return Err(CliError::usage(format!(
                "{flag} does not apply to {}: only to --method {}",
                method_flag(args),
                names.join(", ")
            )));
        }
        if id == "bsdf_m" && method == MethodName::All && !area {
            return Err(CliError::usage(format!(
                "{flag} does not apply to {} with point lights: mis runs only with --light-radius above 0",
                method_flag(args)
            )));
        }
    }
    Ok(())
}

/// The cost of one estimate of `name` at one pixel: (work units, shadow
/// rays), over every frame it renders.
fn per_estimate(args: &Args, name: MethodName, area_lights: u128) -> (u128, u128) {
    let (m, k) = (args.m as u128, args.draws as u128);
    let reuse_m = args.reuse_m.unwrap_or(args.m) as u128;
    let combine = |inputs: u128| match args.reuse_weights {
        WeightsName::Constant => inputs,
        WeightsName::Pairwise => 2 * inputs,
        WeightsName::Z | WeightsName::Balance => inputs * inputs,
    };
    let spatial = combine(args.neighbours as u128 + 1);
    // Shadow rays per reuse chain and frame: the final shading's; with
    // visibility reuse one more; with visibility in the MIS weights at
    // most one per target evaluation of the combinations.
    let reuse_rays = |temporal: bool| match args.visibility {
        VisibilityName::Off => 1,
        VisibilityName::Biased => 2,
        VisibilityName::Unbiased => 2 + spatial + if temporal { combine(2) } else { 0 },
    };
    let (units, rays) = match name {
        MethodName::Is => (1, 1),
        MethodName::Ris => (m, 1),
        MethodName::RisK => (m, k),
        MethodName::Mis => (m + args.bsdf_m as u128 * (1 + area_lights), 1),
        MethodName::Reuse | MethodName::All => (reuse_m + spatial, reuse_rays(false)),
        MethodName::Spatiotemporal => {
            let frames = args.frames as u128;
            let rays = product(&[frames, reuse_rays(true)]);
            (product(&[frames, reuse_m + combine(2) + spatial]), rays)
        }
    };
    (units + rays * (1 + area_lights), rays)
}

/// Refuses a run whose estimated work, busy time or memory is past its
/// limit, with the flags that set it. `scene` is only asked which methods
/// `all` runs: its lights take at most [`MAX_LIGHTS`] · 64 bytes.
pub fn need(args: &Args, scene: &Scene) -> Result<(), CliError> {
    let pixels = product(&[args.size.0 as u128, args.size.1 as u128]);
    let lights = args.lights as u128;
    let area_lights = if args.light_radius > 0.0 { lights } else { 0 };
    let spp = args.spp as u128;
    let names = match effective(args) {
        MethodName::All => super::all::methods(scene),
        one => vec![one],
    };
    let is = per_estimate(args, MethodName::Is, area_lights);
    // `all`'s time budget is one chain of spatiotemporal reuse per pixel
    // and frame; every light-sampling estimate costs at least one unit,
    // so the chain's units over all its frames bound the estimates of
    // light sampling's work that fit it.
    let chain = per_estimate(args, MethodName::Spatiotemporal, area_lights).0;
    let (mut units, mut rays) = (0u128, 0u128);
    for &name in &names {
        let (u, r) = per_estimate(args, name, area_lights);
        // Estimates per pixel of this method, and the light sampling's
        // worth of equal-time work that `all` adds.
        let (estimates, equal_time) = if args.convergence {
            (2 * spp, 0)
        } else if names.len() > 1 {
            (spp + 2, chain)
        } else {
            (spp, 0)
        };
        units = units.saturating_add(product(&[estimates, u]) + product(&[equal_time, is.0]));
        rays = rays.saturating_add(product(&[estimates, r]) + product(&[equal_time, is.1]));
    }
    let loaded = args.reference.as_deref().is_some_and(|p| p.is_file());
    // --profile renders no reference.
    if !loaded && !args.profile {
        units = units.saturating_add(product(&[lights, 2 + area_lights]));
        rays = rays.saturating_add(lights);
    }
    let (units, rays) = (product(&[pixels, units]), product(&[pixels, rays]));
    let flags = format!(
        "--size {}x{} --lights {} --spp {} with {}",
        args.size.0,
        args.size.1,
        args.lights,
        args.spp,
        method_flag(args)
    );
    within(&flags, units, MAX_WORK, "work units")?;
    let busy = product(&[rays, args.shadow_ray_ns.ceil() as u128]);
    within(
        &format!("{flags} --shadow-ray-ns {}", args.shadow_ray_ns),
        busy,
        MAX_BUSY_NS,
        "ns of shadow-ray work",
    )?;
    let copies = 2 + if args.motion { args.frames as u128 } else { 0 };
    let reuse_frames = if names.contains(&MethodName::Spatiotemporal) {
        args.frames as u128
    } else if names.contains(&MethodName::Reuse) {
        1
    } else {
        0
    };
    let bytes = product(&[lights, copies, LIGHT_BYTES])
        + product(&[
            pixels,
            if names.len() > 1 {
                PIXEL_BYTES_ALL
            } else {
                PIXEL_BYTES
            },
        ])
        + product(&[pixels, reuse_frames, REUSE_PIXEL_BYTES]);
    within(
        &format!("{flags} --frames {}", args.frames),
        bytes,
        MAX_MEMORY,
        "bytes",
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use ris::reuse::Finished;
    use ris_cli::lighting::{Light, LightPoint, Seen, Surface};
    use std::mem::size_of;

    /// Every documented run: `ris render`'s default, the runs of
    /// docs/regenerate.sh and those the pages quote.
    const DOCUMENTED: [&str; 10] = [
        "",
        "--method all",
        "--convergence",
        "--method all --frames 8 --motion --reuse-m 8 --shadow-ray-ns 300 --out docs/render/lit.png --reference target/lit-reference.png",
        "--method all --frames 8 --motion --reuse-m 8 --shadow-ray-ns 3000 --spp 16 --out target/lit-3000ns.png --reference target/lit-reference.png",
        "--lights 16 --light-radius 0.25 --method all --frames 8 --motion --reuse-m 8 --shadow-ray-ns 300 --out docs/render/spheres.png --reference target/spheres-reference.png",
        "--convergence --frames 8 --motion --reuse-m 8 --shadow-ray-ns 300 --out docs/render/lit.png --reference target/lit-reference.png",
        "--convergence --frames 8 --motion --reuse-m 8",
        "--method spatiotemporal --lights 1000 --presample 128,1024 --frames 8 --motion --reuse-m 8 --shadow-ray-ns 300 --spp 1 --profile --json --out target/profile-1e3.png",
        "--method spatiotemporal --lights 100000 --presample 128,1024 --frames 8 --motion --reuse-m 8 --shadow-ray-ns 300 --spp 1 --profile --json --out target/profile-1e5.png",
    ];

    /// The command line `line` of `ris render`, and the flags it gives.
    fn parse(line: &str) -> (Args, Vec<String>) {
        let args = crate::args::parse_line::<Args>("render", line);
        let given = (line.split_whitespace())
            .filter_map(|w| w.strip_prefix("--"))
            .map(|w| w.replace('-', "_"))
            .collect();
        (args, given)
    }

    /// Every documented run passes every check, with the reference
    /// rendered anew (counted), so that no limit breaks a page's command.
    #[test]
    fn documented_runs_fit_their_limits() {
        for line in DOCUMENTED {
            let (args, given) = parse(line);
            let scene = Scene::new(args.lights, args.seed).with_light_radius(args.light_radius);
            applies(&args, &given).unwrap_or_else(|e| panic!("{line}: {e}"));
            need(&args, &scene).unwrap_or_else(|e| panic!("{line}: {e}"));
        }
    }

    /// The byte counts of the memory estimate hold the types they count.
    #[test]
    fn byte_counts_cover_the_types() {
        assert!(size_of::<Light>() as u128 + 16 + 8 <= LIGHT_BYTES);
        let per_frame = size_of::<Seen>() + size_of::<Option<Surface>>();
        let reservoirs = 2 * size_of::<Option<Finished<LightPoint>>>();
        assert!(
            (per_frame + reservoirs) as u128 <= REUSE_PIXEL_BYTES,
            "{per_frame} + {reservoirs}"
        );
    }
}
