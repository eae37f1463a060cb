//! The `ris` binary: its main job, its JSON, and its handling of bad flags.

mod binary;

use binary::{json, ris};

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
        vec!["tune", "--budget", "50ms"],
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
            case.extend(["--reuse-weights", "balance"]);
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
        (&["render", "--draws", "3"], "--draws"),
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
    ];
    for (args, flag) in cases {
        let out = ris(args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let stderr = String::from_utf8(out.stderr).unwrap();
        assert_eq!(stderr.trim_end().lines().count(), 1, "{args:?}: {stderr}");
        assert!(stderr.contains(flag), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
        assert!(out.stdout.is_empty(), "{args:?}");
    }
}

/// `ris compare --json` prints one object with a row per method, M and K,
/// each limit row at ratio 1 and every time positive; every end-to-end row
/// of RIS has its ratio to RIS by CDF at its M and K; every row on weights
/// in memory names the fastest CDF way at its M and K, which is one of the
/// CDF ways, is measured at that M and K, and has ratio 1 to itself. (A
/// timing run, but the test asserts only the report's shape, never a speed.)
#[test]
fn compare_reports_every_method() {
    let report = json(&["compare", "--repeats", "1", "--json"]);
    let rows = report["rows"].as_array().unwrap();
    let find = |method: &str, m: u64, k: u64| {
        rows.iter()
            .find(|r| r["method"] == method && r["candidates"] == m && r["draws"] == k)
    };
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
        let ratio = row["ratio_to_limit"].as_f64().unwrap();
        if row["method"] == "bare-sum" || row["method"] == "book-bare-loop" {
            assert_eq!(ratio, 1.0);
        }
        let method = row["method"].as_str().unwrap();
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
            "1s",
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
