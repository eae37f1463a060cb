//! `ris compare`: every resampler and the end-to-end estimator against
//! their limits, timed in one process.

use std::hint::black_box;
use std::time::Instant;

use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use ris::{Resampler, Workspace};
use serde::Serialize;

#[path = "../../../benches/kernels/mod.rs"]
mod kernels;

/// Flags of `ris compare`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Interleaved repeats per measurement; the median is reported.
    #[arg(long, default_value = "7", value_parser = super::args::positive, allow_negative_numbers = true)]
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
    ratio_to_limit: f64,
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
    /// Index of the case whose time is this one's limit.
    limit: usize,
    run: Box<dyn FnMut(usize) + 'a>,
    iterations: usize,
    times: Vec<f64>,
}

/// Seconds per repeat, about: long enough to be read by the clock, short
/// enough that the whole comparison takes seconds.
const REPEAT_SECONDS: f64 = 2e-3;

/// Runs the comparison and prints it.
pub fn run(args: &Args) -> Result<(), String> {
    let weights: Vec<Vec<f64>> = kernels::SIZES
        .iter()
        .map(|&m| kernels::weights(m))
        .collect();
    let mut cases: Vec<Case> = Vec::new();
    for (s, &m) in kernels::SIZES.iter().enumerate() {
        let limit = cases.len();
        for (name, draws, kernel) in kernels::RESAMPLERS {
            let w = &weights[s];
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
            cases.push(Case {
                method: name.to_string(),
                candidates: m,
                draws,
                limit,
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
        let limit = cases.len();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(2);
        cases.push(Case {
            method: "book-bare-loop".into(),
            candidates: m,
            draws: k,
            limit,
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
                limit,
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
    let rows: Vec<Row> = cases
        .iter()
        .zip(&medians)
        .map(|(case, &ns)| Row {
            method: case.method.clone(),
            candidates: case.candidates,
            draws: case.draws,
            ns_per_candidate: ns,
            ratio_to_limit: ns / medians[case.limit],
        })
        .collect();
    let report = Report { rows };
    if args.json {
        super::output::print_json(&report)?;
    } else {
        print_table(&report, args.repeats);
    }
    Ok(())
}

fn print_table(report: &Report, repeats: usize) {
    println!(
        "median of {repeats} interleaved repeats; ratio to the limit (bare-sum, or book-bare-loop) at the same M"
    );
    let mut last = (0, "");
    for row in &report.rows {
        let section = if row.method.starts_with("book") || row.method.starts_with("ris-") {
            "end to end, book problem"
        } else {
            "resampling weights in memory"
        };
        if (row.candidates, section) != last {
            println!();
            println!("{section}, M = {}", row.candidates);
            println!(
                "{:<22} {:>4} {:>12} {:>9}",
                "method", "K", "ns/cand", "ratio"
            );
            last = (row.candidates, section);
        }
        println!(
            "{:<22} {:>4} {:>12.3} {:>9.2}",
            row.method, row.draws, row.ns_per_candidate, row.ratio_to_limit
        );
    }
}
