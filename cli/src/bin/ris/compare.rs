//! `ris compare`: every resampler and the end-to-end estimator against
//! their baselines, timed in one process.

use std::hint::black_box;
use std::io::{self, Write};
use std::time::Instant;

use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use ris::{Resampler, Workspace};
use ris_kernels as kernels;
use serde::Serialize;

use crate::error::CliError;
use crate::output::{self, Channel};

/// Flags of `ris compare`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Interleaved repeats per measurement; the median is reported (at
    /// most 100: a repeat times each of some 240 cases for 2 ms or one
    /// call, about a second in all).
    #[arg(long, default_value = "7", value_parser = super::args::at_most::<100>, allow_negative_numbers = true)]
    repeats: usize,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    json: bool,
}

#[derive(Debug, Serialize)]
struct Row {
    method: String,
    candidates: usize,
    draws: usize,
    ns_per_candidate: f64,
    ratio_to_baseline: f64,
    /// For rows on weights in memory: the fastest CDF way to take the same
    /// K draws at the same M in this run, and this row's time over its.
    best_cdf: Option<String>,
    ratio_to_best_cdf: Option<f64>,
    /// For end-to-end rows: this row's time over `ris-cdf`'s (RIS with
    /// `Resampler::CdfScan`) at the same M and K in this run.
    ratio_to_ris_cdf: Option<f64>,
}

#[derive(Debug, Serialize)]
struct Report {
    rows: Vec<Row>,
}

/// One measured configuration: a name, M, K, and a closure that runs it
/// `n` times.
struct Case<'a> {
    method: String,
    candidates: usize,
    draws: usize,
    /// Index of the case whose time is this one's baseline.
    baseline: usize,
    /// Whether this case is one of the CDF ways ([`kernels::CDF_WAYS`]) on
    /// weights in memory; `None` for end-to-end cases, which have no best
    /// CDF way.
    cdf_way: Option<bool>,
    run: Box<dyn FnMut(usize) + 'a>,
    iterations: usize,
    times: Vec<f64>,
}

/// Seconds per repeat, about: long enough to be read by the clock, short
/// enough that the whole comparison takes seconds.
const REPEAT_SECONDS: f64 = 2e-3;

/// Runs the comparison and prints it.
pub fn run(args: &Args) -> Result<(), CliError> {
    let weights: Vec<Vec<f64>> = kernels::SIZES
        .iter()
        .map(|&m| kernels::weights(m))
        .collect();
    let mut cases: Vec<Case> = Vec::new();
    for (s, &m) in kernels::SIZES.iter().enumerate() {
        let baseline = cases.len();
        for (name, draws, kernel) in kernels::RESAMPLERS {
            let w = &weights[s];
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
            cases.push(Case {
                method: name.to_string(),
                candidates: m,
                draws,
                baseline,
                cdf_way: Some(kernels::CDF_WAYS.contains(&name)),
                run: Box::new(move |n| {
                    for _ in 0..n {
                        black_box(kernel(black_box(w), &mut rng));
                    }
                }),
                iterations: 1,
                times: Vec::new(),
            });
        }
    }
    for (m, k) in kernels::END_TO_END {
        let baseline = cases.len();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(2);
        cases.push(Case {
            method: "book-bare-loop".into(),
            candidates: m,
            draws: k,
            baseline,
            cdf_way: None,
            run: Box::new(move |n| {
                for _ in 0..n {
                    black_box(kernels::book_bare_loop(m, &mut rng));
                }
            }),
            iterations: 1,
            times: Vec::new(),
        });
        for (name, resampler) in [
            ("ris-cdf", Resampler::CdfScan),
            ("ris-reservoir", Resampler::Reservoir),
        ] {
            let ris = kernels::book_estimator(m, k, resampler);
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
            let mut workspace = Workspace::new();
            cases.push(Case {
                method: name.into(),
                candidates: m,
                draws: k,
                baseline,
                cdf_way: None,
                run: Box::new(move |n| {
                    for _ in 0..n {
                        black_box(kernels::book_ris(&ris, &mut workspace, &mut rng));
                    }
                }),
                iterations: 1,
                times: Vec::new(),
            });
        }
    }
    // Calibrate: warm each case up, then size its batch to a repeat.
    for case in &mut cases {
        (case.run)(1);
        let start = Instant::now();
        (case.run)(1);
        let once = start.elapsed().as_secs_f64().max(1e-9);
        case.iterations = ((REPEAT_SECONDS / once) as usize).clamp(1, 1_000_000);
    }
    // Interleave: every case once per round, so drifts in the machine's
    // speed touch all cases alike.
    for _ in 0..args.repeats {
        for case in &mut cases {
            let start = Instant::now();
            (case.run)(case.iterations);
            let seconds = start.elapsed().as_secs_f64();
            case.times
                .push(seconds * 1e9 / (case.iterations * case.candidates) as f64);
        }
    }
    let medians: Vec<f64> = cases
        .iter_mut()
        .map(|case| {
            case.times.sort_by(f64::total_cmp);
            case.times[case.times.len() / 2]
        })
        .collect();
    // The fastest CDF way at each (M, K), from the same run.
    let best_cdf = |case: &Case| {
        case.cdf_way?;
        cases
            .iter()
            .zip(&medians)
            .filter(|(c, _)| {
                c.cdf_way == Some(true) && (c.candidates, c.draws) == (case.candidates, case.draws)
            })
            .min_by(|a, b| a.1.total_cmp(b.1))
            .map(|(c, &ns)| (c.method.clone(), ns))
    };
    // RIS by CDF at each (M, K) of the end-to-end rows.
    let ris_cdf = |case: &Case| {
        if case.cdf_way.is_some() {
            return None;
        }
        cases
            .iter()
            .zip(&medians)
            .find(|(c, _)| {
                c.method == "ris-cdf" && (c.candidates, c.draws) == (case.candidates, case.draws)
            })
            .map(|(_, &ns)| ns)
    };
    let rows: Vec<Row> = cases
        .iter()
        .zip(&medians)
        .map(|(case, &ns)| {
            let best = best_cdf(case);
            let by_cdf = ris_cdf(case);
            Row {
                method: case.method.clone(),
                candidates: case.candidates,
                draws: case.draws,
                ns_per_candidate: ns,
                ratio_to_baseline: ns / medians[case.baseline],
                ratio_to_best_cdf: best.as_ref().map(|(_, b)| ns / b),
                best_cdf: best.map(|(name, _)| name),
                ratio_to_ris_cdf: by_cdf.map(|cdf| ns / cdf),
            }
        })
        .collect();
    let report = Report { rows };
    if args.json {
        output::print_json(&report)
    } else {
        Channel::Stdout.print(|out| print_table(&report, args.repeats, out))
    }
}

fn print_table(report: &Report, repeats: usize, out: &mut impl Write) -> io::Result<()> {
    writeln!(
        out,
        "median of {repeats} interleaved repeats, ns per candidate; every table built from the weights on each call"
    )?;
    writeln!(
        out,
        "ratio: to the baseline (bare-sum, or book-bare-loop) at the same M; vs CDF: to the best CDF way at the same M and K (*), end to end to ris-cdf"
    )?;
    let mut last = (0, 0, "");
    for row in &report.rows {
        let section = if row.best_cdf.is_none() {
            "end to end, book problem"
        } else {
            "resampling weights in memory"
        };
        if (row.candidates, section) != (last.0, last.2) {
            writeln!(out)?;
            writeln!(out, "{section}, M = {}", row.candidates)?;
            writeln!(
                out,
                "{:<22} {:>4} {:>12} {:>9} {:>9}",
                "method", "K", "ns/cand", "ratio", "vs CDF"
            )?;
        } else if row.draws != last.1 && row.best_cdf.is_some() {
            writeln!(out)?;
        }
        last = (row.candidates, row.draws, section);
        let versus = match (&row.best_cdf, row.ratio_to_best_cdf) {
            (Some(best), Some(r)) if *best == row.method => format!("{r:.2}*"),
            (Some(_), Some(r)) => format!("{r:.2} "),
            _ => match row.ratio_to_ris_cdf {
                Some(r) if row.method != "book-bare-loop" => format!("{r:.2} "),
                _ => String::new(),
            },
        };
        writeln!(
            out,
            "{:<22} {:>4} {:>12.3} {:>9.2} {:>9}",
            row.method, row.draws, row.ns_per_candidate, row.ratio_to_baseline, versus
        )?;
    }
    Ok(())
}
