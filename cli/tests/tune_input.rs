//! `ris tune` against the inputs that broke it: every flag's limit is an
//! exit status 2 that names the flag, its value and the limit, within its
//! time; `--budget` holds the wall time; and an answer has no `inf`, NaN
//! or saturated integer in it.

mod binary;

use std::process::Output;
use std::time::Instant;

use binary::ris;

/// Seconds a run may take beyond its budget to start (the lighting scene
/// and the integrand's busy loop are built before the budget starts) and
/// to fit and print at the end, on a loaded 2-core machine.
const STARTUP: f64 = 1.5;

/// The budget's stated margin (`ris tune --help`): 5%.
const MARGIN: f64 = 0.05;

/// `ris tune` with `args`, and its wall time in seconds.
fn tune(args: &[&str]) -> (Output, f64) {
    let start = Instant::now();
    let out = ris(&[&["tune"], args].concat());
    (out, start.elapsed().as_secs_f64())
}

/// Each bad input and its class exits with status 2 and a message that
/// names the flag and the limit, and ends within its time: at once for a
/// flag's own limit, within the budget for a tolerance that the
/// measurements show cannot be met.
#[test]
fn bad_inputs_exit_2_with_the_reason() {
    let cases: [(&[&str], &[&str], f64); 13] = [
        (
            &["--budget", "1s", "--integrand-cost-ns", "1e12"],
            &["--integrand-cost-ns", "1e12", "too large (at most 1e8)"],
            0.0,
        ),
        (
            &["--integrand-cost-ns", "1e9"],
            &["--integrand-cost-ns", "too large (at most 1e8)"],
            0.0,
        ),
        (
            &["--budget", "1s", "--integrand-cost-ns", "2e7"],
            &[
                "--integrand-cost-ns 20000000",
                "--budget 1s",
                "at least 70.400 s",
                "at most 2.841e5 ns",
            ],
            0.0,
        ),
        (
            &["--integrand-cost-ns", "-1"],
            &["--integrand-cost-ns", "0 or more"],
            0.0,
        ),
        (
            &["--budget", "86401s"],
            &["--budget", "86401s", "too large (at most 24h"],
            0.0,
        ),
        (&["--budget", "1e400s"], &["--budget", "too large"], 0.0),
        (&["--budget", "0s"], &["--budget", "positive duration"], 0.0),
        (
            &["--budget", "soon"],
            &["--budget", "positive duration"],
            0.0,
        ),
        (&["--error", "0"], &["--error", "positive number"], 0.0),
        (&["--error", "nan"], &["--error", "positive number"], 0.0),
        (
            &["--error", "1e-3", "--relative-error", "1e-2"],
            &["--error", "--relative-error", "cannot be used with"],
            0.0,
        ),
        (
            &["--error", "1e-300", "--budget", "3s"],
            &["--error 1e-300", "more than 2^64"],
            3.0,
        ),
        (
            &["--relative-error", "1e-300", "--budget", "3s"],
            &["--relative-error 1e-300", "more than 2^64"],
            3.0,
        ),
    ];
    for (args, needles, budget) in cases {
        let (out, seconds) = tune(args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        for needle in needles {
            assert!(
                stderr.contains(needle),
                "{args:?}: {needle:?} not in {stderr}"
            );
        }
        assert!(stderr.trim().lines().count() <= 4, "{args:?}: {stderr}");
        assert!(
            !stderr.contains("inf ") && !stderr.contains("NaN"),
            "{stderr}"
        );
        let limit = budget * (1.0 + MARGIN) + STARTUP;
        assert!(
            seconds <= limit,
            "{args:?} took {seconds:.2} s, more than {limit:.2} s"
        );
        assert!(
            out.stdout.is_empty(),
            "{args:?}: nothing on standard output"
        );
    }
}

/// `--budget` is a hard limit on the wall time: a run ends within
/// `budget · (1 + 5%)` and [`STARTUP`], with a cheap integrand, with a
/// costly one (20 µs a call, a thousand times the book's own), and on the
/// lighting problem. (The 3 s
/// budget took 7.5 s.)
#[test]
fn the_budget_holds_the_wall_time() {
    for args in [
        &["--budget", "3s"][..],
        &["--budget", "3s", "--integrand-cost-ns", "2e4"],
        &["--budget", "5s", "--problem", "lighting"],
    ] {
        let budget: f64 = args[1].trim_end_matches('s').parse().unwrap();
        let (out, seconds) = tune(&[args, &["--json"]].concat());
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{args:?}: {stderr}");
        let limit = budget * (1.0 + MARGIN) + STARTUP;
        assert!(
            seconds <= limit,
            "{args:?} took {seconds:.2} s, more than {limit:.2} s"
        );
    }
}

/// Every number of the JSON answer is finite (serde writes a non-finite
/// float as `null`), N is below 2^53 so that it is exact, a
/// recommendation that pays has an interval above 1, and the lighting
/// problem's default tolerance is relative: ε = 1% of the pixel's value,
/// so N is a count a renderer could spend, where the absolute 1e-3 asked
/// for billions.
#[test]
fn answers_are_numbers() {
    for problem in ["book", "lighting"] {
        let report = binary::json(&["tune", "--problem", problem, "--budget", "5s", "--json"]);
        let text = report.to_string();
        assert!(!text.contains("null"), "{problem}: {text}");
        let n = report["estimates_needed"].as_u64().unwrap();
        assert!((1..1 << 53).contains(&n), "{problem}: {n}");
        let best = &report["best"];
        if best["pays"].as_bool().unwrap() {
            assert!(
                best["efficiency_vs_is_interval"][0].as_f64().unwrap() > 1.0,
                "{best}"
            );
        }
        assert!(report["blocks"].as_u64().unwrap() >= 6, "{problem}");
        if problem == "lighting" {
            assert_eq!(report["relative_error"].as_f64(), Some(1e-2));
            let mean = report["target_error"].as_f64().unwrap() / 1e-2;
            assert!(mean > 0.0, "{text}");
            assert!(n < 100_000_000, "lighting: N = {n}");
        } else {
            assert!(report.get("relative_error").is_none(), "{text}");
        }
    }
}
