//! `ris figure`: the law of the resampled Y moves from p to g as M grows.

#![cfg(feature = "cli")]

use std::path::PathBuf;
use std::process::Command;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("ris-figure-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// The total-variation distance of Y's law to g/∫g falls monotonically in
/// M; at M = 1 it equals TV(p, g/∫g) within 0.01, and at M = 256 it is below
/// 0.02. The SVG is written whole.
///
/// Statistics: with 4·10⁵ candidate sets and 50 bins, the binned law's
/// sampling noise adds about ½·Σ_b √(2 Var_b / π) ≤ 4.5e-3 / √M to a
/// distance (Var_b ≤ q_b / (M·N) per bin, Rao–Blackwellised); the
/// measured steps are 0.036, 0.020, 0.0048 and 0.0016, each several times
/// the noise of the two distances it separates. The seed is fixed.
#[test]
fn distance_to_target_falls_with_m() {
    let out = scratch("figure.svg");
    let output = Command::new(env!("CARGO_BIN_EXE_ris"))
        .args(["figure", "--json", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(report["problem"], "cos_sin4");
    let rows = report["rows"].as_array().unwrap();
    let m: Vec<u64> = rows
        .iter()
        .map(|r| r["candidates"].as_u64().unwrap())
        .collect();
    assert_eq!(m, [1, 2, 8, 32, 256]);
    let tv: Vec<f64> = rows
        .iter()
        .map(|r| r["tv_to_target"].as_f64().unwrap())
        .collect();
    for pair in tv.windows(2) {
        assert!(pair[1] < pair[0], "{tv:?}");
    }
    let source = report["tv_source_to_target"].as_f64().unwrap();
    assert!((tv[0] - source).abs() < 0.01, "{} vs {source}", tv[0]);
    assert!(tv[4] < 0.02, "{tv:?}");
    // ½∫|1/2 − g/∫g| by a finer rule in the test itself.
    let n = 200_000;
    let total = {
        let g = |t: f64| t.cos() + t.sin().powi(4);
        let h = 2.0 / n as f64;
        let norm: f64 = (0..n).map(|i| g((i as f64 + 0.5) * h) * h).sum();
        0.5 * (0..n)
            .map(|i| (0.5 - g((i as f64 + 0.5) * h) / norm).abs() * h)
            .sum::<f64>()
    };
    assert!((source - total).abs() < 1e-6);
    let svg = std::fs::read_to_string(&out).unwrap();
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    assert!(svg.contains("M = 256"));
}

#[test]
fn unwritable_out_fails_cleanly() {
    let out = std::env::temp_dir()
        .join("ris-no-such-dir")
        .join("figure.svg");
    let output = Command::new(env!("CARGO_BIN_EXE_ris"))
        .args(["figure", "--trials", "10", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(output.status.code(), Some(2));
    let stderr = String::from_utf8(output.stderr).unwrap();
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    assert!(stderr.contains("--out"), "{stderr}");
    assert!(!out.exists());
}
