//! `ris tune --plot` end to end: the flags reach the SVG. (The y-axis rule
//! and the drawing of wild intervals are unit-tested in `tune.rs`, on
//! reports made up for them; a timing run cannot be made to be wild.)

use std::process::Command;

/// Every `<text>` content of an SVG from plotters, trimmed.
fn texts(svg: &str) -> Vec<&str> {
    svg.split("<text ")
        .skip(1)
        .filter_map(|rest| {
            let (_, rest) = rest.split_once('>')?;
            let (content, _) = rest.split_once("</text>")?;
            Some(content.trim())
        })
        .collect()
}

/// The plot's title names the problem and the `--integrand-cost-ns` given,
/// its numeric tick labels are short (scientific, not ten digits), and
/// importance sampling's level is in the legend.
#[test]
fn the_plot_names_its_problem_and_cost() {
    let output = Command::new(env!("CARGO_BIN_EXE_ris"))
        .args([
            "tune",
            "--problem",
            "cos_sin4",
            "--integrand-cost-ns",
            "250",
            "--budget",
            "3s",
            "--plot",
            "-",
        ])
        .output()
        .expect("the ris binary runs");
    assert!(output.status.success(), "{output:?}");
    let svg = String::from_utf8(output.stdout).expect("the SVG is UTF-8");
    let texts = texts(&svg);
    assert!(
        texts.contains(&"Efficiency against M: cos_sin4 problem, integrand +250 ns"),
        "{texts:?}"
    );
    assert!(
        texts.contains(&"importance sampling (M = K = 1)"),
        "{texts:?}"
    );
    let numbers: Vec<&str> = texts
        .iter()
        .copied()
        .filter(|t| t.parse::<f64>().is_ok())
        .collect();
    assert!(numbers.len() >= 6, "{texts:?}");
    for n in numbers {
        assert!(n.len() <= 7, "tick label {n} is long");
    }
}
