//! The `ris` binary: its main job, its JSON, and its handling of bad flags.

mod binary;

use std::fs;
use std::process::Output;
use std::time::{Duration, Instant};

use binary::{json, ris, ris_within};

/// Every row of the default `ris book` agrees with the exact integral within
/// 4 standard errors. Per row the false-alarm rate of a 4σ bound is 6.3e-5
/// (normal two-sided tail), 3.8e-4 over the six rows; the seed is fixed, so
/// the outcome is deterministic.
#[test]
fn book_rows_agree_with_the_exact_value() {
    let report = json(&["book", "--json"]);
    assert_eq!(report["problem"], "book");
    let exact = report["exact"].as_f64().unwrap();
    assert!((exact - (-2.0 * 2f64.cos() + 4.0 * 2f64.sin() - 2.0)).abs() < 1e-15);
    let rows = report["rows"].as_array().unwrap();
    let methods: Vec<_> = rows.iter().map(|r| r["method"].as_str().unwrap()).collect();
    assert_eq!(
        methods,
        [
            "uniform",
            "importance",
            "ris-cdf",
            "ris-reservoir",
            "ris-cdf-k",
            "ris-reservoir-k"
        ]
    );
    for row in rows {
        let mean = row["mean"].as_f64().unwrap();
        let sigma = row["std_error"].as_f64().unwrap();
        assert!(sigma > 0.0);
        assert!((mean - exact).abs() < 4.0 * sigma, "{row}");
        assert!(row["seconds"].as_f64().unwrap() > 0.0);
        assert!(row["ns_per_candidate"].as_f64().unwrap() > 0.0);
    }
    let field = |i: usize, key: &str| rows[i][key].as_u64().unwrap();
    assert_eq!(
        (
            field(0, "candidates"),
            field(0, "estimates"),
            field(0, "draws")
        ),
        (1, 1_000_000, 1)
    );
    assert_eq!(
        (
            field(3, "candidates"),
            field(3, "estimates"),
            field(3, "draws")
        ),
        (100, 100_000, 1)
    );
    assert_eq!(
        (
            field(5, "candidates"),
            field(5, "estimates"),
            field(5, "draws")
        ),
        (100, 100_000, 10)
    );
}

/// `--json` prints exactly one JSON object, and nothing else, from every
/// subcommand and every render method (`render --method ris --json` used to
/// print a line of text).
#[test]
fn every_subcommand_and_method_prints_one_json_object() {
    let dir = std::env::temp_dir().join(format!("ris-json-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("out.png");
    let out = out.to_str().unwrap();
    let figure = dir.join("figure.svg");
    let mut cases: Vec<Vec<&str>> = vec![
        vec!["book", "--n", "10"],
        vec![
            "figure",
            "--trials",
            "100",
            "--out",
            figure.to_str().unwrap(),
        ],
        vec!["tune", "--budget", "3s"],
    ];
    for method in [
        "is",
        "ris",
        "ris-k",
        "reuse",
        "spatiotemporal",
        "mis",
        "all",
    ] {
        let mut case = vec![
            "render", "--method", method, "--size", "8x6", "--lights", "4", "--spp", "4",
            "--frames", "3", "--motion", "--out", out,
        ];
        // Only the flags that the method uses: any other is an error.
        if method != "is" {
            case.extend(["--m", "4"]);
        }
        if ["reuse", "spatiotemporal", "all"].contains(&method) {
            case.extend(["--reuse-weights", "balance", "--visibility", "biased"]);
        }
        if ["spatiotemporal", "all"].contains(&method) {
            case.push("--permutation-sampling");
        }
        if method == "ris-k" {
            // Any K, not only powers of two.
            case.extend(["--draws", "3"]);
        }
        if method == "mis" {
            // BSDF candidates need lights they can hit.
            case.extend(["--light-radius", "0.1"]);
        }
        cases.push(case);
    }
    for mut args in cases {
        args.push("--json");
        let report = json(&args);
        assert!(report.is_object(), "{args:?}: {report}");
        if args[0] == "render" && args[2] != "all" {
            assert_eq!(report["method"], args[2], "{report}");
            assert_eq!(report["out"], out, "{report}");
            assert!(report["shadow_rays"].as_u64().unwrap() > 0, "{report}");
            assert!(report["mse"].as_f64().unwrap().is_finite(), "{report}");
            assert_eq!(report["frames"], 3, "{report}");
            assert_eq!(report["motion"], true, "{report}");
            let reuses = ["reuse", "spatiotemporal"].contains(&args[2]);
            let weights = if reuses {
                "balance".into()
            } else {
                serde_json::Value::Null
            };
            assert_eq!(report["reuse_weights"], weights, "{report}");
            let visibility = if reuses {
                "biased".into()
            } else {
                serde_json::Value::Null
            };
            assert_eq!(report["visibility"], visibility, "{report}");
            let evaluations = report["target_evaluations"].as_u64().unwrap();
            assert_eq!(evaluations == 0, args[2] == "is", "{report}");
        }
        if args[0] == "render" && args[2] == "all" {
            let rows = report["rows"].as_array().unwrap();
            let st: Vec<_> = rows
                .iter()
                .filter(|r| r["method"] == "spatiotemporal")
                .collect();
            assert_eq!(st.len(), 2, "{report}");
            assert!(
                st.iter().all(|r| r["reuse_weights"] == "balance"),
                "{report}"
            );
            assert!(st.iter().all(|r| r["visibility"] == "biased"), "{report}");
        }
    }
}

#[test]
fn book_flags_shape_the_rows() {
    let report = json(&[
        "book", "--m", "7", "--n", "50", "--draws", "3", "--seed", "9", "--json",
    ]);
    for row in report["rows"].as_array().unwrap().iter().skip(2) {
        assert_eq!(row["candidates"], 7);
        assert_eq!(row["estimates"], 50);
    }
    assert_eq!(report["rows"][5]["draws"], 3);
    assert_eq!(report["rows"][0]["estimates"], 500);
    // The seed decides the result.
    let again = json(&[
        "book", "--m", "7", "--n", "50", "--draws", "3", "--seed", "9", "--json",
    ]);
    assert_eq!(report["rows"][3]["mean"], again["rows"][3]["mean"]);
}

#[test]
fn book_with_one_estimate_reports_no_standard_error() {
    let report = json(&["book", "--n", "1", "--json"]);
    assert!(report["rows"][3]["std_error"].is_null());
    let out = ris(&["book", "--n", "1"]);
    assert!(out.status.success());
    assert!(!String::from_utf8_lossy(&out.stdout).contains("NaN"));
}

#[test]
fn book_table_names_every_method() {
    let out = ris(&["book", "--n", "100"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    for method in [
        "uniform",
        "importance",
        "ris-cdf",
        "ris-reservoir",
        "ris-cdf-k",
        "ris-reservoir-k",
    ] {
        assert!(text.lines().any(|l| l.starts_with(method)), "{method}");
    }
    assert!(text.contains("2.4694834"));
}

#[test]
fn bad_flags_give_one_line_and_status_2() {
    let cases: &[(&[&str], &str)] = &[
        (&["book", "--m", "0"], "--m"),
        (&["book", "--m", "-3"], "--m"),
        (&["book", "--m", "1e400"], "--m"),
        (&["book", "--m", "x"], "--m"),
        (&["book", "--n", "0"], "--n"),
        (&["book", "--draws", "-1"], "--draws"),
        (&["book", "--seed", "x"], "--seed"),
        (&["book", "--seed", "-1"], "--seed"),
        (&["book", "--unknown"], "--unknown"),
        (&["book", "--n"], "--n"),
        (&["nonsense"], "nonsense"),
        (&["figure", "--trials", "0"], "--trials"),
        (&["figure", "--trials", "-3"], "--trials"),
        (&["figure", "--trials", "1e400"], "--trials"),
        (&["figure", "--seed", "x"], "--seed"),
        (&["figure", "--bogus"], "--bogus"),
        (&["figure", "--out"], "--out"),
        (&["book", "--sources", "x"], "--sources"),
        (&["book", "--sources", "foo:3"], "--sources"),
        (&["book", "--sources", "uniform:0"], "--sources"),
        (&["book", "--mis", "constant"], "--sources"),
        (
            &["book", "--sources", "uniform:1", "--mis", "bogus"],
            "--mis",
        ),
        (&["tune", "--budget", "0s"], "--budget"),
        (&["tune", "--budget", "x"], "--budget"),
        (&["tune", "--error", "-1"], "--error"),
        (&["tune", "--error", "0"], "--error"),
        (&["tune", "--integrand-cost-ns", "x"], "--integrand-cost-ns"),
        (&["tune", "--problem", "nowhere"], "--problem"),
        (&["render", "--size", "0x5"], "--size"),
        (&["render", "--size", "64"], "--size"),
        (&["render", "--draws", "0"], "--draws"),
        (&["render", "--draws", "1025"], "--draws"),
        (&["render", "--lights", "0"], "--lights"),
        (&["render", "--method", "foo"], "--method"),
        (&["render", "--m", "-1"], "--m"),
        (&["render", "--shadow-ray-ns", "x"], "--shadow-ray-ns"),
        (&["render", "--light-radius", "0.3"], "--light-radius"),
        (&["render", "--light-radius", "-0.1"], "--light-radius"),
        (&["render", "--light-radius", "x"], "--light-radius"),
        (
            &["render", "--light-radius", "0.1", "--lights", "65"],
            "--light-radius",
        ),
        (&["render", "--bsdf-m", "0"], "--bsdf-m"),
        (&["render", "--reuse-weights", "bogus"], "--reuse-weights"),
        (&["render", "--biased"], "--biased"),
        (&["render", "--cap", "0"], "--cap"),
        (&["render", "--cap", "x"], "--cap"),
        (&["render", "--frames", "0"], "--frames"),
        (&["render", "--reuse-m", "0"], "--reuse-m"),
        (&["compare", "--repeats", "0"], "--repeats"),
        (&["compare", "--repeats", "x"], "--repeats"),
        (&["compare", "--bogus"], "--bogus"),
        (&["compare", "--blocks", "0"], "--blocks"),
        (&["compare", "--core", "x"], "--core"),
        (&["compare", "--core", "0", "--no-pin"], "--no-pin"),
    ];
    for (args, flag) in cases {
        assert_usage_error(&ris(args), args, &[flag]);
    }
}

/// A usage error: status 2, one line on standard error that names each of
/// `mentions`, no panic and no debug dump, and nothing on standard output.
fn assert_usage_error(out: &Output, args: &[&str], mentions: &[&str]) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{args:?}: {stderr}");
    assert!(stderr.starts_with("error: "), "{args:?}: {stderr}");
    for mention in mentions {
        assert!(
            stderr.contains(mention),
            "{args:?}: {stderr} lacks {mention}"
        );
    }
    for dump in ["panicked", "{", "}"] {
        assert!(!stderr.contains(dump), "{args:?}: {stderr}");
    }
    assert!(out.stdout.is_empty(), "{args:?}");
}

/// How long a refused run may take: every check below runs before the
/// work starts (the costliest, 2²⁰ lights' placement, takes some 0.1 s),
/// so 10 s leaves room for a loaded machine; each of these inputs ran for
/// minutes, or aborted, before they were checked.
const REFUSED_WITHIN: Duration = Duration::from_secs(10);

/// Every input of issue 22 that aborted or never ended, and its class (the
/// value one past the flag's stated maximum, and values within each flag's
/// maximum whose product is past the run's work, busy-time or memory
/// limit), ends within [`REFUSED_WITHIN`] with status 2 and one line that
/// names the flag, its value and "too large (at most …)". The value one
/// past each single flag's maximum is tried by `help_states_each_maximum`.
#[test]
fn huge_values_are_refused_at_once() {
    let cases: &[(&[&str], &[&str])] = &[
        // The inputs of the issue.
        (
            &["figure", "--trials", "18446744073709551615"],
            &[
                "--trials",
                "18446744073709551615",
                "too large (at most 10000000)",
            ],
        ),
        (
            &["render", "--size", "32x32", "--lights", "99999999999"],
            &["--lights", "99999999999", "too large (at most 1048576)"],
        ),
        (
            &["book", "--m", "4294967296", "--n", "1"],
            &["--m", "4294967296", "too large (at most 16777216)"],
        ),
        (
            &[
                "book",
                "--draws",
                "18446744073709551615",
                "--m",
                "10",
                "--n",
                "10",
            ],
            &[
                "--draws",
                "18446744073709551615",
                "too large (at most 16777216)",
            ],
        ),
        (
            &["render", "--size", "32x32", "--spp", "99999999999999"],
            &["--spp", "99999999999999", "too large (at most 1048576)"],
        ),
        (
            &[
                "render",
                "--size",
                "32x32",
                "--m",
                "999999999999",
                "--spp",
                "1",
            ],
            &["--m", "999999999999", "too large (at most 65536)"],
        ),
        (
            &[
                "render",
                "--size",
                "32x32",
                "--method",
                "reuse",
                "--neighbours",
                "100000",
            ],
            &["--neighbours", "100000", "too large (at most 256)"],
        ),
        (
            &["book", "--m", "99999999999999999999"],
            &[
                "--m",
                "99999999999999999999",
                "too large (at most 16777216)",
            ],
        ),
        (
            &["render", "--m", "99999999999999999999"],
            &["--m", "99999999999999999999", "too large (at most 65536)"],
        ),
        // One past each stated maximum: help_states_each_maximum tries
        // each flag's; these are the lists and sizes.
        (
            &["book", "--sources", "uniform:16777217"],
            &["--sources", "too large (at most 16777216)"],
        ),
        (
            &["book", "--sources", "uniform:9000000,linear:9000000"],
            &["--sources", "18000000", "too large (at most 16777216)"],
        ),
        (
            &["compare", "--repeats", "101"],
            &["--repeats", "too large (at most 100)"],
        ),
        (
            &["compare", "--repeats", "2", "--blocks", "3"],
            &["--blocks 3", "at most --repeats (2)"],
        ),
        (
            &["compare", "--core", "4096"],
            &["--core 4096", "cores (0 to"],
        ),
        (
            &["render", "--lights", "1048577"],
            &["--lights", "too large (at most 1048576)"],
        ),
        (
            &["render", "--bsdf-m", "65537"],
            &["--bsdf-m", "too large (at most 65536)"],
        ),
        (
            &["render", "--reuse-m", "65537"],
            &["--reuse-m", "too large (at most 65536)"],
        ),
        (
            &["render", "--frames", "1025"],
            &["--frames", "too large (at most 1024)"],
        ),
        (
            &["render", "--radius", "8193"],
            &["--radius", "too large (at most 8192)"],
        ),
        (
            &["render", "--shadow-ray-ns", "1000001"],
            &["--shadow-ray-ns", "too large (at most 1000000)"],
        ),
        (
            &["render", "--size", "8193x8"],
            &["--size", "8193x8", "too large (at most 8192 pixels a side)"],
        ),
        (
            &["render", "--size", "8x99999999999999999999"],
            &["--size", "too large (at most 8192 pixels a side)"],
        ),
        // Each flag within its maximum, the run past its limits.
        (
            &["book", "--n", "1000000000"],
            &[
                "--n 1000000000",
                "work units, too large (at most 1.00e10 work units)",
            ],
        ),
        (
            &["book", "--m", "16777216", "--n", "1000"],
            &["--m 16777216", "--n 1000", "work units, too large (at most"],
        ),
        (
            &["book", "--draws", "16777216", "--n", "1000"],
            &["--draws 16777216", "work units, too large (at most"],
        ),
        (
            &["render", "--size", "256x256", "--lights", "1048576"],
            &["--lights 1048576", "work units, too large (at most"],
        ),
        (
            &["render", "--size", "256x256", "--spp", "1048576"],
            &["--spp 1048576", "work units, too large (at most"],
        ),
        (
            &["render", "--size", "256x256", "--m", "65536"],
            &["--method ris", "work units, too large (at most"],
        ),
        (
            &[
                "render",
                "--method",
                "reuse",
                "--reuse-weights",
                "balance",
                "--neighbours",
                "256",
            ],
            &["--method reuse", "work units, too large (at most"],
        ),
        (
            &["render", "--method", "spatiotemporal", "--frames", "1024"],
            &["--method spatiotemporal", "work units, too large (at most"],
        ),
        (
            &[
                "render",
                "--size",
                "8192x8192",
                "--lights",
                "1",
                "--spp",
                "1",
                "--method",
                "is",
            ],
            &[
                "--size 8192x8192",
                "bytes, too large (at most 4.29e9 bytes)",
            ],
        ),
        (
            &[
                "render",
                "--size",
                "32x32",
                "--spp",
                "10000",
                "--shadow-ray-ns",
                "1000000",
            ],
            &[
                "--shadow-ray-ns 1000000",
                "ns of shadow-ray work, too large (at most 1.00e12",
            ],
        ),
        (
            &["render", "--method", "all", "--size", "1024x1024"],
            &["--method all", "too large (at most"],
        ),
        (
            &[
                "render",
                "--convergence",
                "--size",
                "1024x1024",
                "--spp",
                "1024",
            ],
            &["--convergence", "too large (at most"],
        ),
    ];
    let dir = binary::scratch("cli", "huge");
    let (image, figure) = (dir.join("out.png"), dir.join("figure.svg"));
    let (image, figure) = (image.to_str().unwrap(), figure.to_str().unwrap());
    for (args, mentions) in cases {
        // Into the scratch folder, which must stay empty.
        let mut args = args.to_vec();
        match args[0] {
            "figure" => args.extend(["--out", figure]),
            "render" => args.extend(["--out", image]),
            _ => {}
        }
        let start = Instant::now();
        let run = ris_within(&args, REFUSED_WITHIN);
        assert_usage_error(&run, &args, mentions);
        assert!(start.elapsed() < REFUSED_WITHIN, "{args:?}");
        assert!(
            binary::listing(&dir).is_empty(),
            "{args:?}: wrote something"
        );
    }
}

/// `ris compare --json` prints one object with a row per method, M and K,
/// each limit row at ratio 1 and every time positive; every end-to-end row
/// of RIS has its ratio to RIS by CDF at its M and K; every row on weights
/// in memory names the fastest CDF way at its M and K, which is one of the
/// CDF ways, is measured at that M and K, and has ratio 1 to itself; every
/// one-draw row on f64 weights has its ratio to the naive coin; the f32
/// rows are there with pbrt's f32 rule as their baseline; and every ratio
/// has a spread over the blocks, low ≤ high, with one block per repeat
/// here. (A timing run, but the test asserts only the report's shape,
/// never a speed.)
#[test]
fn compare_reports_every_method() {
    let report = json(&["compare", "--repeats", "2", "--json"]);
    assert_eq!(
        (report["repeats"].as_u64(), report["blocks"].as_u64()),
        (Some(2), Some(2))
    );
    let rows = report["rows"].as_array().unwrap();
    let find_in = |precision: &str, method: &str, m: u64, k: u64| {
        rows.iter().find(|r| {
            r["method"] == method
                && r["candidates"] == m
                && r["draws"] == k
                && r["precision"] == precision
        })
    };
    let find = |method: &str, m: u64, k: u64| find_in("f64", method, m, k);
    for row in rows {
        for field in [
            "ratio_to_baseline",
            "ratio_to_best_cdf",
            "ratio_to_coin",
            "ratio_to_ris_cdf",
        ] {
            let spread = &row[format!("{field}_spread")];
            assert_eq!(row[field].is_null(), spread.is_null(), "{field}: {row}");
            if let Some([lo, hi]) = spread.as_array().map(|s| [&s[0], &s[1]]) {
                let (lo, hi) = (lo.as_f64().unwrap(), hi.as_f64().unwrap());
                assert!(0.0 < lo && lo <= hi && hi.is_finite(), "{field}: {row}");
            }
        }
        let one_draw_f64 = row["precision"] == "f64" && row["draws"] == 1;
        let in_memory = !row["best_cdf"].is_null();
        assert_eq!(
            row["ratio_to_coin"].is_null(),
            !(one_draw_f64 && in_memory),
            "{row}"
        );
    }
    for m in [1, 8, 32, 128, 1024, 10_000, 1_000_000] {
        assert_eq!(find("chao-coin", m, 1).unwrap()["ratio_to_coin"], 1.0);
        for method in ["pbrt-coin-f32", "reservoir-f32", "reservoir-extend-f32"] {
            let row = find_in("f32", method, m, 1).unwrap_or_else(|| panic!("{method} M={m}"));
            assert!(row["best_cdf"].is_null(), "{row}");
            if method == "pbrt-coin-f32" {
                assert_eq!(row["ratio_to_baseline"], 1.0);
            }
        }
    }
    let has = |method: &str, m: u64, k: u64| find(method, m, k).is_some();
    let cdf_ways = [
        "cdf-scan",
        "cdf-table",
        "prefix-search",
        "alias-table",
        "sorted-uniforms",
        "rand-weighted-index",
    ];
    for m in [1, 8, 32, 128, 1024, 10_000, 1_000_000] {
        for (method, k) in [
            ("bare-sum", 1),
            ("cdf-scan", 1),
            ("cdf-table", 1),
            ("prefix-search", 1),
            ("alias-table", 1),
            ("sorted-uniforms", 1),
            ("rand-weighted-index", 1),
            ("chao-coin", 1),
            ("pbrt-coin", 1),
            ("plain-jump", 1),
            ("reservoir", 1),
            ("reservoir-extend", 1),
            ("multi", 1),
        ] {
            assert!(has(method, m, k), "{method} M={m} K={k}");
        }
        for k in [4, 16] {
            for method in [
                "cdf-scan",
                "cdf-table",
                "prefix-search",
                "alias-table",
                "sorted-uniforms",
                "multi",
                "multi-extend",
            ] {
                assert!(has(method, m, k), "{method} M={m} K={k}");
            }
        }
    }
    for m in [8, 32, 100, 10_000] {
        for k in [1, 4, 10, 16] {
            for method in ["book-bare-loop", "ris-cdf", "ris-reservoir"] {
                assert!(has(method, m, k), "{method} M={m} K={k}");
            }
            // The end-to-end rows compare with RIS by CDF at the same M, K.
            let versus = |method: &str| find(method, m, k).unwrap()["ratio_to_ris_cdf"].as_f64();
            assert_eq!(versus("ris-cdf"), Some(1.0));
            let ns = |method: &str| {
                find(method, m, k).unwrap()["ns_per_candidate"]
                    .as_f64()
                    .unwrap()
            };
            let ratio = versus("ris-reservoir").expect("a ratio to ris-cdf");
            // serde_json parses floats to within an ulp or so, not exactly.
            assert!((ratio / (ns("ris-reservoir") / ns("ris-cdf")) - 1.0).abs() < 1e-12);
        }
    }
    for row in rows {
        let ns = row["ns_per_candidate"].as_f64().unwrap();
        assert!(ns > 0.0, "{row}");
        let ratio = row["ratio_to_baseline"].as_f64().unwrap();
        if row["method"] == "bare-sum" || row["method"] == "book-bare-loop" {
            assert_eq!(ratio, 1.0);
        }
        let method = row["method"].as_str().unwrap();
        if row["precision"] == "f32" {
            continue;
        }
        if method.starts_with("book") || method.starts_with("ris-") {
            assert!(row["best_cdf"].is_null(), "{row}");
            assert!(row["ratio_to_best_cdf"].is_null(), "{row}");
            continue;
        }
        let best = row["best_cdf"].as_str().expect("a best CDF way");
        assert!(cdf_ways.contains(&best), "{row}");
        let (m, k) = (
            row["candidates"].as_u64().unwrap(),
            row["draws"].as_u64().unwrap(),
        );
        let best_row = find(best, m, k).expect("the best CDF way is a row at the same M and K");
        let best_ns = best_row["ns_per_candidate"].as_f64().unwrap();
        let versus = row["ratio_to_best_cdf"].as_f64().unwrap();
        // serde_json parses floats to within an ulp or so, not exactly.
        assert!((versus / (ns / best_ns) - 1.0).abs() < 1e-12, "{row}");
        if cdf_ways.contains(&method) {
            assert!(versus >= 1.0, "no CDF way beats the best: {row}");
        }
    }
}

/// `ris compare` pins itself to one core of those it may use (the last by
/// default, or `--core`'s), reports which, and `--no-pin` leaves it
/// unpinned. The pinned run's standard error names no failure.
#[test]
fn compare_pins_to_a_core_or_says_it_did_not() {
    let pinned = json(&["compare", "--repeats", "1", "--core", "0", "--json"]);
    assert!(pinned["core"].as_u64().is_some(), "{}", pinned["core"]);
    let free = json(&["compare", "--repeats", "1", "--no-pin", "--json"]);
    assert!(free["core"].is_null());
}

/// `--stratified` and `--sources … --mis …` add their rows, each within 4
/// standard errors of the exact value (6.3e-5 false alarms per row; the
/// seed is fixed), with M the sum of the source counts.
#[test]
fn book_adds_stratified_and_mis_rows() {
    for mis in ["balance", "constant"] {
        let report = json(&[
            "book",
            "--stratified",
            "--sources",
            "uniform:4,linear:4",
            "--mis",
            mis,
            "--json",
        ]);
        let rows = report["rows"].as_array().unwrap();
        let methods: Vec<_> = rows.iter().map(|r| r["method"].as_str().unwrap()).collect();
        let expected_mis = format!("ris-mis-{mis}");
        assert_eq!(
            &methods[6..],
            ["ris-stratified", "ris-stratified-k", expected_mis.as_str()]
        );
        let exact = report["exact"].as_f64().unwrap();
        for row in &rows[6..] {
            let (mean, sigma) = (
                row["mean"].as_f64().unwrap(),
                row["std_error"].as_f64().unwrap(),
            );
            assert!((mean - exact).abs() < 4.0 * sigma, "{row}");
        }
        assert_eq!(rows[8]["candidates"], 8);
        assert_eq!(rows[7]["draws"], 10);
    }
}

/// `ris tune --json` prints one object with T_X, T_Y, the best (M, K) with
/// its efficiency over importance sampling, and a row per grid point; the
/// plot is written whole. (A timing run: only the report's shape and its
/// internal consistency are asserted, never a speed.)
#[test]
fn tune_reports_its_grid_and_recommendation() {
    let dir = std::env::temp_dir().join(format!("ris-tune-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let plot = dir.join("tune.svg");
    let plot_arg = plot.to_str().unwrap();
    for problem in ["book", "cos_sin4", "lighting"] {
        let report = json(&[
            "tune",
            "--problem",
            problem,
            "--budget",
            "4s",
            "--plot",
            plot_arg,
            "--json",
        ]);
        assert_eq!(report["problem"], problem);
        assert!(report["t_x_ns"].as_f64().unwrap() > 0.0);
        assert!(report["t_y_ns"].as_f64().unwrap() > 0.0);
        let within = |value: &serde_json::Value, interval: &serde_json::Value| {
            let (lo, hi) = (interval[0].as_f64().unwrap(), interval[1].as_f64().unwrap());
            let value = value.as_f64().unwrap();
            lo <= value && value <= hi
        };
        for key in [
            "t_x_ns",
            "t_y_ns",
            "overhead_ns",
            "slot_ns",
            "acceptance_ns",
            "multi_ns",
            "estimates_needed",
            "predicted_seconds",
        ] {
            let interval = &report[format!("{key}_interval")];
            assert!(within(&report[key], interval), "{key}: {report}");
        }
        assert!(report["model_error"].as_f64().unwrap() >= 0.0);
        let rows = report["rows"].as_array().unwrap();
        assert!(rows.iter().any(|r| r["candidates"] == 1 && r["draws"] == 1));
        let best = &report["best"];
        let best_row = rows
            .iter()
            .find(|r| r["candidates"] == best["candidates"] && r["draws"] == best["draws"])
            .expect("the best is a row");
        let efficiency = |r: &serde_json::Value| r["efficiency"].as_f64().unwrap();
        assert!(rows.iter().all(|r| efficiency(r) <= efficiency(best_row)));
        for row in rows {
            for key in ["variance", "ns_per_estimate", "efficiency"] {
                let interval = row[format!("{key}_interval")].as_array().unwrap();
                let (lo, hi) = (interval[0].as_f64().unwrap(), interval[1].as_f64().unwrap());
                let value = row[key].as_f64().unwrap();
                assert!(lo <= value && value <= hi, "{key}: {row}");
            }
            assert!(row["model_ns_per_estimate"].as_f64().unwrap() > 0.0);
            assert!(within(
                &row["model_ns_per_estimate"],
                &row["model_ns_per_estimate_interval"]
            ));
        }
        let svg = std::fs::read_to_string(&plot).unwrap();
        assert!(svg.starts_with("<svg") && svg.contains("K = 1"));
    }
}

/// `ris render --method all --json` renders every method at equal time and
/// at equal shadow-ray count: the equal-count rows trace at most light
/// sampling's rays (fewer where an estimate at an occluder's point selects
/// nothing, all its candidates below the horizon), light sampling exactly
/// 8 per pixel (with point lights every pixel sees a surface), and every
/// row's MSE against the exact reference is finite. It writes the images and a reference that a second run loads.
#[test]
fn render_all_accounts_for_shadow_rays() {
    let dir = std::env::temp_dir().join(format!("ris-render-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("out.png");
    let reference = dir.join("ref.png");
    let args = [
        "render",
        "--method",
        "all",
        "--size",
        "16x12",
        "--lights",
        "16",
        "--spp",
        "8",
        "--m",
        "8",
        "--json",
        "--out",
        out.to_str().unwrap(),
        "--reference",
        reference.to_str().unwrap(),
    ];
    for _ in 0..2 {
        let report = json(&args);
        assert_eq!(report["lights"], 16);
        let rows = report["rows"].as_array().unwrap();
        let rays: Vec<u64> = rows
            .iter()
            .filter(|r| r["equal"] == "rays")
            .map(|r| r["shadow_rays"].as_u64().unwrap())
            .collect();
        assert_eq!(rays.len(), 5);
        assert_eq!(rays[0], 16 * 12 * 8, "is");
        assert!(rays.iter().all(|&r| r <= 16 * 12 * 8), "{rays:?}");
        for row in rows {
            assert!(row["mse"].as_f64().unwrap().is_finite(), "{row}");
            assert!(row["seconds"].as_f64().unwrap() > 0.0);
        }
        assert!(reference.exists());
        for method in ["is", "ris", "ris-k", "reuse", "spatiotemporal"] {
            assert!(dir.join(format!("out-{method}.png")).exists(), "{method}");
        }
    }
}

/// With spherical lights `ris render --method all` adds the MIS row (light
/// and BSDF candidates, balance heuristic), at equal rays tracing at most
/// light sampling's rays like every other row (which traces 8 per pixel
/// that sees a surface rather than a light); a cached reference is refused
/// for another scene, with one line and status 2.
#[test]
fn render_all_with_spherical_lights_adds_mis() {
    let dir = std::env::temp_dir().join(format!("ris-render-mis-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("out.png");
    let reference = dir.join("ref.png");
    let args = |seed: &'static str| {
        vec![
            "render".to_string(),
            "--method".into(),
            "all".into(),
            "--size".into(),
            "16x12".into(),
            "--lights".into(),
            "8".into(),
            "--light-radius".into(),
            "0.2".into(),
            "--spp".into(),
            "8".into(),
            "--m".into(),
            "8".into(),
            "--bsdf-m".into(),
            "4".into(),
            "--seed".into(),
            seed.into(),
            "--json".into(),
            "--out".into(),
            out.to_str().unwrap().into(),
            "--reference".into(),
            reference.to_str().unwrap().into(),
        ]
    };
    let first = args("3");
    let report = json(&first.iter().map(String::as_str).collect::<Vec<_>>());
    assert_eq!(report["light_radius"], 0.2);
    let rows = report["rows"].as_array().unwrap();
    let mis: Vec<_> = rows.iter().filter(|r| r["method"] == "mis").collect();
    assert_eq!(mis.len(), 2, "{rows:?}");
    let scene = ris_cli::lighting::Scene::new(8, 3).with_light_radius(0.2);
    let surfaces = (0..16 * 12)
        .filter(|p| scene.shading_point(p % 16, p / 16, 16, 12).is_some())
        .count() as u64;
    for row in rows.iter().filter(|r| r["equal"] == "rays") {
        let rays = row["shadow_rays"].as_u64().unwrap();
        if row["method"] == "is" {
            assert_eq!(rays, surfaces * 8, "{row}");
        }
        assert!(rays <= surfaces * 8, "{row}");
    }
    assert!(rows.iter().all(|r| r["mse"].as_f64().unwrap().is_finite()));
    assert!(dir.join("out-mis.png").exists());
    let other = args("4");
    let out = ris(&other.iter().map(String::as_str).collect::<Vec<_>>());
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    assert!(stderr.contains("another scene"), "{stderr}");
}

/// `--frames F` renders F frames for spatiotemporal reuse (its target
/// evaluations grow about F-fold: more than 2.5× from one frame to three)
/// and the last frame alone for spatial reuse (without motion, the same
/// report but for the frame count); `--cap` and `--reuse-m` reach the
/// render (a cap of 1 M and fewer fresh candidates change the error and
/// the count).
#[test]
fn render_frames_cap_and_reuse_m_reach_the_render() {
    let dir = std::env::temp_dir().join(format!("ris-frames-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("out.png");
    let run = |method: &str, extra: &[&str]| {
        let mut args = vec![
            "render", "--method", method, "--size", "12x10", "--lights", "20", "--spp", "2", "--m",
            "8", "--json", "--out",
        ];
        args.push(out.to_str().unwrap());
        args.extend_from_slice(extra);
        json(&args)
    };
    let evaluations = |report: &serde_json::Value| report["target_evaluations"].as_u64().unwrap();
    let one = run("spatiotemporal", &["--frames", "1", "--motion"]);
    let three = run("spatiotemporal", &["--frames", "3", "--motion"]);
    assert!(
        evaluations(&three) * 2 > evaluations(&one) * 5,
        "{one} {three}"
    );
    let spatial = |frames| run("reuse", &["--frames", frames]);
    let (a, b) = (spatial("1"), spatial("3"));
    assert_eq!(
        (a["mse"].clone(), evaluations(&a)),
        (b["mse"].clone(), evaluations(&b))
    );
    let capped = run(
        "spatiotemporal",
        &["--frames", "3", "--motion", "--cap", "1"],
    );
    assert_ne!(capped["mse"], three["mse"]);
    let fewer = run(
        "spatiotemporal",
        &["--frames", "3", "--motion", "--reuse-m", "2"],
    );
    assert!(evaluations(&fewer) < evaluations(&three), "{fewer} {three}");
}

/// The maximum each count, size, time and cost flag states in its `--help`
/// is the one its parser applies: the stated value is not refused as too
/// large, and one past it ends within [`REFUSED_WITHIN`] as a usage error
/// naming the flag, the value and "too large (at most" the maximum ")".
#[test]
fn help_states_each_maximum() {
    let cases: &[(&str, &str, &str)] = &[
        ("book", "--m", "16777216"),
        ("book", "--n", "1000000000"),
        ("book", "--draws", "16777216"),
        ("figure", "--trials", "10000000"),
        ("compare", "--repeats", "100"),
        ("render", "--lights", "1048576"),
        ("render", "--m", "65536"),
        ("render", "--bsdf-m", "65536"),
        ("render", "--spp", "1048576"),
        ("render", "--reuse-m", "65536"),
        ("render", "--neighbours", "256"),
        ("render", "--frames", "1024"),
        ("render", "--radius", "8192"),
        ("render", "--shadow-ray-ns", "1000000"),
        ("render", "--cap", "4294967295"),
    ];
    for &(command, flag, max) in cases {
        let help = ris(&[command, "--help"]);
        let text = String::from_utf8(help.stdout).unwrap();
        // The flag's paragraph: from its line to the next flag's.
        let start = text
            .find(&format!("{flag} <"))
            .unwrap_or_else(|| panic!("{command} {flag} in the help"));
        let end = text[start + 2..]
            .find("\n  -")
            .map_or(text.len(), |e| start + 2 + e);
        let paragraph = text[start..end]
            .split_whitespace()
            .collect::<Vec<_>>()
            .join(" ");
        assert!(paragraph.contains(max), "{command} {flag}: {paragraph}");
        let past = (max.parse::<u64>().unwrap() + 1).to_string();
        let args = [command, flag, &past];
        let too_large = format!("too large (at most {max})");
        assert_usage_error(
            &ris_within(&args, REFUSED_WITHIN),
            &args,
            &[flag, &past, &too_large],
        );
        let at = ris(&[command, flag, max, "--help"]);
        assert_eq!(
            at.status.code(),
            Some(0),
            "{command} {flag} {max}: {}",
            String::from_utf8_lossy(&at.stderr)
        );
    }
}

/// A flag that the chosen method does not use is a usage error naming the
/// flag and the method, for every such pair (`all` and `--convergence`
/// use them all); so is `mis` with point lights, which its BSDF
/// candidates cannot hit, and `--bsdf-m` with `all` and point lights,
/// where no method uses it.
#[test]
fn flags_that_do_not_apply_are_errors() {
    let dir = binary::scratch("cli", "apply");
    let (out, refused) = (dir.join("out.png"), dir.join("refused.png"));
    let (out, refused) = (out.to_str().unwrap(), refused.to_str().unwrap());
    let base = ["render", "--size", "8x8", "--lights", "4", "--spp", "1"];
    // A refused run is pointed at a path that must never appear.
    let refuse = |extra: &[&str], mentions: &[&str]| {
        let args = [&base[..], extra, &["--out", refused]].concat();
        assert_usage_error(&ris(&args), &args, mentions);
        assert!(!dir.join("refused.png").exists(), "{args:?}");
    };
    let flags: [(&str, &str, &[&str]); 10] = [
        (
            "--m",
            "4",
            &["ris", "ris-k", "mis", "reuse", "spatiotemporal"],
        ),
        ("--bsdf-m", "3", &["mis"]),
        ("--draws", "8", &["ris-k"]),
        ("--reuse-m", "4", &["reuse", "spatiotemporal"]),
        ("--neighbours", "3", &["reuse", "spatiotemporal"]),
        ("--radius", "3", &["reuse", "spatiotemporal"]),
        ("--reuse-weights", "z", &["reuse", "spatiotemporal"]),
        ("--cap", "4", &["reuse", "spatiotemporal"]),
        ("--visibility", "unbiased", &["reuse", "spatiotemporal"]),
        ("--boiling-filter", "0.2", &["reuse", "spatiotemporal"]),
    ];
    let methods = ["is", "ris", "ris-k", "mis", "reuse", "spatiotemporal"];
    for (flag, value, users) in flags {
        for method in methods {
            let extra = ["--method", method, flag, value, "--light-radius", "0.1"];
            if users.contains(&method) {
                let args = [&base[..], &extra, &["--json", "--out", out]].concat();
                let run = ris(&args);
                assert!(
                    run.status.success(),
                    "{args:?}: {}",
                    String::from_utf8_lossy(&run.stderr)
                );
            } else {
                let named = format!("--method {method}");
                refuse(&extra, &[flag, &named, "does not apply"]);
            }
        }
    }
    // The case: the first flag that does not apply is named.
    refuse(
        &[
            "--method",
            "is",
            "--reuse-weights",
            "z",
            "--draws",
            "8",
            "--bsdf-m",
            "3",
        ],
        &["--bsdf-m", "--method is"],
    );
    refuse(
        &["--method", "mis"],
        &["--method mis", "point lights", "--light-radius"],
    );
    refuse(
        &["--method", "all", "--bsdf-m", "3"],
        &["--bsdf-m", "--method all", "point lights"],
    );
    refuse(
        &["--convergence", "--bsdf-m", "3"],
        &["--bsdf-m", "--convergence", "point lights"],
    );
    // Permutation sampling permutes temporal reuse only.
    for method in ["is", "reuse"] {
        let named = format!("--method {method}");
        refuse(
            &["--method", method, "--permutation-sampling"],
            &["--permutation-sampling", &named, "does not apply"],
        );
    }
    // A boiling filter's strength lies in (0, 1].
    for bad in ["0", "1.5", "-0.2", "nan", "x"] {
        refuse(
            &["--method", "spatiotemporal", "--boiling-filter", bad],
            &["--boiling-filter", bad],
        );
    }
}

/// An output whose extension is not its format's is a usage error naming
/// the flag and the path, and nothing is written; the extension's case
/// does not matter, and a name without one is taken as it is.
#[test]
fn output_extensions_match_the_format() {
    let dir = binary::scratch("cli", "extension");
    let at = |name: &str| dir.join(name).to_str().unwrap().to_string();
    let render = ["render", "--size", "8x8", "--lights", "4", "--spp", "1"];
    let (jpg, png, svg) = (at("pic.jpg"), at("fig.png"), at("ref.svg"));
    let cases: Vec<(Vec<&str>, &str, &str)> = vec![
        ([&render[..], &["--out", &jpg]].concat(), "--out", "PNG"),
        (
            vec!["figure", "--trials", "100", "--out", &png],
            "--out",
            "SVG",
        ),
        (
            vec!["tune", "--budget", "1s", "--plot", &png],
            "--plot",
            "SVG",
        ),
        (
            [
                &render[..],
                &["--method", "all", "--out", &png, "--reference", &svg],
            ]
            .concat(),
            "--reference",
            "PNG",
        ),
    ];
    for (args, flag, format) in cases {
        let path = args[args.iter().position(|a| *a == flag).unwrap() + 1];
        assert_usage_error(&ris(&args), &args, &[&format!("{flag} {path}"), format]);
        assert!(
            binary::listing(&dir).is_empty(),
            "{args:?}: {:?}",
            binary::listing(&dir)
        );
    }
    for name in ["PIC.PNG", "picture"] {
        let path = at(name);
        let run = ris(&[&render[..], &["--out", &path]].concat());
        assert!(
            run.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&run.stderr)
        );
        assert!(fs::read(&path).unwrap().starts_with(b"\x89PNG"), "{name}");
    }
}

/// A `--reference` that is not a whole reference PNG is one plain line,
/// status 2, with no decoder's debug text: a valid signature followed by
/// garbage, a reference cut short, and a header that claims an image of
/// 100000x100000 pixels (60 GB of 16-bit RGB), refused by its size
/// before any of it is allocated, within [`REFUSED_WITHIN`].
#[test]
fn a_bad_reference_is_one_plain_line() {
    let dir = binary::scratch("cli", "reference");
    let reference = dir.join("reference.png");
    let path = reference.to_str().unwrap();
    let out = dir.join("out.png");
    let args = [
        "render",
        "--size",
        "8x8",
        "--lights",
        "4",
        "--spp",
        "1",
        "--method",
        "is",
        "--out",
        out.to_str().unwrap(),
        "--reference",
        path,
    ];
    let run = ris(&args);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let whole = fs::read(&reference).unwrap();
    let mut huge = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut huge, 100_000, 100_000);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Sixteen);
        encoder
            .add_text_chunk("ris-scale".into(), "1e0".into())
            .unwrap();
        encoder
            .add_text_chunk("ris-scene".into(), "lights=4".into())
            .unwrap();
        let mut writer = encoder.write_header().unwrap();
        // The decoder reads the header up to the first image data.
        writer
            .write_chunk(png::chunk::IDAT, b"not zlib data")
            .unwrap();
        drop(writer);
    }
    let cases: [(&[u8], &str); 3] = [
        (
            b"\x89PNG\r\n\x1a\ngarbage after a valid signature",
            "corrupt",
        ),
        (&whole[..whole.len() / 2], "ends early"),
        (&huge, "its size differs from --size"),
    ];
    for (bytes, reason) in cases {
        fs::write(&reference, bytes).unwrap();
        let run = ris_within(&args, REFUSED_WITHIN);
        assert_usage_error(&run, &args, &[&format!("--reference {path}"), reason]);
        assert!(!String::from_utf8_lossy(&run.stderr).contains("ChunkType"));
    }
}
