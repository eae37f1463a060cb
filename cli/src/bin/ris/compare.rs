//! `ris compare`: every resampler and the end-to-end estimator against
//! their baselines, timed in one process, pinned to one core where it can
//! be, with each ratio's spread over independent blocks of repeats.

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
    /// most 100: a repeat times each of some 260 cases for 2 ms or one
    /// call, about a second in all).
    #[arg(long, default_value = "9", value_parser = super::args::at_most::<100>, allow_negative_numbers = true)]
    repeats: usize,
    /// Independent blocks the repeats are split into, for each ratio's
    /// spread: the lowest and highest ratio of the blocks' medians (default
    /// 3, or the repeats if fewer; at most the repeats).
    #[arg(long, value_parser = super::args::at_most::<100>, allow_negative_numbers = true)]
    blocks: Option<usize>,
    /// Run on this core (an index into the cores the process may use);
    /// by default the last of them.
    #[arg(long, conflicts_with = "no_pin")]
    core: Option<usize>,
    /// Do not pin the process to one core.
    #[arg(long)]
    no_pin: bool,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    json: bool,
}

/// One table row. Each ratio comes with its spread: the lowest and the
/// highest of the same ratio computed from each block's medians.
#[derive(Debug, Serialize)]
struct Row {
    method: String,
    candidates: usize,
    draws: usize,
    /// `f64`, or `f32` for the rows on `f32` weights.
    precision: &'static str,
    ns_per_candidate: f64,
    ratio_to_baseline: f64,
    ratio_to_baseline_spread: [f64; 2],
    /// For rows on `f64` weights in memory: the fastest CDF way to take
    /// the same K draws at the same M in this run, and this row's time over
    /// its.
    best_cdf: Option<String>,
    ratio_to_best_cdf: Option<f64>,
    ratio_to_best_cdf_spread: Option<[f64; 2]>,
    /// For one-draw rows on `f64` weights in memory: this row's time over
    /// the naive coin's (`chao-coin`) at the same M.
    ratio_to_coin: Option<f64>,
    ratio_to_coin_spread: Option<[f64; 2]>,
    /// For end-to-end rows: this row's time over `ris-cdf`'s (RIS with
    /// `Resampler::CdfScan`) at the same M and K in this run.
    ratio_to_ris_cdf: Option<f64>,
    ratio_to_ris_cdf_spread: Option<[f64; 2]>,
}

#[derive(Debug, Serialize)]
struct Report {
    repeats: usize,
    blocks: usize,
    /// The core the run was pinned to, `None` when it was not pinned.
    core: Option<usize>,
    rows: Vec<Row>,
}

/// What a case measures, and so what it is compared with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Group {
    /// A resampler over `f64` weights in memory; `cdf_way` when it is one
    /// of the CDF ways ([`kernels::CDF_WAYS`]).
    Memory { cdf_way: bool },
    /// A one-draw resampler over `f32` weights, against pbrt's rule in
    /// `f32`.
    MemoryF32,
    /// RIS on the book's problem, end to end.
    EndToEnd,
}

/// One measured configuration: a name, M, K, and a closure that runs it
/// `n` times.
struct Case<'a> {
    method: String,
    candidates: usize,
    draws: usize,
    /// Index of the case whose time is this one's baseline.
    baseline: usize,
    group: Group,
    run: Box<dyn FnMut(usize) + 'a>,
    iterations: usize,
    times: Vec<f64>,
}

/// Seconds per repeat, about: long enough to be read by the clock, short
/// enough that the whole comparison takes seconds.
const REPEAT_SECONDS: f64 = 2e-3;

/// Runs the comparison and prints it.
pub fn run(args: &Args) -> Result<(), CliError> {
    let blocks = blocks(args)?;
    let core = if args.no_pin { None } else { pin(args.core)? };
    let weights: Vec<Vec<f64>> = kernels::SIZES
        .iter()
        .map(|&m| kernels::weights(m))
        .collect();
    let weights_f32: Vec<Vec<f32>> = kernels::SIZES
        .iter()
        .map(|&m| kernels::weights_f32(m))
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
                group: Group::Memory {
                    cdf_way: kernels::CDF_WAYS.contains(&name),
                },
                run: Box::new(move |n| {
                    for _ in 0..n {
                        black_box(kernel(black_box(w), &mut rng));
                    }
                }),
                iterations: 1,
                times: Vec::new(),
            });
        }
        let baseline = cases.len();
        for (name, kernel) in kernels::RESAMPLERS_F32 {
            let w = &weights_f32[s];
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
            cases.push(Case {
                method: name.to_string(),
                candidates: m,
                draws: 1,
                baseline,
                group: Group::MemoryF32,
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
            group: Group::EndToEnd,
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
                group: Group::EndToEnd,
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
    let size = args.repeats / blocks;
    // Block b holds repeats [b·size, (b+1)·size), the last one the rest.
    let spans: Vec<(usize, usize)> = (0..blocks)
        .map(|b| {
            let end = if b + 1 == blocks {
                args.repeats
            } else {
                (b + 1) * size
            };
            (b * size, end)
        })
        .collect();
    let medians: Vec<f64> = cases.iter().map(|c| median(&c.times)).collect();
    // A ratio of case a to case b over all repeats, and its spread over
    // the blocks: each block's median over the other's, same repeats.
    let ratio = |a: usize, b: usize| {
        let by_block = spans.iter().map(|&(from, to)| {
            median(&cases[a].times[from..to]) / median(&cases[b].times[from..to])
        });
        let spread = by_block.fold([f64::INFINITY, f64::NEG_INFINITY], |[lo, hi], r| {
            [lo.min(r), hi.max(r)]
        });
        (medians[a] / medians[b], spread)
    };
    let find = |method: &str, case: &Case| {
        cases.iter().position(|c| {
            c.method == method
                && c.group != Group::MemoryF32
                && (c.candidates, c.draws) == (case.candidates, case.draws)
        })
    };
    // The fastest CDF way at each (M, K), from the same run.
    let best_cdf = |case: &Case| {
        if !matches!(case.group, Group::Memory { .. }) {
            return None;
        }
        (0..cases.len())
            .filter(|&i| {
                cases[i].group == Group::Memory { cdf_way: true }
                    && (cases[i].candidates, cases[i].draws) == (case.candidates, case.draws)
            })
            .min_by(|&a, &b| medians[a].total_cmp(&medians[b]))
    };
    let rows: Vec<Row> = cases
        .iter()
        .enumerate()
        .map(|(i, case)| {
            let best = best_cdf(case);
            let coin = match case.group {
                Group::Memory { .. } if case.draws == 1 => find("chao-coin", case),
                _ => None,
            };
            let by_cdf = match case.group {
                Group::EndToEnd => find("ris-cdf", case),
                _ => None,
            };
            let (to_baseline, baseline_spread) = ratio(i, case.baseline);
            let versus = |reference: Option<usize>| reference.map(|r| ratio(i, r));
            let (to_best, best_spread) = versus(best).unzip();
            let (to_coin, coin_spread) = versus(coin).unzip();
            let (to_ris_cdf, ris_cdf_spread) = versus(by_cdf).unzip();
            Row {
                method: case.method.clone(),
                candidates: case.candidates,
                draws: case.draws,
                precision: if case.group == Group::MemoryF32 {
                    "f32"
                } else {
                    "f64"
                },
                ns_per_candidate: medians[i],
                ratio_to_baseline: to_baseline,
                ratio_to_baseline_spread: baseline_spread,
                best_cdf: best.map(|b| cases[b].method.clone()),
                ratio_to_best_cdf: to_best,
                ratio_to_best_cdf_spread: best_spread,
                ratio_to_coin: to_coin,
                ratio_to_coin_spread: coin_spread,
                ratio_to_ris_cdf: to_ris_cdf,
                ratio_to_ris_cdf_spread: ris_cdf_spread,
            }
        })
        .collect();
    let report = Report {
        repeats: args.repeats,
        blocks,
        core,
        rows,
    };
    if args.json {
        output::print_json(&report)
    } else {
        Channel::Stdout.print(|out| print_table(&report, out))
    }
}

/// The number of blocks the repeats are split into.
fn blocks(args: &Args) -> Result<usize, CliError> {
    match args.blocks {
        None => Ok(args.repeats.min(3)),
        Some(b) if b <= args.repeats => Ok(b),
        Some(b) => Err(CliError::usage(format!(
            "--blocks {b}: at most --repeats ({}), so that every block has a repeat",
            args.repeats
        ))),
    }
}

/// Pins the process to core `index` of those it may use (the last by
/// default), so that the scheduler does not move it between cores with
/// different caches and loads. `None` when the platform cannot say which
/// cores there are; an error for an index beyond them.
fn pin(index: Option<usize>) -> Result<Option<usize>, CliError> {
    let Some(cores) = core_affinity::get_core_ids().filter(|c| !c.is_empty()) else {
        eprintln!("ris compare: the cores cannot be listed here; not pinned");
        return Ok(None);
    };
    let chosen = index.unwrap_or(cores.len() - 1);
    let Some(&core) = cores.get(chosen) else {
        return Err(CliError::usage(format!(
            "--core {chosen}: this process may use {} cores (0 to {})",
            cores.len(),
            cores.len() - 1
        )));
    };
    if core_affinity::set_for_current(core) {
        Ok(Some(core.id))
    } else {
        eprintln!(
            "ris compare: pinning to core {} failed; not pinned",
            core.id
        );
        Ok(None)
    }
}

/// The median of some times (the upper one of an even count).
fn median(times: &[f64]) -> f64 {
    let mut sorted = times.to_vec();
    sorted.sort_by(f64::total_cmp);
    sorted[sorted.len() / 2]
}

/// A ratio with its spread over the blocks, as `1.23 (1.20-1.27)`.
fn shown(ratio: Option<f64>, spread: Option<[f64; 2]>) -> String {
    match (ratio, spread) {
        (Some(r), Some([lo, hi])) => format!("{r:.2} ({lo:.2}-{hi:.2})"),
        _ => String::new(),
    }
}

fn print_table(report: &Report, out: &mut impl Write) -> io::Result<()> {
    let pinned = match report.core {
        Some(core) => format!("pinned to core {core}"),
        None => "not pinned".into(),
    };
    writeln!(
        out,
        "median of {} interleaved repeats, ns per candidate, {pinned}; every table built from the weights on each call",
        report.repeats
    )?;
    writeln!(
        out,
        "(lo-hi): the same ratio from each of {} blocks of repeats; ratio: to the baseline (bare-sum, pbrt-coin-f32, or book-bare-loop) at the same M",
        report.blocks
    )?;
    writeln!(
        out,
        "vs coin: to chao-coin at the same M; vs CDF: to the best CDF way at the same M and K (*), end to end to ris-cdf"
    )?;
    let mut last = (0, 0, "");
    for row in &report.rows {
        let section = match (row.precision, row.best_cdf.is_some()) {
            ("f32", _) => "f32 weights in memory, one draw",
            (_, true) => "resampling weights in memory",
            _ => "end to end, book problem",
        };
        if (row.candidates, section) != (last.0, last.2) {
            writeln!(out)?;
            writeln!(out, "{section}, M = {}", row.candidates)?;
            writeln!(
                out,
                "{:<22} {:>4} {:>10} {:>18} {:>18} {:>18}",
                "method", "K", "ns/cand", "ratio", "vs coin", "vs CDF"
            )?;
        } else if row.draws != last.1 && row.best_cdf.is_some() {
            writeln!(out)?;
        }
        last = (row.candidates, row.draws, section);
        let versus = match (&row.best_cdf, row.ratio_to_best_cdf) {
            (Some(best), r @ Some(_)) => {
                let mark = if *best == row.method { "*" } else { " " };
                format!("{}{mark}", shown(r, row.ratio_to_best_cdf_spread))
            }
            _ if row.method != "book-bare-loop" => {
                format!(
                    "{} ",
                    shown(row.ratio_to_ris_cdf, row.ratio_to_ris_cdf_spread)
                )
            }
            _ => String::new(),
        };
        writeln!(
            out,
            "{:<22} {:>4} {:>10.3} {:>18} {:>18} {:>19}",
            row.method,
            row.draws,
            row.ns_per_candidate,
            shown(
                Some(row.ratio_to_baseline),
                Some(row.ratio_to_baseline_spread)
            ),
            shown(row.ratio_to_coin, row.ratio_to_coin_spread),
            versus
        )?;
    }
    Ok(())
}
