//! The table of `ris render --method all` says what it measures: the
//! time budget is one chain of spatiotemporal reuse per pixel and frame,
//! which both reuses' equal-time rows run; an equal-time row far over its
//! budget is marked and the table says why, and every column is per
//! frame.

mod binary;

use binary::{json, ris, scratch};

/// The margin past which an equal-time row is marked (`OVER_BUDGET` in
/// render/all.rs): 25%.
const OVER_BUDGET: f64 = 0.25;

/// An equal-time row is marked exactly when its seconds per frame exceed
/// the budget (one spatiotemporal chain's) by more than 25%, in the JSON
/// and in the table, whose footnote gives the budget and the reason; every
/// column's header says "/frame". With M = 16 384 and K = 8, one spp of
/// `ris-k` evaluates 16 384 targets and traces 8 rays, while the budget's
/// chain, with `--reuse-m 1`, evaluates 1 + 2 + 2·6 = 15 targets and
/// traces 1 ray. Its combination bookkeeping costs several times its
/// evaluations (`ris render --profile`), and at M = 256 a run on a loaded
/// machine timed `ris-k` only 1.09 times the chain; at 1 000 times the
/// evaluations `ris-k`'s row (1 spp, the fewest) is always marked, and
/// the budget's own row never is.
#[test]
fn over_budget_rows_are_marked() {
    let dir = scratch("render-table", "over-budget");
    let out = dir.join("out.png");
    let args = [
        "render",
        "--method",
        "all",
        "--size",
        "24x16",
        "--lights",
        "64",
        "--spp",
        "1",
        "--m",
        "16384",
        "--reuse-m",
        "1",
        "--draws",
        "8",
        "--out",
    ];
    let args: Vec<&str> = args
        .iter()
        .copied()
        .chain([out.to_str().unwrap()])
        .collect();
    let report = json(&[&args[..], &["--json"]].concat());
    let budget = report["budget_seconds"].as_f64().unwrap();
    assert!(budget > 0.0, "{report}");
    let rows = report["rows"].as_array().unwrap();
    for row in rows {
        let seconds = row["seconds"].as_f64().unwrap();
        let marked = row["equal"] == "time" && seconds > budget * (1.0 + OVER_BUDGET);
        assert_eq!(row["over_budget"].as_bool(), Some(marked), "{row}");
    }
    let row = |method: &str| {
        rows.iter()
            .find(|r| r["method"] == method && r["equal"] == "time")
            .unwrap()
    };
    assert_eq!(row("spatiotemporal")["over_budget"], false);
    assert_eq!(row("ris-k")["spp"], 1);
    assert_eq!(row("ris-k")["over_budget"], true, "{report}");
    let table = ris(&args);
    assert!(table.status.success());
    let text = String::from_utf8(table.stdout).unwrap();
    let line = text
        .lines()
        .find(|l| l.starts_with("ris-k") && l.contains(" time "))
        .unwrap();
    assert!(line.contains('*'), "{text}");
    for column in ["s/frame", "rays/frame", "target evals/frame"] {
        assert!(text.contains(column), "{column} not in {text}");
    }
    assert!(
        text.contains("* over the equal-time budget of") && text.contains("by more than 25%"),
        "{text}"
    );
}

/// Every column is per frame: spatiotemporal reuse over 3 moving frames
/// evaluates targets per frame about as often as over 1 (its later frames
/// add a temporal input, so somewhat more: the ratio is in [0.8, 2]),
/// where the total over frames was 3.3 times as many; the rows that
/// render only the last frame count the same at 1 and 3 frames. The rows
/// at equal rays are compared, their spp fixed by `--spp`, not timed.
/// (The headers' "/frame" is checked with the marked row above.)
#[test]
fn columns_are_per_frame() {
    let dir = scratch("render-table", "per-frame");
    let out = dir.join("out.png");
    let run = |frames: &str| {
        json(&[
            "render",
            "--method",
            "all",
            "--size",
            "16x12",
            "--lights",
            "20",
            "--spp",
            "2",
            "--m",
            "8",
            "--frames",
            frames,
            "--json",
            "--out",
            out.to_str().unwrap(),
        ])
    };
    let (one, three) = (run("1"), run("3"));
    let per_frame = |report: &serde_json::Value, method: &str| {
        report["rows"]
            .as_array()
            .unwrap()
            .iter()
            .find(|r| r["method"] == method && r["equal"] == "rays")
            .unwrap()["target_evaluations_per_frame"]
            .as_f64()
            .unwrap()
    };
    let ratio = per_frame(&three, "spatiotemporal") / per_frame(&one, "spatiotemporal");
    assert!((0.8..=2.0).contains(&ratio), "{ratio}");
    for method in ["ris", "reuse"] {
        assert_eq!(
            per_frame(&three, method),
            per_frame(&one, method),
            "{method}"
        );
    }
}

/// The equal-time rows run reuse as renderers do: the budget is one chain
/// of spatiotemporal reuse per pixel and frame, whose own equal-time row
/// it is (its seconds are the budget, bit for bit); spatial and
/// spatiotemporal reuse run one chain per pixel at equal time (spp 1, and
/// at most one shadow ray per pixel, each of which sees the ground or an
/// occluder with point lights: fewer where an occluder's point faces away
/// from every candidate; two chains would trace up to two per pixel, so
/// more than one per pixel is refused and more than half is asked for),
/// and every other method renders the spp
/// that its timing of one spp fits into the budget, round(budget / one),
/// at least 1. At equal rays the reuses run `--spp` chains. Fails if the
/// budget is light sampling's (its seconds differ from the chain's) or if
/// a reuse's equal-time row runs several chains (its spp, and rays, grow).
#[test]
fn equal_time_is_one_chain_per_pixel_and_frame() {
    let dir = scratch("render-table", "one-chain");
    let out = dir.join("out.png");
    let report = json(&[
        "render",
        "--method",
        "all",
        "--size",
        "16x12",
        "--lights",
        "40",
        "--spp",
        "16",
        "--m",
        "8",
        "--reuse-m",
        "4",
        "--frames",
        "3",
        "--motion",
        "--shadow-ray-ns",
        "2000",
        "--json",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(report["budget_method"], "spatiotemporal", "{report}");
    assert_eq!(report["budget_chains"], 1);
    assert_eq!(report["rays_budget_spp"], 16);
    let budget = report["budget_seconds"].as_f64().unwrap();
    let rows = report["rows"].as_array().unwrap();
    let row = |method: &str, equal: &str| {
        rows.iter()
            .find(|r| r["method"] == method && r["equal"] == equal)
            .unwrap_or_else(|| panic!("{method} {equal}: {report}"))
    };
    let pixels = 16 * 12;
    for method in ["reuse", "spatiotemporal"] {
        let time = row(method, "time");
        assert_eq!(time["spp"], 1, "{time}");
        let rays = time["shadow_rays"].as_u64().unwrap();
        assert!(rays <= pixels && 2 * rays > pixels, "{time}");
        assert!(time["one_spp_seconds"].is_null(), "{time}");
        let rays = row(method, "rays");
        assert_eq!(rays["spp"], 16, "{rays}");
        assert!(
            rays["shadow_rays"].as_u64().unwrap() <= 16 * pixels,
            "{rays}"
        );
    }
    assert_eq!(
        row("spatiotemporal", "time")["seconds"].as_f64(),
        Some(budget)
    );
    for method in ["is", "ris", "ris-k"] {
        let time = row(method, "time");
        let one = time["one_spp_seconds"].as_f64().unwrap();
        let spp = ((budget / one).round() as u64).max(1);
        assert_eq!(time["spp"].as_u64(), Some(spp), "{time}");
    }
}
