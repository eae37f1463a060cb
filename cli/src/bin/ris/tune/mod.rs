//! `ris tune`: measure the speed–accuracy trade and recommend M and K.

use std::io::{self, Write};
use std::path::PathBuf;
use std::time::Duration;

use ris::problems::book::Book;
use ris::problems::cos_sin4::CosSin4;
use ris::tune::{Interval, Tolerance, TuneError, TuneOptions, TuneReport, WallClock, tune};
use ris_cli::costly::WithIntegrandCost;
use ris_cli::lighting::{Scene, ShadingPoint};
use serde::Serialize;

use crate::error::CliError;
use crate::output::{self, Channel, Target};
use crate::progress;

mod plot;

use plot::{Point, draw, title};

/// The problems `ris tune` knows.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum ProblemName {
    /// ∫₀² x² sin x dx with p(x) = x/2 and g(x) = x sin x.
    Book,
    /// g = cos θ + sin⁴ θ with a uniform source on [0, 2].
    #[value(name = "cos_sin4")]
    CosSin4,
    /// The centre pixel of the lighting scene (1 000 lights): candidates
    /// are lights, the integrand traces the shadow ray.
    Lighting,
}

/// Flags of `ris tune`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The problem to tune.
    #[arg(long, value_enum, default_value = "book")]
    problem: ProblemName,
    /// The time to spend measuring, as `10s`, `500ms` or `2m`: a hard limit
    /// on the measurements, held to within 5% (start-up aside); at most
    /// 24h.
    #[arg(long, default_value = "10s", value_parser = budget)]
    budget: Duration,
    /// The standard error ε wanted from the final estimate, absolute
    /// [default: 1e-3 for book and cos_sin4].
    #[arg(long, value_parser = positive_float, allow_negative_numbers = true, conflicts_with = "relative_error")]
    error: Option<f64>,
    /// The standard error wanted, relative to the integral (as the grid's
    /// estimates put it): ε = this × |I| [default: 1e-2 for lighting, a
    /// pixel's scale not being known beforehand].
    #[arg(long, value_parser = positive_float, allow_negative_numbers = true)]
    relative_error: Option<f64>,
    /// Extra busy work per integrand evaluation, in nanoseconds: a stand-in
    /// for a shadow ray; at most 1e8 (0.1 s), and small enough for the
    /// budget to pay for 32 estimates at each of the grid's 44 points in
    /// 40% of it (a cost of at most budget / 3520).
    #[arg(long, default_value = "0", value_parser = integrand_cost, allow_negative_numbers = true)]
    integrand_cost_ns: f64,
    /// The seed of every measurement.
    #[arg(long, default_value = "1", value_parser = super::args::seed, allow_negative_numbers = true)]
    seed: u64,
    /// Write an SVG of efficiency against M, one curve per K; `-` for
    /// standard output (the table then goes to standard error).
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    json: bool,
}

/// The longest `--budget`, in seconds: a day.
const MAX_BUDGET: f64 = 86_400.0;

/// The largest `--integrand-cost-ns`: 0.1 s a call.
const MAX_INTEGRAND_NS: f64 = 1e8;

fn budget(text: &str) -> Result<Duration, String> {
    let text = text.trim();
    let (number, scale) = if let Some(n) = text.strip_suffix("ms") {
        (n, 1e-3)
    } else if let Some(n) = text.strip_suffix('s') {
        (n, 1.0)
    } else if let Some(n) = text.strip_suffix('m') {
        (n, 60.0)
    } else {
        (text, 1.0)
    };
    match number.trim().parse::<f64>() {
        Ok(x) if x > 0.0 && x * scale <= MAX_BUDGET => Ok(Duration::from_secs_f64(x * scale)),
        Ok(x) if x > 0.0 => Err(format!("too large (at most 24h = {MAX_BUDGET}s)")),
        _ => Err("must be a positive duration, such as 10s or 500ms".into()),
    }
}

fn positive_float(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(x) if x > 0.0 && x.is_finite() => Ok(x),
        _ => Err("must be a positive number".into()),
    }
}

fn integrand_cost(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(x) if (0.0..=MAX_INTEGRAND_NS).contains(&x) => Ok(x),
        Ok(x) if x > MAX_INTEGRAND_NS => Err(format!("too large (at most {MAX_INTEGRAND_NS:e})")),
        _ => Err("must be a number of nanoseconds, 0 or more".into()),
    }
}

/// The tolerance the flags ask for, or the problem's default.
fn tolerance(args: &Args) -> Tolerance {
    match (args.error, args.relative_error, args.problem) {
        (Some(e), _, _) => Tolerance::Absolute(e),
        (None, Some(r), _) => Tolerance::Relative(r),
        (None, None, ProblemName::Lighting) => Tolerance::Relative(1e-2),
        (None, None, _) => Tolerance::Absolute(1e-3),
    }
}

/// The tuner's refusals, as usage errors (exit status 2) that name the
/// flag behind them.
fn refusal(error: TuneError, args: &Args) -> CliError {
    let flag = match (args.error, args.relative_error) {
        (Some(e), _) => format!("--error {e:e}"),
        (None, Some(r)) => format!("--relative-error {r:e}"),
        (None, None) => "the default tolerance".to_string(),
    };
    match error {
        TuneError::Unreachable { .. } | TuneError::Tolerance(_) => {
            CliError::usage(format!("{flag}: {error}"))
        }
        TuneError::Budget { .. } => CliError::usage(format!("--budget {:?}: {error}", args.budget)),
        _ => CliError::usage(error.to_string()),
    }
}

/// Every number the report prints, with its name: none may be infinite
/// or NaN.
fn check_finite(r: &TuneReport) -> Result<(), CliError> {
    let mut named: Vec<(&str, f64)> = Vec::new();
    for (name, i) in [
        ("T_X", &r.candidate_seconds),
        ("T_Y", &r.integrand_seconds),
        (
            "the efficiency over importance sampling",
            &r.efficiency_vs_is,
        ),
        ("N", &r.estimates_needed_interval),
        ("the predicted time", &r.predicted_seconds),
    ] {
        named.extend([(name, i.value), (name, i.low), (name, i.high)]);
    }
    for row in &r.rows {
        for i in [&row.variance, &row.seconds, &row.efficiency] {
            named.extend([
                ("a grid point", i.value),
                ("a grid point", i.low),
                ("a grid point", i.high),
            ]);
        }
    }
    match named.iter().find(|(_, x)| !x.is_finite()) {
        Some((name, x)) => Err(CliError::failed(format!(
            "the measurements gave {name} = {x}: a variance of 0 or a time too short to read (an integrand that is exact, or a pixel with no light)"
        ))),
        None => Ok(()),
    }
}

#[derive(Debug, Serialize)]
struct Best {
    candidates: usize,
    draws: usize,
    efficiency_vs_is: f64,
    efficiency_vs_is_interval: [f64; 2],
    pays: bool,
    within_noise: Vec<[usize; 2]>,
}

#[derive(Debug, Serialize)]
struct Row {
    candidates: usize,
    draws: usize,
    variance: f64,
    variance_interval: [f64; 2],
    ns_per_estimate: f64,
    ns_per_estimate_interval: [f64; 2],
    efficiency: f64,
    efficiency_interval: [f64; 2],
    model_ns_per_estimate: f64,
    model_ns_per_estimate_interval: [f64; 2],
    estimates: usize,
}

#[derive(Debug, Serialize)]
struct Report {
    problem: &'static str,
    t_x_ns: f64,
    t_x_ns_interval: [f64; 2],
    t_y_ns: f64,
    t_y_ns_interval: [f64; 2],
    overhead_ns: f64,
    overhead_ns_interval: [f64; 2],
    slot_ns: f64,
    slot_ns_interval: [f64; 2],
    acceptance_ns: f64,
    acceptance_ns_interval: [f64; 2],
    multi_ns: f64,
    multi_ns_interval: [f64; 2],
    best: Best,
    unaffordable: Vec<[usize; 2]>,
    past_peak: Vec<[usize; 2]>,
    blocks: usize,
    model_error: f64,
    target_error: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    relative_error: Option<f64>,
    estimates_needed: u64,
    estimates_needed_interval: [f64; 2],
    predicted_seconds: f64,
    predicted_seconds_interval: [f64; 2],
    rows: Vec<Row>,
}

fn ends(i: &Interval, scale: f64) -> [f64; 2] {
    [i.low * scale, i.high * scale]
}

/// Runs the tuner and prints its table and recommendation.
pub fn run(args: &Args) -> Result<(), CliError> {
    let plot_to = args
        .plot
        .as_deref()
        .map(|path| Target::new("--plot", path).with_format("svg"));
    let targets: Vec<&Target> = plot_to.iter().collect();
    output::json_alone(args.json, &targets)?;
    // Check the plot path before spending the budget.
    if let Some(target) = &plot_to {
        target.check()?;
    }
    let cost = args.integrand_cost_ns;
    let options = TuneOptions {
        budget: args.budget,
        tolerance: tolerance(args),
        seed: args.seed,
        ..TuneOptions::default()
    };
    // An estimate at M = K = 1 costs at least one integrand call.
    let least = options.least_budget(cost * 1e-9);
    if least > args.budget.as_secs_f64() {
        let most = args.budget.as_secs_f64() / options.least_budget(1e-9);
        return Err(CliError::usage(format!(
            "--integrand-cost-ns {cost} with --budget {:?}: the grid needs a budget of at least {least:.3} s at this cost (at most {most:.3e} ns for this budget)",
            args.budget
        )));
    }
    let bar = progress::bar(
        args.json,
        1,
        "tuning {wide_bar} {pos}/{len} grid points, {elapsed}",
    )?;
    let progress = |done: usize, of: usize| {
        bar.set_length(of as u64);
        bar.set_position(done as u64);
    };
    let mut clock = WallClock::default();
    let (name, report) = match args.problem {
        ProblemName::Book => (
            "book",
            tune(
                &WithIntegrandCost::calibrated(Book::new(), cost),
                &options,
                &mut clock,
                progress,
            ),
        ),
        ProblemName::CosSin4 => (
            "cos_sin4",
            tune(
                &WithIntegrandCost::calibrated(CosSin4, cost),
                &options,
                &mut clock,
                progress,
            ),
        ),
        ProblemName::Lighting => {
            let scene = Scene::new(1000, args.seed);
            let point = ShadingPoint::centre(&scene, 256, 256);
            (
                "lighting",
                tune(
                    &WithIntegrandCost::calibrated(point, cost),
                    &options,
                    &mut clock,
                    progress,
                ),
            )
        }
    };
    bar.finish_and_clear();
    let report = report.map_err(|e| refusal(e, args))?;
    check_finite(&report)?;
    if let Some(target) = &plot_to {
        let points: Vec<Point> = report.rows.iter().map(Point::from).collect();
        target.write(draw(&points, &title(name, cost))?.as_bytes())?;
    }
    if args.json {
        output::print_json(&json(&report, name, tolerance(args)))
    } else {
        Channel::beside(&targets).print(|out| print_table(&report, name, args, out))
    }
}

fn json(r: &TuneReport, name: &'static str, tolerance: Tolerance) -> Report {
    let best = r.best_row();
    Report {
        problem: name,
        t_x_ns: r.candidate_seconds.value * 1e9,
        t_x_ns_interval: ends(&r.candidate_seconds, 1e9),
        t_y_ns: r.integrand_seconds.value * 1e9,
        t_y_ns_interval: ends(&r.integrand_seconds, 1e9),
        overhead_ns: r.overhead_seconds.value * 1e9,
        overhead_ns_interval: ends(&r.overhead_seconds, 1e9),
        slot_ns: r.slot_seconds.value * 1e9,
        slot_ns_interval: ends(&r.slot_seconds, 1e9),
        acceptance_ns: r.acceptance_seconds.value * 1e9,
        acceptance_ns_interval: ends(&r.acceptance_seconds, 1e9),
        multi_ns: r.multi_seconds.value * 1e9,
        multi_ns_interval: ends(&r.multi_seconds, 1e9),
        best: Best {
            candidates: best.candidates,
            draws: best.draws,
            efficiency_vs_is: r.efficiency_vs_is.value,
            efficiency_vs_is_interval: ends(&r.efficiency_vs_is, 1.0),
            pays: r.pays(),
            within_noise: r
                .within_noise
                .iter()
                .map(|&i| [r.rows[i].candidates, r.rows[i].draws])
                .collect(),
        },
        unaffordable: r.unaffordable.iter().map(|&(m, k)| [m, k]).collect(),
        past_peak: r.past_peak.iter().map(|&(m, k)| [m, k]).collect(),
        blocks: r.blocks,
        model_error: r.model_error,
        target_error: r.target_error,
        relative_error: match tolerance {
            Tolerance::Relative(x) => Some(x),
            Tolerance::Absolute(_) => None,
        },
        estimates_needed: r.estimates_needed,
        estimates_needed_interval: ends(&r.estimates_needed_interval, 1.0),
        predicted_seconds: r.predicted_seconds.value,
        predicted_seconds_interval: ends(&r.predicted_seconds, 1.0),
        rows: r
            .rows
            .iter()
            .map(|row| Row {
                candidates: row.candidates,
                draws: row.draws,
                variance: row.variance.value,
                variance_interval: ends(&row.variance, 1.0),
                ns_per_estimate: row.seconds.value * 1e9,
                ns_per_estimate_interval: ends(&row.seconds, 1e9),
                efficiency: row.efficiency.value,
                efficiency_interval: ends(&row.efficiency, 1.0),
                model_ns_per_estimate: row.model_seconds.value * 1e9,
                model_ns_per_estimate_interval: ends(&row.model_seconds, 1e9),
                estimates: row.estimates,
            })
            .collect(),
    }
}

fn print_table(r: &TuneReport, name: &str, args: &Args, out: &mut impl Write) -> io::Result<()> {
    let ns = |i: &Interval| {
        format!(
            "{:.1} [{:.1}, {:.1}]",
            i.value * 1e9,
            i.low * 1e9,
            i.high * 1e9
        )
    };
    writeln!(
        out,
        "problem {name}, integrand cost +{} ns, budget {:?}",
        args.integrand_cost_ns, args.budget
    )?;
    writeln!(
        out,
        "T_X = {} ns per candidate, T_Y = {} ns per integrand (95% intervals)",
        ns(&r.candidate_seconds),
        ns(&r.integrand_seconds)
    )?;
    writeln!(
        out,
        "{:>5} {:>3} {:>26} {:>14} {:>14} {:>30}",
        "M", "K", "variance [95%]", "ns/estimate", "model ns", "efficiency 1/(σ²t) [95%]"
    )?;
    for row in &r.rows {
        writeln!(
            out,
            "{:>5} {:>3} {:>26} {:>14.1} {:>14.1} {:>30}",
            row.candidates,
            row.draws,
            format!(
                "{:.4} [{:.4}, {:.4}]",
                row.variance.value, row.variance.low, row.variance.high
            ),
            row.seconds.value * 1e9,
            row.model_seconds.value * 1e9,
            format!(
                "{:.3e} [{:.3e}, {:.3e}]",
                row.efficiency.value, row.efficiency.low, row.efficiency.high
            ),
        )?;
    }
    let best = r.best_row();
    let e = &r.efficiency_vs_is;
    let points = |list: &mut dyn Iterator<Item = (usize, usize)>| {
        list.map(|(m, k)| format!("({m}, {k})"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    writeln!(
        out,
        "Times are medians over {} blocks of interleaved repeats; intervals are {} over the blocks.",
        r.blocks,
        if r.blocks >= 6 {
            "95%".to_string()
        } else {
            format!(
                "[min, max], {:.1}% (load cut the blocks short of 6)",
                100.0 * (1.0 - 2f64.powi(1 - r.blocks as i32))
            )
        }
    )?;
    if r.pays() {
        writeln!(
            out,
            "Use M = {}, K = {}: {:.2}× [{:.2}, {:.2}] the efficiency of importance sampling (M = K = 1).",
            best.candidates, best.draws, e.value, e.low, e.high
        )?;
    } else if (best.candidates, best.draws) == (1, 1) {
        writeln!(
            out,
            "RIS does not pay here: use M = 1, K = 1 (plain importance sampling)."
        )?;
    } else {
        writeln!(
            out,
            "RIS does not measurably pay here: the best, M = {}, K = {}, has {:.2}× [{:.2}, {:.2}] the efficiency of importance sampling, an interval that reaches 1; use M = 1, K = 1 (plain importance sampling), or a longer --budget.",
            best.candidates, best.draws, e.value, e.low, e.high
        )?;
    }
    if !r.within_noise.is_empty() {
        writeln!(
            out,
            "Within the noise of M = {}, K = {} (another run may pick any of them): {}.",
            best.candidates,
            best.draws,
            points(
                &mut r
                    .within_noise
                    .iter()
                    .map(|&i| (r.rows[i].candidates, r.rows[i].draws))
            )
        )?;
    }
    if !r.unaffordable.is_empty() {
        writeln!(
            out,
            "Not measured, their share of the budget too small for 32 estimates: {}.",
            points(&mut r.unaffordable.iter().copied())
        )?;
    }
    if !r.past_peak.is_empty() {
        writeln!(
            out,
            "Not measured, past the efficiency's fall along M (below half its best for two steps): {}.",
            points(&mut r.past_peak.iter().copied())
        )?;
    }
    let n = &r.estimates_needed_interval;
    let t = &r.predicted_seconds;
    writeln!(
        out,
        "For a standard error of {:.3e}{}: N = {} [{}, {}] estimates at M = {}, K = {}, about {:.2} [{:.2}, {:.2}] s on one thread.",
        r.target_error,
        match tolerance(args) {
            Tolerance::Relative(x) => format!(" ({x:e} of the integral)"),
            Tolerance::Absolute(_) => String::new(),
        },
        r.estimates_needed,
        n.low,
        n.high,
        best.candidates,
        best.draws,
        t.value,
        t.low,
        t.high
    )?;
    writeln!(
        out,
        "The model t = c + M·T_X + K·(T_Y + T_S) + K·(H_M−1)·T_A + M·[K>1]·T_M (fitted, ns: c = {}, T_S = {}, T_A = {}, T_M = {}) is within {:.0}% of the measured t over the grid.",
        ns(&r.overhead_seconds),
        ns(&r.slot_seconds),
        ns(&r.acceptance_seconds),
        ns(&r.multi_seconds),
        r.model_error * 100.0
    )
}
