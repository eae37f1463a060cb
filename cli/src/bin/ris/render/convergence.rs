//! `ris render --convergence`: every method's MSE as its budget doubles,
//! plotted against seconds.
//!
//! Each method of `--method all` ([`methods`]) renders at 1, 2, 4, … spp
//! up to `--spp` (`--spp` itself last when it is not a power of two),
//! [`SEEDS`] times with independent seeds, each render timed and its MSE
//! against the reference (rendered, or loaded from `--reference`, as for
//! `all`); a point is the mean over the seeds, its error bar the mean's
//! 95% normal interval, ±1.96 standard errors. One seed per point let
//! noise alone bend a line (light sampling's rose from 4 to 8 spp). An unbiased estimator's MSE is its
//! variance, `σ²/spp`, so on log–log axes its line falls with slope −1;
//! a biased one flattens at its squared bias. The SVG plots MSE against
//! seconds, the measure of cost that is fair across methods of different
//! cost per sample, with light sampling in black as the baseline: a line
//! below it is the better method at equal time. The plot goes beside
//! `--out`, as `<stem>-convergence.svg` (`out.png` → `out-convergence.svg`).

use std::io::{self, Write};
use std::path::Path;

use indicatif::ProgressBar;
use plotters::prelude::*;
use ris::batch::Moments;
use ris_cli::lighting::Scene;
use serde::Serialize;

use super::all::{beside, describe, methods, reference, reference_target};
use super::{Args, MethodName, label, timed};
use crate::error::CliError;
use crate::figure::line_key;
use crate::output::{self, Channel, Target};

/// Renders per point of the series, each with its own seed.
pub const SEEDS: u64 = 3;

/// One point of the series: a method at one budget, over [`SEEDS`]
/// renders.
#[derive(Debug, Serialize)]
struct Row {
    method: &'static str,
    spp: usize,
    /// The mean seconds per frame over the seeds.
    seconds: f64,
    /// The last seed's shadow rays.
    shadow_rays: u64,
    /// Against the reference, over pixels and channels: the mean over the
    /// seeds.
    mse: f64,
    /// The standard error of that mean, `s/√SEEDS`.
    mse_std_error: f64,
    /// The renders averaged.
    seeds: u64,
}

/// One method's least-squares slope of ln MSE against ln spp: −1 for an
/// unbiased estimator, up to noise.
#[derive(Debug, Serialize)]
struct Fit {
    method: &'static str,
    slope: f64,
}

/// The report of `--convergence`.
#[derive(Debug, Serialize)]
struct Report {
    lights: usize,
    light_radius: f64,
    width: usize,
    height: usize,
    /// The busy work added to each shadow ray, in nanoseconds.
    shadow_ray_ns: f64,
    /// Frames rendered; the error is the last one's, the seconds are per
    /// frame.
    frames: usize,
    /// Where the SVG went.
    plot: String,
    rows: Vec<Row>,
    slopes: Vec<Fit>,
}

/// The budgets: 1, 2, 4, … while below `spp`, then `spp`.
fn budgets(spp: usize) -> Vec<usize> {
    let mut series: Vec<usize> = std::iter::successors(Some(1usize), |&n| n.checked_mul(2))
        .take_while(|&n| n < spp)
        .collect();
    series.push(spp);
    series
}

/// The least-squares slope of `ln y` against `ln x` over the points with
/// both positive; NaN with fewer than two distinct x.
fn loglog_slope(points: impl IntoIterator<Item = (f64, f64)>) -> f64 {
    let logs: Vec<(f64, f64)> = points
        .into_iter()
        .filter(|&(x, y)| x > 0.0 && y > 0.0)
        .map(|(x, y)| (x.ln(), y.ln()))
        .collect();
    let n = logs.len() as f64;
    let mean_x = logs.iter().map(|p| p.0).sum::<f64>() / n;
    let mean_y = logs.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = logs.iter().map(|p| (p.0 - mean_x).powi(2)).sum();
    let sxy: f64 = logs.iter().map(|p| (p.0 - mean_x) * (p.1 - mean_y)).sum();
    if sxx > 0.0 { sxy / sxx } else { f64::NAN }
}

/// Renders the series, writes the plot and prints the table.
pub fn run(scene: &Scene, args: &Args, out: &Target, bar: &ProgressBar) -> Result<(), CliError> {
    let Some(out_path) = out.path() else {
        return Err(CliError::usage(
            "--out -: --convergence writes its plot beside --out; give it a file path",
        ));
    };
    let plot_path = beside(out_path, "convergence").with_extension("svg");
    let plot_to = Target::new("--out", &plot_path);
    plot_to.check()?;
    let reference_to = reference_target(args)?;
    let reference = reference(scene, args, reference_to.as_ref(), bar)?;
    let names = methods(scene);
    let series = budgets(args.spp);
    let mut rows = Vec::new();
    for &name in &names {
        let method = args.method(name);
        for (i, &spp) in series.iter().enumerate() {
            let message = format!("{}, {spp} spp", label(name));
            let (mut mse, mut seconds, mut rays) = (Moments::new(), Moments::new(), 0);
            for s in 0..SEEDS {
                // A seed per budget and render: every render is independent.
                let seed = args.seed.wrapping_add(101 + i as u64 * SEEDS + s);
                let (image, time) = timed(scene, method, args, (spp, seed), (bar, &message));
                mse.add(image.mse(&reference));
                seconds.add(time);
                rays = image.shadow_rays;
            }
            rows.push(Row {
                method: label(name),
                spp,
                seconds: seconds.mean(),
                shadow_rays: rays,
                mse: mse.mean(),
                mse_std_error: (mse.sample_variance().unwrap_or(0.0) / SEEDS as f64).sqrt(),
                seeds: SEEDS,
            });
        }
    }
    bar.finish_and_clear();
    let slopes = names
        .iter()
        .map(|&name| {
            let method = label(name);
            let points = rows
                .iter()
                .filter(|r| r.method == method)
                .map(|r| (r.spp as f64, r.mse));
            Fit {
                method,
                slope: loglog_slope(points),
            }
        })
        .collect();
    let report = Report {
        lights: args.lights,
        light_radius: args.light_radius,
        width: args.size.0,
        height: args.size.1,
        shadow_ray_ns: args.shadow_ray_ns,
        frames: args.frames,
        plot: plot_to.to_string(),
        rows,
        slopes,
    };
    plot_to.write(plot(&report, label(MethodName::Is))?.as_bytes())?;
    if args.json {
        output::print_json(&report)
    } else {
        Channel::Stdout.print(|text| print_table(&report, scene, args, &plot_path, text))
    }
}

/// The header, one row per render, the slopes, and where the plot went.
fn print_table(
    report: &Report,
    scene: &Scene,
    args: &Args,
    plot: &Path,
    out: &mut impl Write,
) -> io::Result<()> {
    let (kind, reference) = describe(scene, args);
    writeln!(
        out,
        "convergence: {} {kind}, {}x{}, +{} ns per shadow ray; reference: {reference}; MSE over pixels and channels; each row the mean over {SEEDS} renders of independent seeds (their standard errors in --json, ±1.96 of them the plot's bars)",
        args.lights, args.size.0, args.size.1, args.shadow_ray_ns
    )?;
    writeln!(
        out,
        "{:<13} {:>6} {:>9} {:>12} {:>11}",
        "method", "spp", "seconds", "shadow rays", "MSE"
    )?;
    for r in &report.rows {
        writeln!(
            out,
            "{:<13} {:>6} {:>9.3e} {:>12} {:>11.4e}",
            r.method, r.spp, r.seconds, r.shadow_rays, r.mse
        )?;
    }
    let slopes: Vec<String> = report
        .slopes
        .iter()
        .map(|f| format!("{} {:.2}", f.method, f.slope))
        .collect();
    writeln!(
        out,
        "slope of log MSE against log spp (-1 when unbiased): {}",
        slopes.join(", ")
    )?;
    writeln!(out, "MSE against seconds written to {}", plot.display())
}

/// `[lo, hi]` widened to whole decades, so that a log axis always has at
/// least two ticks (at powers of ten, labelled `1e-3`, …); a degenerate
/// range becomes one decade each side of its value.
fn decades(lo: f64, hi: f64) -> (f64, f64) {
    if !(lo > 0.0 && hi.is_finite() && hi >= lo) {
        return (0.1, 10.0);
    }
    let (a, b) = (lo.log10().floor(), hi.log10().ceil());
    let b = if b > a { b } else { a + 1.0 };
    (10f64.powf(a), 10f64.powf(b))
}

/// A method's error bars, `(seconds, low, high)`: the mean MSE ± 1.96
/// standard errors, the low end kept at `floor` or above on the log axis.
fn bars(report: &Report, method: &str, floor: f64) -> Vec<(f64, f64, f64)> {
    report
        .rows
        .iter()
        .filter(|r| r.method == method && r.seconds > 0.0 && r.mse > 0.0)
        .map(|r| {
            let half = 1.96 * r.mse_std_error;
            (r.seconds, (r.mse - half).max(floor), r.mse + half)
        })
        .collect()
}

/// The SVG: per method, MSE against seconds on log–log axes, a line with a
/// dot per budget; light sampling black and thicker, the baseline.
fn plot(report: &Report, baseline: &str) -> Result<String, CliError> {
    let points = |method: &str| -> Vec<(f64, f64)> {
        report
            .rows
            .iter()
            .filter(|r| r.method == method && r.seconds > 0.0 && r.mse > 0.0)
            .map(|r| (r.seconds, r.mse))
            .collect()
    };
    let all: Vec<(f64, f64)> = report
        .slopes
        .iter()
        .flat_map(|f| points(f.method))
        .collect();
    let fold = |f: fn(f64, f64) -> f64, start: f64, pick: fn(&(f64, f64)) -> f64| {
        all.iter().map(pick).fold(start, f)
    };
    let x = decades(
        fold(f64::min, f64::INFINITY, |p| p.0),
        fold(f64::max, 0.0, |p| p.0),
    );
    let y = decades(
        fold(f64::min, f64::INFINITY, |p| p.1),
        fold(f64::max, 0.0, |p| p.1),
    );
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (800, 560)).into_drawing_area();
        let error = |e: &dyn std::fmt::Display| CliError::failed(format!("drawing the plot: {e}"));
        root.fill(&WHITE).map_err(|e| error(&e))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!(
                    "MSE against time: {} lights, {}x{}, +{} ns per shadow ray, frame {}",
                    report.lights, report.width, report.height, report.shadow_ray_ns, report.frames
                ),
                ("sans-serif", 20),
            )
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(72)
            .build_cartesian_2d((x.0..x.1).log_scale(), (y.0..y.1).log_scale())
            .map_err(|e| error(&e))?;
        chart
            .configure_mesh()
            .x_labels(8)
            .y_labels(10)
            .x_label_formatter(&|v| format!("{v:.0e}"))
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .x_desc("seconds per frame")
            .y_desc("MSE against the reference")
            .draw()
            .map_err(|e| error(&e))?;
        let palette = [BLUE, RED, GREEN, MAGENTA, CYAN, RGBColor(230, 140, 0)];
        let mut colours = palette.iter().cycle();
        for fit in &report.slopes {
            let (colour, width) = if fit.method == baseline {
                (BLACK, 3)
            } else {
                (*colours.next().unwrap_or(&BLUE), 2)
            };
            let line = points(fit.method);
            chart
                .draw_series(LineSeries::new(line.clone(), colour.stroke_width(width)))
                .map_err(|e| error(&e))?
                .label(format!(
                    "{} (slope {:.2} against spp)",
                    fit.method, fit.slope
                ))
                .legend(line_key(colour.stroke_width(width)));
            chart
                .draw_series(line.into_iter().map(|p| Circle::new(p, 3, colour.filled())))
                .map_err(|e| error(&e))?;
            chart
                .draw_series(
                    bars(report, fit.method, y.0)
                        .into_iter()
                        .map(|(x, lo, hi)| {
                            PathElement::new(vec![(x, lo), (x, hi)], colour.stroke_width(1))
                        }),
                )
                .map_err(|e| error(&e))?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| error(&e))?;
        root.present().map_err(|e| error(&e))?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Doubling from 1, ending at --spp whether or not it is a power of two.
    #[test]
    fn budgets_double_up_to_spp() {
        assert_eq!(budgets(1), [1]);
        assert_eq!(budgets(2), [1, 2]);
        assert_eq!(budgets(64), [1, 2, 4, 8, 16, 32, 64]);
        assert_eq!(budgets(20), [1, 2, 4, 8, 16, 20]);
    }

    /// Exact power laws give their exponent; non-positive points are left
    /// out; one distinct x gives NaN.
    #[test]
    fn slope_of_a_power_law() {
        let law = |k: f64| (1..=6).map(move |i| (i as f64, 3.0 * (i as f64).powf(k)));
        assert!((loglog_slope(law(-1.0)) + 1.0).abs() < 1e-12);
        assert!((loglog_slope(law(0.5)) - 0.5).abs() < 1e-12);
        let with_zero = law(-2.0).chain([(7.0, 0.0), (0.0, 1.0)]);
        assert!((loglog_slope(with_zero) + 2.0).abs() < 1e-12);
        assert!(loglog_slope([(2.0, 1.0), (2.0, 3.0)]).is_nan());
    }

    fn row(method: &'static str, seconds: f64, mse: f64, mse_std_error: f64) -> Row {
        Row {
            method,
            spp: 1,
            seconds,
            shadow_rays: 0,
            mse,
            mse_std_error,
            seeds: SEEDS,
        }
    }

    /// Each point's bar is its mean ± 1.96 standard errors, kept above the
    /// axis' floor, and the plot draws one bar per point: a two-point
    /// path per point beside the lines.
    #[test]
    fn points_carry_their_error_bars() {
        let report = Report {
            lights: 4,
            light_radius: 0.0,
            width: 8,
            height: 8,
            shadow_ray_ns: 0.0,
            frames: 1,
            plot: String::new(),
            rows: vec![
                row("is", 0.01, 2.0, 0.5),
                row("is", 0.02, 1.0, 1.0),
                row("ris", 0.01, 0.5, 0.0),
            ],
            slopes: vec![
                Fit {
                    method: "is",
                    slope: -1.0,
                },
                Fit {
                    method: "ris",
                    slope: -1.0,
                },
            ],
        };
        let bars_is = bars(&report, "is", 0.01);
        assert_eq!(bars_is.len(), 2);
        assert!((bars_is[0].1 - 1.02).abs() < 1e-12 && (bars_is[0].2 - 2.98).abs() < 1e-12);
        assert_eq!(bars_is[1].1, 0.01, "kept above the floor");
        assert_eq!(bars(&report, "ris", 0.01), [(0.01, 0.5, 0.5)]);
        let with = plot(&report, "is").unwrap();
        let without = plot(
            &Report {
                rows: report
                    .rows
                    .iter()
                    .map(|r| row(r.method, r.seconds, r.mse, 0.0))
                    .collect(),
                ..report
            },
            "is",
        )
        .unwrap();
        // Zero-length bars still draw; a bar's path spans its interval.
        assert_eq!(
            with.matches("<polyline").count(),
            without.matches("<polyline").count()
        );
        assert_ne!(with, without);
    }

    /// Ranges widen to whole decades, at least one wide.
    #[test]
    fn decades_bracket_the_range() {
        let close = |(a, b): (f64, f64), (c, d): (f64, f64)| {
            (a / c - 1.0).abs() < 1e-12 && (b / d - 1.0).abs() < 1e-12
        };
        assert!(close(decades(0.002, 0.3), (1e-3, 1.0)));
        assert!(close(decades(0.01, 0.01), (1e-2, 1e-1)));
        assert!(close(decades(3.0, 4.0), (1.0, 10.0)));
        assert!(close(decades(0.0, 1.0), (0.1, 10.0)));
    }
}
