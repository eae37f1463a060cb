//! `ris book`: the book's chapter-2 table on this machine.

use ris::problems::book::{Book, MultiSource, Source};
use ris::{
    Estimator, ImportanceSampling, MisRis, MisWeights, Primaries, Resampler, Ris, StratifiedRis,
    Summary,
};
use serde::Serialize;

/// Flags of `ris book`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// M, the candidates per RIS estimate.
    #[arg(long, default_value = "100", value_parser = super::args::positive, allow_negative_numbers = true)]
    m: usize,
    /// N, the RIS estimates; the uniform and importance-sampling rows take
    /// 10·N samples, as the book's table does.
    #[arg(long, default_value = "100000", value_parser = super::args::positive, allow_negative_numbers = true)]
    n: usize,
    /// K, the draws per candidate set in the `-k` rows.
    #[arg(long, default_value = "10", value_parser = super::args::positive, allow_negative_numbers = true)]
    draws: usize,
    /// The seed of every row's random streams.
    #[arg(long, default_value = "1", value_parser = super::args::seed, allow_negative_numbers = true)]
    seed: u64,
    /// Add rows with stratified candidates: candidate j of M from stratum
    /// [j/M, (j+1)/M) of the source's primary uniform.
    #[arg(long)]
    stratified: bool,
    /// Add a row with candidates from several sources, as `name:count,…`
    /// (names: uniform, linear, narrow, left), e.g. `uniform:4,linear:4`.
    #[arg(long, value_parser = sources)]
    sources: Option<SourceList>,
    /// The MIS weights of the `--sources` row: `balance` or `constant`.
    #[arg(long, value_enum, default_value = "balance", requires = "sources")]
    mis: Mis,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    json: bool,
}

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
            let count = count
                .trim()
                .parse::<usize>()
                .map_err(|_| format!("`{count}` is not a count"))?;
            Ok((source, count))
        })
        .collect();
    let list = list?;
    if list.iter().map(|&(_, c)| c).sum::<usize>() == 0 {
        return Err("the counts must add up to at least 1".into());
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

/// Runs the six rows and prints them.
pub fn run(args: &Args) -> Result<(), String> {
    let samples = args
        .n
        .checked_mul(10)
        .ok_or("--n is too large: the sampling rows take 10·N samples")?;
    let error = |e: ris::ParamError| e.to_string();
    let uniform = Book::with_source(Source::Uniform);
    let linear = Book::new();
    let one = Ris::new(args.m, 1).map_err(error)?;
    let many = Ris::new(args.m, args.draws).map_err(error)?;
    let cdf = Resampler::CdfScan;
    let rows = vec![
        row(
            "uniform",
            ImportanceSampling
                .run(&uniform, samples, args.seed)
                .map_err(error)?,
        ),
        row(
            "importance",
            ImportanceSampling
                .run(&linear, samples, args.seed)
                .map_err(error)?,
        ),
        row(
            "ris-cdf",
            one.with_resampler(cdf)
                .run(&linear, args.n, args.seed)
                .map_err(error)?,
        ),
        row(
            "ris-reservoir",
            one.run(&linear, args.n, args.seed).map_err(error)?,
        ),
        row(
            "ris-cdf-k",
            many.with_resampler(cdf)
                .run(&linear, args.n, args.seed)
                .map_err(error)?,
        ),
        row(
            "ris-reservoir-k",
            many.run(&linear, args.n, args.seed).map_err(error)?,
        ),
    ];
    let mut rows = rows;
    if args.stratified {
        let strata =
            |ris: Ris| StratifiedRis::new(ris, Primaries::Strata).run(&linear, args.n, args.seed);
        rows.push(row("ris-stratified", strata(one).map_err(error)?));
        rows.push(row("ris-stratified-k", strata(many).map_err(error)?));
    }
    if let Some(SourceList(list)) = &args.sources {
        let (sources, counts): (Vec<Source>, Vec<usize>) = list.iter().copied().unzip();
        let (name, weights) = match args.mis {
            Mis::Balance => ("ris-mis-balance", MisWeights::Balance),
            Mis::Constant => ("ris-mis-constant", MisWeights::Constant),
        };
        let ris = MisRis::new(&counts, 1, weights).map_err(error)?;
        rows.push(row(
            name,
            ris.run(&MultiSource::new(sources), args.n, args.seed)
                .map_err(error)?,
        ));
    }
    let report = Report {
        problem: "book",
        exact: Book::EXACT,
        rows,
    };
    if args.json {
        super::output::print_json(&report)?;
    } else {
        print_table(&report);
    }
    Ok(())
}

fn print_table(report: &Report) {
    println!("∫₀² x² sin x dx = {:.7} (exact)", report.exact);
    println!(
        "{:<16} {:>6} {:>9} {:>4} {:>10} {:>10} {:>8} {:>8} {:>8}",
        "method", "M", "N", "K", "mean", "std err", "|err|/σ", "seconds", "ns/cand"
    );
    for r in &report.rows {
        let (std_error, deviation) = match r.std_error {
            Some(s) if s > 0.0 => (
                format!("{s:.2e}"),
                format!("{:.2}", (r.mean - report.exact).abs() / s),
            ),
            Some(s) => (format!("{s:.2e}"), "-".into()),
            None => ("-".into(), "-".into()),
        };
        println!(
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
        );
    }
}
