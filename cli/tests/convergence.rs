//! `ris render --convergence`: every method of `--method all` at doubling
//! budgets, its MSE falling as 1/budget, and the log–log plot.

mod binary;

use std::fs;
use std::path::{Path, PathBuf};

use binary::ris;
use serde_json::Value;

/// A fresh folder for one test.
fn scratch(test: &str) -> PathBuf {
    binary::scratch("convergence", test)
}

/// `ris render --convergence --json` with `args`, `--out` in `dir`.
fn convergence(dir: &Path, args: &[&str]) -> Value {
    let out = dir.join("out.png");
    let all = [
        &[
            "render",
            "--convergence",
            "--json",
            "--out",
            out.to_str().unwrap(),
        ][..],
        args,
    ]
    .concat();
    let run = ris(&all);
    assert!(
        run.status.success(),
        "{all:?}: {}",
        String::from_utf8_lossy(&run.stderr)
    );
    let text = String::from_utf8(run.stdout).unwrap();
    assert_eq!(text.trim().lines().count(), 1, "exactly one JSON object");
    serde_json::from_str(&text).unwrap()
}

/// The rows of `method`, as (spp, MSE).
fn series(report: &Value, method: &str) -> Vec<(f64, f64)> {
    report["rows"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|r| r["method"] == method)
        .map(|r| (r["spp"].as_f64().unwrap(), r["mse"].as_f64().unwrap()))
        .collect()
}

/// The least-squares slope of ln y against ln x.
fn slope(points: &[(f64, f64)]) -> f64 {
    let logs: Vec<(f64, f64)> = points.iter().map(|&(x, y)| (x.ln(), y.ln())).collect();
    let n = logs.len() as f64;
    let mx = logs.iter().map(|p| p.0).sum::<f64>() / n;
    let my = logs.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = logs.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = logs.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    sxy / sxx
}

/// The two scenes the tests render: point lights, and spherical ones
/// (which add `mis`), with the reuse radius small enough that a 32×32
/// image holds many independent neighbourhoods.
const SCENES: [&[&str]; 2] = [
    &["--lights", "50", "--radius", "3"],
    &["--lights", "16", "--light-radius", "0.1", "--radius", "3"],
];

/// Every method here is unbiased against an exact (point lights) or nearly
/// exact (spheres: 16×16 strata per penumbra) reference, so its MSE is its
/// variance, σ²/spp, and the least-squares slope of ln MSE against ln spp
/// over 1, 2, …, 256 spp (32×32 pixels) is −1 up to noise; the fit is
/// against spp, not the noisy seconds. The test averages each method's
/// slope over seeds 1…4 and asks it to be within TOLERANCE of −1.
///
/// The reuse rows render 2 frames (`--frames 2`), so that
/// `spatiotemporal` combines each pixel's reservoir from the first frame
/// and differs from spatial reuse at every budget (over one frame it is
/// spatial reuse, row for row); the other methods render the last frame
/// alone.
///
/// TOLERANCE comes from offline runs of exactly these settings, one slope
/// per seed and method (mean ± standard deviation). Over seeds 1…50 (the
/// methods that do not reuse): point lights: is −0.965 ± 0.064, ris
/// −1.001 ± 0.032, ris-k −1.002 ± 0.041; spheres: is −0.968 ± 0.079, ris
/// −0.992 ± 0.060, ris-k −1.012 ± 0.059, mis −1.004 ± 0.044. Over seeds
/// 1…30 (the reuse rows, pairwise weights, 2 frames, replayed through the
/// library, which matches the binary's slopes at seed 1 to the last
/// digit): point lights: reuse −1.004 ± 0.095, spatiotemporal
/// −1.003 ± 0.104; spheres: reuse −1.028 ± 0.049, spatiotemporal
/// −1.008 ± 0.052. The means sit a little above −1 for the heavy-tailed
/// light sampling, as expected: ln of a noisy MSE is biased low at small
/// budgets, where rare bright samples dominate the mean. The mean of 4
/// seeds has half the standard deviation, so the worst case, point-light
/// spatiotemporal reuse, is 0.003 + 4 × 0.104 / 2 = 0.211 from −1 at four
/// standard deviations beyond its offset: TOLERANCE = 0.22, which is 4.17
/// standard deviations on the tighter side for that row and 4.5 or more
/// for every other (is with spheres: (0.22 − 0.032) / 0.0395 = 4.8).
/// False alarm (normal, one-sided): 1.5e-5 for that row, under 1e-4 for
/// all 11 rows. Power: a bias flattens the slope (MSE → σ²/spp + bias²);
/// a mean slope off −1 by TOLERANCE + 1.28 × 0.052 = 0.29 fails with
/// probability 0.9 at the largest standard error of a 4-seed mean (point
/// light spatiotemporal's 0.104 / 2). The biased constant weighting (1/ΣM,
/// `--reuse-weights constant`, left out here) measured −0.58 with
/// spheres, 0.42 off, beyond that. An image that ignores spp has slope 0
/// and fails by far. The binary's own `slopes`
/// must agree with this fit.
#[test]
fn unbiased_methods_converge_as_one_over_budget() {
    const TOLERANCE: f64 = 0.22;
    const SEEDS: u64 = 4;
    let dir = scratch("slopes");
    for scene in SCENES {
        let mut sums: Vec<(String, f64)> = Vec::new();
        for seed in 1..=SEEDS {
            let seed = seed.to_string();
            let args = [
                &["--size", "32x32", "--spp", "256", "--seed", &seed][..],
                &["--frames", "2"],
                scene,
            ]
            .concat();
            let report = convergence(&dir, &args);
            // The second frame combines each pixel's first-frame reservoir
            // too: no budget may render what spatial reuse renders.
            let (spatial, temporal) = (series(&report, "reuse"), series(&report, "spatiotemporal"));
            assert_eq!(spatial.len(), temporal.len());
            for (s, t) in spatial.iter().zip(&temporal) {
                assert!(
                    s.1 != t.1,
                    "{scene:?} seed {seed}: spatiotemporal {t:?} is reuse's {s:?}"
                );
            }
            let fits = report["slopes"].as_array().unwrap();
            assert!(fits.len() >= 4, "{scene:?}");
            for (i, fit) in fits.iter().enumerate() {
                let method = fit["method"].as_str().unwrap();
                let points = series(&report, method);
                assert_eq!(points.len(), 9, "{method}: 1…256 spp");
                let slope = slope(&points);
                let reported = fit["slope"].as_f64().unwrap();
                assert!(
                    (reported - slope).abs() < 1e-9,
                    "{method}: {reported} against {slope}"
                );
                if seed == "1" {
                    sums.push((method.to_string(), 0.0));
                }
                assert_eq!(sums[i].0, method, "the same methods in the same order");
                sums[i].1 += slope;
            }
        }
        for (method, sum) in sums {
            let mean = sum / SEEDS as f64;
            assert!(
                (mean + 1.0).abs() < TOLERANCE,
                "{scene:?} {method}: mean slope {mean:.3} over seeds 1…{SEEDS}"
            );
        }
    }
}

/// The series: the methods of `--method all` (with `mis` for spherical
/// lights), each at 1, 2, 4, … spp ending at --spp, with pixels · spp · K
/// shadow rays (K = 4 for ris-k), positive seconds and MSE; the SVG goes to
/// `out-convergence.svg` beside --out, as the report says, with a legend
/// entry per method.
#[test]
fn the_series_covers_every_method_and_budget() {
    let dir = scratch("series");
    for (scene, methods) in SCENES.iter().zip([
        &["is", "ris", "ris-k", "reuse", "spatiotemporal"][..],
        &["is", "ris", "ris-k", "reuse", "spatiotemporal", "mis"],
    ]) {
        let args = [&["--size", "8x6", "--spp", "5"][..], scene].concat();
        let report = convergence(&dir, &args);
        let plot = dir.join("out-convergence.svg");
        assert_eq!(report["plot"], plot.to_str().unwrap());
        let rows = report["rows"].as_array().unwrap();
        let mut want = Vec::new();
        for &method in methods {
            for spp in [1, 2, 4, 5] {
                want.push((method.to_string(), spp));
            }
        }
        let got: Vec<(String, u64)> = rows
            .iter()
            .map(|r| {
                (
                    r["method"].as_str().unwrap().to_string(),
                    r["spp"].as_u64().unwrap(),
                )
            })
            .collect();
        assert_eq!(got, want);
        for r in rows {
            let draws = if r["method"] == "ris-k" { 4 } else { 1 };
            assert_eq!(
                r["shadow_rays"].as_u64().unwrap(),
                48 * r["spp"].as_u64().unwrap() * draws,
                "{r}"
            );
            assert!(r["seconds"].as_f64().unwrap() > 0.0, "{r}");
            assert!(r["mse"].as_f64().unwrap() > 0.0, "{r}");
        }
        let svg = fs::read_to_string(&plot).unwrap();
        for &method in methods {
            assert!(svg.contains(&format!("{method} (slope")), "{method}");
        }
    }
}

/// A `<text>` element of the SVG: its anchor point, its rotation, and its
/// text.
struct Label {
    x: f64,
    y: f64,
    rotated: bool,
    text: String,
}

/// The SVG's text elements (plotters writes the text on the line after the
/// opening tag).
fn labels(svg: &str) -> Vec<Label> {
    let attribute = |tag: &str, name: &str| -> f64 {
        let start = tag.find(&format!(" {name}=\"")).unwrap() + name.len() + 3;
        tag[start..].split('"').next().unwrap().parse().unwrap()
    };
    svg.split("<text")
        .skip(1)
        .map(|element| {
            let (tag, rest) = element.split_once('>').unwrap();
            Label {
                x: attribute(tag, "x"),
                y: attribute(tag, "y"),
                rotated: tag.contains("rotate("),
                text: rest.split("</text>").next().unwrap().trim().to_string(),
            }
        })
        .collect()
}

/// The axes' tick labels are in scientific notation (`1e-3`, `1e0`), at
/// least two per axis, and do not overlap: x labels (one row) at least
/// 40 px apart, wider than a label at the plot's font, and y labels (one
/// column) at least 14 px apart, taller than a line.
#[test]
fn ticks_are_scientific_and_apart() {
    let dir = scratch("ticks");
    convergence(&dir, &["--size", "8x8", "--spp", "16", "--lights", "20"]);
    let svg = fs::read_to_string(dir.join("out-convergence.svg")).unwrap();
    let scientific = |t: &str| {
        t.split_once('e').is_some_and(|(m, e)| {
            m.parse::<u32>().is_ok() && e.trim_start_matches('-').parse::<u32>().is_ok()
        })
    };
    let ticks: Vec<Label> = labels(&svg)
        .into_iter()
        .filter(|l| !l.rotated && scientific(&l.text))
        .collect();
    // The x labels share a y below the plot; the y labels share an x.
    let bottom = ticks.iter().map(|l| l.y).fold(0.0, f64::max);
    let mut xs: Vec<f64> = ticks
        .iter()
        .filter(|l| l.y == bottom)
        .map(|l| l.x)
        .collect();
    let left = ticks.iter().map(|l| l.x).fold(f64::INFINITY, f64::min);
    let mut ys: Vec<f64> = ticks.iter().filter(|l| l.x == left).map(|l| l.y).collect();
    assert!(xs.len() >= 2 && ys.len() >= 2, "{xs:?} {ys:?}");
    for (values, gap) in [(&mut xs, 40.0), (&mut ys, 14.0)] {
        values.sort_by(f64::total_cmp);
        for pair in values.windows(2) {
            assert!(pair[1] - pair[0] >= gap, "{values:?}");
        }
    }
}

/// Without `--json` the report is a table: a header naming the scene, one
/// row per render (method, spp, seconds, shadow rays, MSE), the slopes,
/// and where the plot went.
#[test]
fn the_table_lists_every_render() {
    let dir = scratch("table");
    let out = dir.join("out.png");
    let run = ris(&[
        "render",
        "--convergence",
        "--size",
        "8x6",
        "--lights",
        "4",
        "--spp",
        "4",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let text = String::from_utf8(run.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert!(
        lines[0].starts_with("convergence: 4 point lights, 8x6"),
        "{text}"
    );
    let header: Vec<&str> = lines[1].split_whitespace().collect();
    assert_eq!(
        header,
        ["method", "spp", "seconds", "shadow", "rays", "MSE"]
    );
    // 5 methods × budgets 1, 2, 4.
    assert_eq!(lines.len(), 2 + 15 + 2, "{text}");
    for (i, row) in lines[2..17].iter().enumerate() {
        let cells: Vec<&str> = row.split_whitespace().collect();
        assert_eq!(cells.len(), 5, "{row}");
        assert_eq!(cells[1], ["1", "2", "4"][i % 3], "{row}");
        assert!(cells[4].parse::<f64>().unwrap() > 0.0, "{row}");
    }
    assert!(lines[17].starts_with("slope of log MSE"), "{text}");
    let plot = dir.join("out-convergence.svg");
    assert!(lines[18].ends_with(plot.to_str().unwrap()), "{text}");
    assert!(plot.exists());
}
