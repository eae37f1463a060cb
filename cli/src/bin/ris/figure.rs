//! `ris figure`: the law of the resampled Y moving from p to g as M grows.
//!
//! For each M, every candidate set is resampled twice, by the library's
//! [`Reservoir`] (one `push` per candidate) and by the CDF scan
//! ([`ris::cdf::scan`]), and the selected Y are histogrammed. Beside them
//! the Rao–Blackwellised law, each set's selection law `w_j / Σw` added to
//! the bins of its candidates, is the reference: it is the expectation of
//! either histogram given the candidate sets, so a correct resampler's
//! histogram differs from it by selection noise alone, which `tests/figure.rs`
//! tests by chi-square. The figure draws the Rao–Blackwellised law as lines
//! (it has about 1/M of a histogram's variance, so the distances to g are
//! not lost in noise at large M) and the reservoir's histogram as dots.

use std::io::{self, Write};
use std::path::PathBuf;

use indicatif::ProgressBar;
use plotters::prelude::*;
use rand::Rng;
use ris::problems::cos_sin4::CosSin4;
use ris::{Candidate, Problem, Reservoir};
use serde::Serialize;

use crate::error::CliError;
use crate::output::{self, Channel, Target};
use crate::progress;

/// The candidate counts the figure shows.
const CANDIDATES: [usize; 5] = [1, 2, 8, 32, 256];
/// The most candidate sets per M: with the Σ M = 299 candidates of
/// [`CANDIDATES`] each, pushed and scanned, 6·10⁹ work units, within
/// [`crate::args::MAX_WORK`]; the chunks' histograms take 10 kB per 4096
/// sets.
const MAX_TRIALS: u64 = 10_000_000;
/// Histogram bins over [0, 2].
const BINS: usize = 50;
/// Trials per random stream, so results do not depend on the thread count.
const CHUNK: usize = 4096;
/// 2⁻⁵³: the spacing of the CDF scan's 53-bit uniforms.
const UNIT: f64 = 1.0 / (1u64 << 53) as f64;

/// Flags of `ris figure`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Where to write the SVG figure (a name ending in `.svg`, or in no
    /// extension); `-` for standard output (the table then goes to
    /// standard error).
    #[arg(long, default_value = "figure.svg")]
    out: PathBuf,
    /// Candidate sets per M (at most 10000000: 3·10⁹ candidates in all).
    #[arg(long, default_value = "400000", value_parser = super::args::at_most::<MAX_TRIALS>, allow_negative_numbers = true)]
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
    /// TV of the Rao–Blackwellised law of Y to the binned g/∫g.
    tv_to_target: f64,
    /// TV of the reservoir's histogram of Y (as frequencies) to the
    /// Rao–Blackwellised law.
    tv_reservoir_to_reference: f64,
    /// The same for the CDF scan's histogram.
    tv_cdf_to_reference: f64,
    /// Per bin, `Σ_sets Σ_{x_j in bin} w_j / Σw`: the expected count of
    /// either histogram given the candidate sets (it sums to the sets).
    reference: Vec<f64>,
    /// Per bin, the Y selected by [`Reservoir`].
    reservoir: Vec<u64>,
    /// Per bin, the Y selected by [`ris::cdf::scan`].
    cdf: Vec<u64>,
    #[serde(skip)]
    density: Vec<f64>,
    #[serde(skip)]
    reservoir_density: Vec<f64>,
}

#[derive(Debug, Serialize)]
struct Report {
    problem: &'static str,
    /// Candidate sets per M.
    sets: usize,
    rows: Vec<Row>,
    tv_source_to_target: f64,
}

/// One M's binned laws of Y over its candidate sets.
struct Laws {
    reference: Vec<f64>,
    reservoir: Vec<u64>,
    cdf: Vec<u64>,
}

impl Laws {
    fn new() -> Laws {
        Laws {
            reference: vec![0.0; BINS],
            reservoir: vec![0; BINS],
            cdf: vec![0; BINS],
        }
    }

    /// Adds `other`'s counts and masses to these, bin by bin.
    fn add(mut self, other: Laws) -> Laws {
        self.reference
            .iter_mut()
            .zip(other.reference)
            .for_each(|(t, p)| *t += p);
        self.reservoir
            .iter_mut()
            .zip(other.reservoir)
            .for_each(|(t, p)| *t += p);
        self.cdf
            .iter_mut()
            .zip(other.cdf)
            .for_each(|(t, p)| *t += p);
        self
    }
}

/// The law of the resampled Y with M candidates over `trials` candidate
/// sets, binned three ways: the Y that [`Reservoir`] selects from each set,
/// the Y that the CDF scan selects, and the Rao–Blackwellised reference,
/// each set's selection law `w_j / Σw` added to the bins of its `x_j`.
///
/// Each set draws its M candidates, then pushes them through a reservoir,
/// then draws the scan's uniform, all from the set's chunk's stream: the
/// two selections use different random numbers, and the chunks are merged
/// in order, so the result is independent of the thread count. `bar`
/// moves on by one per chunk.
fn selection_laws(m: usize, trials: usize, seed: u64, bar: &ProgressBar) -> Laws {
    let problem = CosSin4;
    let chunks = trials.div_ceil(CHUNK);
    let parts: Vec<Laws> = ris::batch::per_stream(seed, chunks, |c, mut rng| {
        let mut laws = Laws::new();
        let mut bins = Vec::with_capacity(m);
        let mut weights = Vec::with_capacity(m);
        for _ in 0..CHUNK.min(trials - c * CHUNK) {
            bins.clear();
            weights.clear();
            for _ in 0..m {
                let Candidate { sample, pdf } = problem.draw(&mut rng);
                weights.push(problem.target(&sample) / pdf);
                bins.push(((sample / CosSin4::END * BINS as f64) as usize).min(BINS - 1));
            }
            let sum: f64 = weights.iter().sum();
            for (&bin, &w) in bins.iter().zip(&weights) {
                laws.reference[bin] += w / sum;
            }
            let mut reservoir = Reservoir::new();
            for (&bin, &w) in bins.iter().zip(&weights) {
                reservoir.push(bin, w, &mut rng);
            }
            if let Some(&bin) = reservoir.sample() {
                laws.reservoir[bin] += 1;
            }
            let u = (rng.next_u64() >> 11) as f64 * UNIT;
            if let Some(j) = ris::cdf::scan(&weights, u) {
                laws.cdf[bins[j]] += 1;
            }
        }
        bar.inc(1);
        laws
    });
    parts.into_iter().fold(Laws::new(), Laws::add)
}

/// `½ Σ_b |count_b / n − mass_b|`.
fn tv_of_counts(counts: &[u64], masses: &[f64], n: f64) -> f64 {
    0.5 * counts
        .iter()
        .zip(masses)
        .map(|(&c, &q)| (c as f64 / n - q).abs())
        .sum::<f64>()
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
pub fn run(args: &Args) -> Result<(), CliError> {
    let out = Target::new("--out", &args.out).with_format("svg");
    output::json_alone(args.json, &[&out])?;
    out.check()?;
    let masses = target_masses();
    let width = CosSin4::END / BINS as f64;
    let n = args.trials as f64;
    let chunks = args.trials.div_ceil(CHUNK) as u64;
    let bar = progress::bar(
        args.json,
        chunks * CANDIDATES.len() as u64,
        "{msg:<7} {wide_bar} {pos}/{len} chunks of candidate sets, {elapsed} (~{eta} left)",
    )?;
    let rows: Vec<Row> = CANDIDATES
        .iter()
        .map(|&m| {
            bar.set_message(format!("M = {m}"));
            let laws = selection_laws(m, args.trials, args.seed.wrapping_add(m as u64), &bar);
            let law: Vec<f64> = laws.reference.iter().map(|&r| r / n).collect();
            let tv = 0.5
                * law
                    .iter()
                    .zip(&masses)
                    .map(|(&l, &q)| (l - q).abs())
                    .sum::<f64>();
            Row {
                candidates: m,
                tv_to_target: tv,
                tv_reservoir_to_reference: tv_of_counts(&laws.reservoir, &law, n),
                tv_cdf_to_reference: tv_of_counts(&laws.cdf, &law, n),
                density: law.iter().map(|&l| l / width).collect(),
                reservoir_density: laws
                    .reservoir
                    .iter()
                    .map(|&c| c as f64 / n / width)
                    .collect(),
                reference: laws.reference,
                reservoir: laws.reservoir,
                cdf: laws.cdf,
            }
        })
        .collect();
    bar.finish_and_clear();
    let report = Report {
        problem: "cos_sin4",
        sets: args.trials,
        rows,
        tv_source_to_target: tv_source_to_target(),
    };
    let svg = plot(&report)?;
    out.write(svg.as_bytes())?;
    if args.json {
        output::print_json(&report)
    } else {
        Channel::beside(&[&out]).print(|text| print_table(&report, &out, text))
    }
}

/// The distances, one row per M, and where the figure went.
fn print_table(report: &Report, out: &Target, text: &mut impl Write) -> io::Result<()> {
    writeln!(
        text,
        "law of Y for g = cos θ + sin⁴ θ, uniform p on [0, 2]; {} candidate sets per M, {BINS} bins",
        report.sets
    )?;
    writeln!(
        text,
        "RB: Rao–Blackwellised law Σ w/Σw; reservoir, CDF: histograms of the Y they select"
    )?;
    writeln!(
        text,
        "{:>5} {:>14} {:>18} {:>13}",
        "M", "TV(RB, g/∫g)", "TV(reservoir, RB)", "TV(CDF, RB)"
    )?;
    for row in &report.rows {
        writeln!(
            text,
            "{:>5} {:>14.4} {:>18.4} {:>13.4}",
            row.candidates,
            row.tv_to_target,
            row.tv_reservoir_to_reference,
            row.tv_cdf_to_reference
        )?;
    }
    writeln!(
        text,
        "TV(p, g/∫g) = {:.4}; figure written to {}",
        report.tv_source_to_target,
        out.place()
    )
}

/// The SVG: for each M, the Rao–Blackwellised density of Y as a line and
/// the reservoir's histogram of the selected Y as dots; the target density
/// and the source.
fn plot(report: &Report) -> Result<String, CliError> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (800, 500)).into_drawing_area();
        let error =
            |e: &dyn std::fmt::Display| CliError::failed(format!("drawing the figure: {e}"));
        root.fill(&WHITE).map_err(|e| error(&e))?;
        let top = report
            .rows
            .iter()
            .flat_map(|r| r.density.iter().chain(&r.reservoir_density).copied())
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
                .legend(line_key(colour.stroke_width(2)));
            let dots = row
                .reservoir_density
                .iter()
                .enumerate()
                .map(|(b, &d)| Circle::new(((b as f64 + 0.5) * width, d), 2, colour.filled()));
            chart.draw_series(dots).map_err(|e| error(&e))?;
        }
        // Two legend entries that say what the lines and the dots are.
        chart
            .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())
            .map_err(|e| error(&e))?
            .label("lines: Σ w/Σw over the sets (Rao–Blackwellised)")
            .legend(line_key(BLACK.mix(0.6)));
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
            .map_err(|e| error(&e))?
            .label("dots: histogram of the Y a Reservoir selects")
            .legend(|(x, y)| Circle::new((x + 10, y), 2, BLACK.filled()));
        let smooth = (0..=400).map(|i| {
            let theta = i as f64 * CosSin4::END / 400.0;
            (theta, CosSin4::target_density(theta))
        });
        chart
            .draw_series(LineSeries::new(smooth, BLACK.stroke_width(3)))
            .map_err(|e| error(&e))?
            .label("g / ∫g")
            .legend(line_key(BLACK.stroke_width(3)));
        let source = [(0.0, 0.5), (CosSin4::END, 0.5)];
        chart
            .draw_series(LineSeries::new(source, BLACK.mix(0.5).stroke_width(1)))
            .map_err(|e| error(&e))?
            .label("p")
            .legend(line_key(BLACK.mix(0.5)));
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

/// A legend key for a line: a 20-pixel stroke in the line's style. Shared
/// with the plots of `ris tune` and `ris render --convergence`, so that
/// the SVGs' keys look alike.
pub fn line_key(style: impl Into<ShapeStyle>) -> impl Fn((i32, i32)) -> PathElement<(i32, i32)> {
    let style = style.into();
    move |(x, y)| PathElement::new([(x, y), (x + 20, y)], style)
}
