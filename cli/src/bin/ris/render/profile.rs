//! `ris render --profile`: the cost profile of a reuse chain per pixel
//! and frame ([`Profile`]), rendered, timed and printed.

use std::io::{self, Write};

use indicatif::ProgressBar;
use ris_cli::lighting::{Image, Method, Profile, Scene};

use super::Args;

/// The image of `--method reuse` or `spatiotemporal` at `--spp` chains,
/// its seconds per frame (the profile's four parts, without its
/// calibration pass) and its profile.
pub(super) fn profiled(scene: &Scene, args: &Args, bar: &ProgressBar) -> (Image, f64, Profile) {
    let Method::Reuse(reuse) = args.method(args.method) else {
        unreachable!("--profile applies only to the reuses (check::applies)")
    };
    bar.set_message("profiling");
    let (image, profile) =
        scene.profile_frames(reuse, args.size, args.spp, args.frames(), args.seed);
    let pixels = (args.size.0 * args.size.1) as f64;
    // Per frame of one chain, times the chains per pixel.
    let seconds = profile.nanoseconds() * pixels * args.spp as f64 * 1e-9;
    (image, seconds, profile)
}

/// The profile as a table: each part's count and ns per pixel and frame,
/// and its share of the chain's time.
pub(super) fn print(profile: &Profile, out: &mut impl Write) -> io::Result<()> {
    let total = profile.nanoseconds();
    writeln!(
        out,
        "cost of a chain per pixel and frame ({total:.1} ns; one target evaluation {:.1} ns):",
        profile.target_nanoseconds
    )?;
    writeln!(
        out,
        "{:<20} {:>10} {:>10} {:>7}",
        "part", "count", "ns", "share"
    )?;
    for (name, cost) in [
        ("candidates", profile.candidates),
        ("target evaluations", profile.target_evaluations),
        ("bookkeeping", profile.bookkeeping),
        ("rays", profile.rays),
    ] {
        writeln!(
            out,
            "{name:<20} {:>10.2} {:>10.1} {:>6.1}%",
            cost.count,
            cost.nanoseconds,
            100.0 * cost.nanoseconds / total
        )?;
    }
    writeln!(
        out,
        "(bookkeeping counts the reservoirs combined; presampling drew {:.3} lights per pixel and frame, {:.2} candidates read the whole light list)",
        profile.presampled, profile.whole_list_candidates
    )
}
