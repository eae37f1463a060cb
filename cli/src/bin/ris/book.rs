//! `ris book`: the book's chapter-2 table on this machine.

use std::io::{self, Write};

use ris::mis::MisWeights;
use ris::problems::book::{Book, MultiSource, Source};
use ris::stratified::Primaries;
use ris::{
    Estimator, ImportanceSampling, MisRis, ParamError, Resampler, Ris, StratifiedRis, Summary,
};
use serde::Serialize;

use crate::args::{MAX_MEMORY, MAX_WORK, product, threads, within};
use crate::error::CliError;
use crate::output::{self, Channel};
use crate::progress;

/// Flags of `ris book`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// M, the candidates per RIS estimate (at most 16777216).
    #[arg(long, default_value = "100", value_parser = super::args::at_most::<MAX_CANDIDATES>, allow_negative_numbers = true)]
    m: usize,
    /// N, the RIS estimates; the uniform and importance-sampling rows take
    /// 10·N samples, as the book's table does (at most 1000000000; and
    /// the whole run at most 10¹⁰ candidates, samples and draws).
    #[arg(long, default_value = "100000", value_parser = super::args::at_most::<1_000_000_000>, allow_negative_numbers = true)]
    n: usize,
    /// K, the draws per candidate set in the `-k` rows (at most 16777216).
    #[arg(long, default_value = "10", value_parser = super::args::at_most::<MAX_CANDIDATES>, allow_negative_numbers = true)]
    draws: usize,
    /// The seed of every row's random streams.
    #[arg(long, default_value = "1", value_parser = super::args::seed, allow_negative_numbers = true)]
    seed: u64,
    /// Add rows with stratified candidates: candidate j of M from stratum
    /// [j/M, (j+1)/M) of the source's primary uniform.
    #[arg(long)]
    stratified: bool,
    /// Add a row with candidates from several sources, as `name:count,…`
    /// (names: uniform, linear, narrow, left), e.g. `uniform:4,linear:4`;
    /// the counts add up to at most 16777216.
    #[arg(long, value_parser = sources)]
    sources: Option<SourceList>,
    /// The MIS weights of the `--sources` row: `balance` or `constant`.
    #[arg(long, value_enum, default_value = "balance", requires = "sources")]
    mis: Mis,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    json: bool,
}

/// The most candidates (M, or the sum of `--sources`) and draws (K) per
/// estimate: the CDF rows keep every candidate's weight, and each keeps a
/// slot per draw, on every thread.
const MAX_CANDIDATES: u64 = 1 << 24;
/// Bytes a thread keeps per candidate and per draw, at most: a candidate's
/// sample and weight, its weight again for the CDF scan (24 bytes), a
/// draw's slot (32 bytes), rounded up.
const BYTES_PER_CANDIDATE: u128 = 64;

/// The MIS weights named on the command line.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum Mis {
    Balance,
    Constant,
}

/// The sources and counts of `--sources`.
#[derive(Debug, Clone)]
struct SourceList(Vec<(Source, usize)>);

/// Parses `name:count,name:count,…`.
fn sources(text: &str) -> Result<SourceList, String> {
    let list: Result<Vec<_>, String> = text
        .split(',')
        .map(|item| {
            let (name, count) = item
                .split_once(':')
                .ok_or_else(|| format!("`{item}` is not name:count"))?;
            let source = Source::from_name(name.trim()).ok_or_else(|| {
                format!("unknown source `{name}` (uniform, linear, narrow or left)")
            })?;
            let count = match count.trim().parse::<u64>() {
                Ok(c) if c <= MAX_CANDIDATES => c as usize,
                Ok(_) => return Err(format!("`{count}` is too large (at most {MAX_CANDIDATES})")),
                Err(e) if *e.kind() == std::num::IntErrorKind::PosOverflow => {
                    return Err(format!("`{count}` is too large (at most {MAX_CANDIDATES})"));
                }
                Err(_) => return Err(format!("`{count}` is not a count")),
            };
            Ok((source, count))
        })
        .collect();
    let list = list?;
    let total: u64 = list.iter().map(|&(_, c)| c as u64).sum();
    if total == 0 {
        return Err("the counts must add up to at least 1".into());
    }
    if total > MAX_CANDIDATES {
        return Err(format!(
            "the counts add up to {total}, too large (at most {MAX_CANDIDATES})"
        ));
    }
    Ok(SourceList(list))
}

#[derive(Debug, Serialize)]
struct Row {
    method: &'static str,
    candidates: usize,
    estimates: usize,
    draws: usize,
    mean: f64,
    std_error: Option<f64>,
    seconds: f64,
    ns_per_candidate: f64,
}

#[derive(Debug, Serialize)]
struct Report {
    problem: &'static str,
    exact: f64,
    rows: Vec<Row>,
}

fn row(method: &'static str, summary: Summary) -> Row {
    Row {
        method,
        candidates: summary.candidates,
        estimates: summary.estimates,
        draws: summary.draws,
        mean: summary.mean,
        std_error: summary.std_error,
        seconds: summary.seconds,
        ns_per_candidate: summary.ns_per_candidate(),
    }
}

/// How a row reports progress: called with the estimates just finished.
type Progress<'p> = &'p (dyn Fn(u64) + Sync);

/// One row to run: its name, the candidates it samples (the progress bar's
/// steps), the candidates per estimate, and the batch, which reports its
/// finished estimates to the callback it is given.
type Plan<'a> = (
    &'static str,
    u64,
    u64,
    Box<dyn Fn(Progress<'_>) -> Result<Summary, ParamError> + 'a>,
);

/// Refuses, before it starts, a run past [`MAX_WORK`] work units (the
/// sampling rows' 10·N samples each; N·M candidates per RIS row, and N·K
/// draws more per `-k` row) or past [`MAX_MEMORY`] (each thread's
/// [`BYTES_PER_CANDIDATE`] per candidate and per draw).
fn check_need(args: &Args) -> Result<(), CliError> {
    let (n, m, k) = (args.n as u128, args.m as u128, args.draws as u128);
    let mut rows = 2 * product(&[10, n]) + 2 * product(&[n, m]) + 2 * product(&[n, m + k]);
    if args.stratified {
        rows += product(&[n, m]) + product(&[n, m + k]);
    }
    let mut widest = m;
    if let Some(SourceList(list)) = &args.sources {
        let sum: u128 = list.iter().map(|&(_, c)| c as u128).sum();
        rows += product(&[n, sum + 1]);
        widest = widest.max(sum);
    }
    let flags = format!("--m {} --n {} --draws {}", args.m, args.n, args.draws);
    within(&flags, rows, MAX_WORK, "work units")?;
    let bytes = product(&[threads(), widest + k, BYTES_PER_CANDIDATE]);
    within(&flags, bytes, MAX_MEMORY, "bytes")
}

/// Runs the six rows (and those the flags add) and prints them.
pub fn run(args: &Args) -> Result<(), CliError> {
    check_need(args)?;
    // At most 10⁹ · 10: the parser bounds --n.
    let samples = args.n * 10;
    let (n, seed) = (args.n, args.seed);
    let uniform = Book::with_source(Source::Uniform);
    let linear = Book::new();
    let one = Ris::new(args.m, 1)?;
    let many = Ris::new(args.m, args.draws)?;
    let cdf = Resampler::CdfScan;
    let drawn =
        |estimates: usize, candidates: usize| (estimates as u64).saturating_mul(candidates as u64);
    let ris_row = |name, ris: Ris| -> Plan<'_> {
        (
            name,
            drawn(n, args.m),
            args.m as u64,
            Box::new(move |progress| ris.run_with_progress(&linear, n, seed, progress)),
        )
    };
    let mut plan: Vec<Plan> = vec![
        (
            "uniform",
            drawn(samples, 1),
            1,
            Box::new(move |progress| {
                ImportanceSampling.run_with_progress(&uniform, samples, seed, progress)
            }),
        ),
        (
            "importance",
            drawn(samples, 1),
            1,
            Box::new(move |progress| {
                ImportanceSampling.run_with_progress(&linear, samples, seed, progress)
            }),
        ),
        ris_row("ris-cdf", one.with_resampler(cdf)),
        ris_row("ris-reservoir", one),
        ris_row("ris-cdf-k", many.with_resampler(cdf)),
        ris_row("ris-reservoir-k", many),
    ];
    if args.stratified {
        for (name, ris) in [("ris-stratified", one), ("ris-stratified-k", many)] {
            plan.push((
                name,
                drawn(n, args.m),
                args.m as u64,
                Box::new(move |progress| {
                    StratifiedRis::new(ris, Primaries::Strata)
                        .run_with_progress(&linear, n, seed, progress)
                }),
            ));
        }
    }
    if let Some(SourceList(list)) = &args.sources {
        let (sources, counts): (Vec<Source>, Vec<usize>) = list.iter().copied().unzip();
        let (name, weights) = match args.mis {
            Mis::Balance => ("ris-mis-balance", MisWeights::Balance),
            Mis::Constant => ("ris-mis-constant", MisWeights::Constant),
        };
        let ris = MisRis::new(&counts, 1, weights)?;
        let problem = MultiSource::new(sources);
        plan.push((
            name,
            drawn(n, counts.iter().sum()),
            ris.candidates() as u64,
            Box::new(move |progress| ris.run_with_progress(&problem, n, seed, progress)),
        ));
    }
    // A bar over the candidates, moved on within a row as the batch
    // runner's chunks of estimates finish; the elapsed time ticks.
    let total = plan.iter().fold(0u64, |sum, p| sum.saturating_add(p.1));
    let bar = progress::bar(
        args.json,
        total,
        "{msg:<15} {wide_bar} {percent:>3}% of the candidates, {elapsed} (~{eta} left)",
    )?;
    let mut rows = Vec::with_capacity(plan.len());
    for (name, _, per_estimate, batch) in plan {
        bar.set_message(name);
        let progress = |estimates: u64| bar.inc(estimates.saturating_mul(per_estimate));
        rows.push(row(name, batch(&progress)?));
    }
    bar.finish_and_clear();
    let report = Report {
        problem: "book",
        exact: Book::EXACT,
        rows,
    };
    if args.json {
        output::print_json(&report)
    } else {
        Channel::Stdout.print(|out| print_table(&report, out))
    }
}

fn print_table(report: &Report, out: &mut impl Write) -> io::Result<()> {
    writeln!(out, "∫₀² x² sin x dx = {:.7} (exact)", report.exact)?;
    writeln!(
        out,
        "{:<16} {:>6} {:>9} {:>4} {:>10} {:>10} {:>8} {:>8} {:>8}",
        "method", "M", "N", "K", "mean", "std err", "|err|/σ", "seconds", "ns/cand"
    )?;
    for r in &report.rows {
        let (std_error, deviation) = match r.std_error {
            Some(s) if s > 0.0 => (
                format!("{s:.2e}"),
                format!("{:.2}", (r.mean - report.exact).abs() / s),
            ),
            Some(s) => (format!("{s:.2e}"), "-".into()),
            None => ("-".into(), "-".into()),
        };
        writeln!(
            out,
            "{:<16} {:>6} {:>9} {:>4} {:>10.6} {:>10} {:>8} {:>8.3} {:>8.2}",
            r.method,
            r.candidates,
            r.estimates,
            r.draws,
            r.mean,
            std_error,
            deviation,
            r.seconds,
            r.ns_per_candidate
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The default table and the documented runs (docs/combining.md) pass
    /// the need check; ten times the default N with the largest M does not.
    #[test]
    fn documented_runs_fit_their_limits() {
        let parse = |line| crate::args::parse_line::<Args>("book", line);
        for line in [
            "",
            "--stratified --sources uniform:4,linear:4 --mis balance",
        ] {
            check_need(&parse(line)).unwrap_or_else(|e| panic!("{line}: {e}"));
        }
        assert!(check_need(&parse("--m 16777216 --n 1000000")).is_err());
    }
}
