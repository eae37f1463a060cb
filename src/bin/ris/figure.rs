//! `ris figure`: the law of the resampled Y moving from p to g as M grows.

use std::path::PathBuf;

use plotters::prelude::*;
use rayon::prelude::*;
use ris::problems::cos_sin4::CosSin4;
use ris::{Candidate, Problem};
use serde::Serialize;

/// The candidate counts the figure shows.
const CANDIDATES: [usize; 5] = [1, 2, 8, 32, 256];
/// Histogram bins over [0, 2].
const BINS: usize = 50;
/// Trials per random stream, so results do not depend on the thread count.
const CHUNK: usize = 4096;

/// Flags of `ris figure`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Where to write the SVG figure.
    #[arg(long, default_value = "figure.svg")]
    out: PathBuf,
    /// Candidate sets per M.
    #[arg(long, default_value = "400000", value_parser = super::args::positive, allow_negative_numbers = true)]
    trials: usize,
    /// The seed of the random streams.
    #[arg(long, default_value = "1", value_parser = super::args::seed, allow_negative_numbers = true)]
    seed: u64,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    json: bool,
}

#[derive(Debug, Serialize)]
struct Row {
    candidates: usize,
    tv_to_target: f64,
    #[serde(skip)]
    density: Vec<f64>,
}

#[derive(Debug, Serialize)]
struct Report {
    problem: &'static str,
    rows: Vec<Row>,
    tv_source_to_target: f64,
}

/// The law of the resampled Y with M candidates, binned: the average over
/// `trials` candidate sets of each set's selection law `w_j / Σw`.
///
/// Given its candidates, a reservoir selects `x_j` with probability
/// `w_j / Σw`, so adding those probabilities to the bins of the `x_j`
/// (Rao–Blackwellisation) has the expectation of a histogram of selected Y,
/// with about 1/M of its variance: the distances to g are then not lost in
/// sampling noise at large M.
fn selection_law(m: usize, trials: usize, seed: u64) -> Vec<f64> {
    let problem = CosSin4;
    let chunks = trials.div_ceil(CHUNK);
    let parts: Vec<Vec<f64>> = ris::batch::streams(seed, chunks)
        .into_par_iter()
        .enumerate()
        .map(|(c, mut rng)| {
            let mut mass = vec![0.0; BINS];
            let mut candidates = Vec::with_capacity(m);
            for _ in 0..CHUNK.min(trials - c * CHUNK) {
                candidates.clear();
                let mut sum = 0.0;
                for _ in 0..m {
                    let Candidate { sample, pdf } = problem.draw(&mut rng);
                    let w = problem.target(&sample) / pdf;
                    sum += w;
                    let bin = ((sample / CosSin4::END * BINS as f64) as usize).min(BINS - 1);
                    candidates.push((bin, w));
                }
                for &(bin, w) in &candidates {
                    mass[bin] += w / sum;
                }
            }
            mass
        })
        .collect();
    let mut total = parts.into_iter().fold(vec![0.0; BINS], |mut total, part| {
        total.iter_mut().zip(part).for_each(|(t, p)| *t += p);
        total
    });
    total.iter_mut().for_each(|t| *t /= trials as f64);
    total
}

/// The target law's mass in each bin.
fn target_masses() -> Vec<f64> {
    let width = CosSin4::END / BINS as f64;
    (0..BINS)
        .map(|b| CosSin4::target_mass(b as f64 * width, (b + 1) as f64 * width))
        .collect()
}

/// `½ ∫ |p − g/∫g|`, by the midpoint rule on 10⁶ intervals.
fn tv_source_to_target() -> f64 {
    let n = 1_000_000;
    let h = CosSin4::END / n as f64;
    0.5 * (0..n)
        .map(|i| {
            let theta = (i as f64 + 0.5) * h;
            (CosSin4::source_density(theta) - CosSin4::target_density(theta)).abs() * h
        })
        .sum::<f64>()
}

/// Runs the experiment, writes the figure and prints the distances.
pub fn run(args: &Args) -> Result<(), String> {
    let masses = target_masses();
    let width = CosSin4::END / BINS as f64;
    let rows: Vec<Row> = CANDIDATES
        .iter()
        .map(|&m| {
            let law = selection_law(m, args.trials, args.seed.wrapping_add(m as u64));
            let tv = 0.5
                * law
                    .iter()
                    .zip(&masses)
                    .map(|(&l, &q)| (l - q).abs())
                    .sum::<f64>();
            Row {
                candidates: m,
                tv_to_target: tv,
                density: law.iter().map(|&l| l / width).collect(),
            }
        })
        .collect();
    let report = Report {
        problem: "cos_sin4",
        rows,
        tv_source_to_target: tv_source_to_target(),
    };
    let svg = plot(&report)?;
    super::output::write_whole(&args.out, svg.as_bytes())?;
    if args.json {
        super::output::print_json(&report)?;
    } else {
        println!(
            "law of Y for g = cos θ + sin⁴ θ, uniform p on [0, 2]; {} candidate sets per M, {BINS} bins",
            args.trials
        );
        println!("{:>5} {:>14}", "M", "TV(Y, g/∫g)");
        for row in &report.rows {
            println!("{:>5} {:>14.4}", row.candidates, row.tv_to_target);
        }
        println!(
            "TV(p, g/∫g) = {:.4}; figure written to {}",
            report.tv_source_to_target,
            args.out.display()
        );
    }
    Ok(())
}

/// The SVG: each M's histogram density, the target density and the source.
fn plot(report: &Report) -> Result<String, String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (800, 500)).into_drawing_area();
        let error = |e: &dyn std::fmt::Display| format!("drawing the figure: {e}");
        root.fill(&WHITE).map_err(|e| error(&e))?;
        let top = report
            .rows
            .iter()
            .flat_map(|r| r.density.iter().copied())
            .fold(0.0f64, f64::max)
            * 1.15;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                "Law of Y as M grows: g = cos θ + sin⁴ θ, uniform p",
                ("sans-serif", 20),
            )
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(0.0..CosSin4::END, 0.0..top)
            .map_err(|e| error(&e))?;
        chart
            .configure_mesh()
            .x_desc("θ")
            .y_desc("density")
            .draw()
            .map_err(|e| error(&e))?;
        let width = CosSin4::END / BINS as f64;
        let palette = [BLUE, CYAN, GREEN, MAGENTA, RED];
        for (row, colour) in report.rows.iter().zip(palette) {
            let points = row
                .density
                .iter()
                .enumerate()
                .map(|(b, &d)| ((b as f64 + 0.5) * width, d));
            chart
                .draw_series(LineSeries::new(points, colour.stroke_width(2)))
                .map_err(|e| error(&e))?
                .label(format!("Y, M = {}", row.candidates))
                .legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(2))
                });
        }
        let smooth = (0..=400).map(|i| {
            let theta = i as f64 * CosSin4::END / 400.0;
            (theta, CosSin4::target_density(theta))
        });
        chart
            .draw_series(LineSeries::new(smooth, BLACK.stroke_width(3)))
            .map_err(|e| error(&e))?
            .label("g / ∫g")
            .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLACK.stroke_width(3)));
        let source = [(0.0, 0.5), (CosSin4::END, 0.5)];
        chart
            .draw_series(LineSeries::new(source, BLACK.mix(0.5).stroke_width(1)))
            .map_err(|e| error(&e))?
            .label("p")
            .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLACK.mix(0.5)));
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerLeft)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| error(&e))?;
        root.present().map_err(|e| error(&e))?;
    }
    Ok(svg)
}
