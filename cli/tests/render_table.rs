//! The table of `ris render --method all` says what it measures: an
//! equal-time row far over its budget is marked and the table says why,
//! and every column is per frame.

mod binary;

use binary::{json, ris, scratch};

/// The margin past which an equal-time row is marked (`OVER_BUDGET` in
/// render/all.rs): 25%.
const OVER_BUDGET: f64 = 0.25;

/// An equal-time row is marked exactly when its seconds per frame exceed
/// light sampling's by more than 25%, in the JSON and in the table, whose
/// footnote gives the budget and the reason; every column's header says
/// "/frame". With `--spp 1`, M = 256 and
/// K = 8, one spp of `ris-k` does about 50 times light sampling's work at
/// its 1 spp, so its row (1 spp, the fewest) is always marked; light
/// sampling's own row never is.
#[test]
fn over_budget_rows_are_marked() {
    let dir = scratch("render-table", "over-budget");
    let out = dir.join("out.png");
    let args = [
        "render", "--method", "all", "--size", "24x16", "--lights", "64", "--spp", "1", "--m",
        "256", "--draws", "8", "--out",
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
    assert_eq!(row("is")["over_budget"], false);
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
