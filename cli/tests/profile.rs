//! The cost profile of a reuse chain (`Scene::profile_frames`, `ris
//! render --profile`): its counts are exact, it renders the image that
//! `render_frames` renders, and with light presampling no candidate reads
//! the whole light list, at 10³ lights as at 10⁵. Counts only: the
//! profile's times are measurements, checked for their sum alone.

use ris::reuse::ReuseWeights;
use ris_cli::lighting::{Frames, Method, Presample, Reuse, Scene, Visibility};

fn spatiotemporal(weights: ReuseWeights, presample: Option<Presample>) -> Reuse {
    Reuse {
        candidates: 8,
        neighbours: 3,
        radius: 2.0,
        cap: 20,
        weights,
        temporal: true,
        visibility: Visibility::Off,
        boiling: None,
        permutation: false,
        presample,
    }
}

/// Per pixel and frame, over 4 frames of moving point lights above the
/// ground without occluders (every target positive, every neighbour
/// bringing a sample; `cli/tests/restir.rs` counts the same renders): 8
/// candidates; target evaluations 8 plus the combinations' (pairwise:
/// 2n − 2 for n = 4 spatial inputs, 2 for a temporal one), so
/// (4 · (8 + 6) + 3 · 2) / 4 = 15.5; reservoirs combined (4 · 3 + 3) / 4 =
/// 3.75; one ray. The image is `render_frames`'s, bit for bit, and the
/// four parts' times sum to the chain's.
#[test]
fn profile_counts_are_exact() {
    let scene = Scene::new(30, 2).without_occluders();
    let frames = Frames {
        count: 4,
        motion: true,
    };
    let reuse = spatiotemporal(ReuseWeights::Pairwise, None);
    let (image, profile) = scene.profile_frames(reuse, (16, 16), 2, frames, 5);
    let rendered = scene.render_frames(Method::Reuse(reuse), (16, 16), 2, frames, 5, &|_, _| {});
    assert_eq!(image, rendered);
    assert_eq!(profile.candidates.count, 8.0);
    assert_eq!(profile.target_evaluations.count, 15.5);
    assert_eq!(profile.bookkeeping.count, 3.75);
    assert_eq!(profile.rays.count, 1.0);
    assert_eq!(profile.whole_list_candidates, 8.0);
    assert_eq!(profile.presampled, 0.0);
    let parts = [
        profile.candidates,
        profile.target_evaluations,
        profile.bookkeeping,
        profile.rays,
    ];
    let sum: f64 = parts.iter().map(|c| c.nanoseconds).sum();
    assert!(sum > 0.0 && (sum - profile.nanoseconds()).abs() <= 1e-9 * sum);
    assert!(profile.target_nanoseconds > 0.0);
    // Spatial reuse renders the last frame alone: no temporal input.
    let spatial = Reuse {
        temporal: false,
        ..reuse
    };
    let (_, profile) = scene.profile_frames(spatial, (16, 16), 1, frames, 5);
    assert_eq!(profile.target_evaluations.count, 14.0);
    assert_eq!(profile.bookkeeping.count, 3.0);
}

/// With light presampling of S = 16 tiles of T = 64 lights, the counted
/// work of a chain per pixel and frame is the same at 10³ and 10⁵ point
/// lights: no candidate reads the whole light list or its alias table
/// (`whole_list_candidates` 0, where it is M = 8 without presampling),
/// and the presampling's alias-table draws are S · T = 1024 per frame
/// over the 32 × 32 pixels, exactly 1 per pixel, whatever L; candidates,
/// target evaluations, reservoirs combined and rays are equal too (no
/// occluders). The lights each candidate reads are checked against its
/// tile in `presample.rs`'s unit tests.
#[test]
fn presampled_candidates_do_not_grow_with_the_lights() {
    let frames = Frames {
        count: 3,
        motion: true,
    };
    let presample = Presample::new(16, 64).unwrap();
    let reuse = spatiotemporal(ReuseWeights::Pairwise, Some(presample));
    let counts: Vec<[f64; 6]> = [1_000, 100_000]
        .into_iter()
        .map(|lights| {
            let scene = Scene::new(lights, 7).without_occluders();
            let (_, p) = scene.profile_frames(reuse, (32, 32), 1, frames, 1);
            let (_, without) = scene.profile_frames(
                Reuse {
                    presample: None,
                    ..reuse
                },
                (32, 32),
                1,
                frames,
                1,
            );
            assert_eq!(without.whole_list_candidates, 8.0);
            [
                p.candidates.count,
                p.target_evaluations.count,
                p.bookkeeping.count,
                p.rays.count,
                p.presampled,
                p.whole_list_candidates,
            ]
        })
        .collect();
    assert_eq!(counts[0], counts[1]);
    assert_eq!(counts[0][0], 8.0);
    assert_eq!(counts[0][4], 1.0);
    assert_eq!(counts[0][5], 0.0);
}

mod binary;

/// `ris render --presample S,T` is validated, each bad value refused with
/// exit status 2 and one line naming the flag (a missing comma, S = 0, T
/// past 16384, S · T past 2²⁰, a word), and `--help` states its limits;
/// `--profile` applies only to the reuses and refuses `--reference`. A
/// profiled run prints its profile in the JSON, with its presampling and
/// no MSE, and as a table.
#[test]
fn presample_and_profile_flags() {
    let dir = binary::scratch("profile", "flags");
    let out = dir.join("out.png");
    let out = out.to_str().unwrap();
    for bad in ["8", "0,8", "8,16385", "1024,2048", "a,b"] {
        let run = binary::ris(&[
            "render",
            "--method",
            "reuse",
            "--presample",
            bad,
            "--out",
            out,
        ]);
        assert_eq!(run.status.code(), Some(2), "{bad}");
        let stderr = String::from_utf8(run.stderr).unwrap();
        assert!(stderr.contains("--presample"), "{bad}: {stderr}");
    }
    for (args, flag) in [
        (&["--method", "ris", "--profile"][..], "--profile"),
        (&["--method", "is", "--presample", "4,4"][..], "--presample"),
        (
            &["--method", "reuse", "--profile", "--reference", "r.png"][..],
            "--reference",
        ),
        // Emitting triangles are not in the light list that presampling
        // draws from.
        (
            &[
                "--method",
                "reuse",
                "--mesh-lights",
                "100",
                "--presample",
                "4,4",
            ][..],
            "emitting triangles",
        ),
    ] {
        let run = binary::ris(&[&["render", "--out", out][..], args].concat());
        assert_eq!(run.status.code(), Some(2), "{args:?}");
        let stderr = String::from_utf8(run.stderr).unwrap();
        assert!(stderr.contains(flag), "{args:?}: {stderr}");
    }
    let help = binary::ris(&["render", "--help"]);
    let help = String::from_utf8(help.stdout).unwrap();
    assert!(
        help.contains("S 1 to") && help.contains("1024, T 1 to 16384"),
        "{help}"
    );
    let args = [
        "render",
        "--method",
        "spatiotemporal",
        "--size",
        "16x16",
        "--lights",
        "300",
        "--frames",
        "2",
        "--presample",
        "4,32",
        "--profile",
        "--out",
        out,
    ];
    let report = binary::json(&[&args[..], &["--json"]].concat());
    assert_eq!(report["presample"], serde_json::json!([4, 32]));
    assert!(report["mse"].is_null(), "{report}");
    let profile = &report["profile"];
    assert_eq!(profile["candidates"]["count"], 32.0, "{report}");
    assert_eq!(profile["whole_list_candidates"], 0.0);
    assert_eq!(profile["presampled"], 128.0 / 256.0);
    let table = binary::ris(&args);
    assert!(table.status.success());
    let text = String::from_utf8(table.stdout).unwrap();
    for part in ["candidates", "target evaluations", "bookkeeping", "rays"] {
        assert!(text.lines().any(|l| l.starts_with(part)), "{part}: {text}");
    }
}
