//! `ris`: experiments with streaming resampled importance sampling.

#![forbid(unsafe_code)]
#![warn(missing_docs, missing_debug_implementations)]

mod args;
mod book;
mod colormap;
mod compare;
mod error;
mod figure;
mod image;
mod output;
mod progress;
mod render;
mod tune;

use std::process::ExitCode;

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};

/// Streaming resampled importance sampling: experiments and measurements.
#[derive(Debug, Parser)]
#[command(name = "ris", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Reproduce the book's chapter-2 table for ∫₀² x² sin x dx.
    Book(book::Args),
    /// Plot how the law of the resampled Y moves from p to g as M grows.
    Figure(figure::Args),
    /// Time every resampler and the estimator against their baselines.
    Compare(compare::Args),
    /// Measure the speed–accuracy trade and recommend M and K.
    Tune(tune::Args),
    /// Render direct lighting from many lights; compare RIS with light sampling.
    Render(render::Args),
}

fn main() -> ExitCode {
    let parsed = Cli::command()
        .try_get_matches()
        .and_then(|matches| Cli::from_arg_matches(&matches).map(|cli| (cli, matches)));
    let (cli, matches) = match parsed {
        Ok(parsed) => parsed,
        Err(err) => return args::report(err),
    };
    let result = match cli.command {
        Command::Book(args) => book::run(&args),
        Command::Figure(args) => figure::run(&args),
        Command::Compare(args) => compare::run(&args),
        Command::Tune(args) => tune::run(&args),
        Command::Render(args) => render::run(&args, &args::given(&matches, "render")),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        // One line, and the status of its kind: 2 for a flag's value that
        // cannot work (like clap's own), 1 for an output that could not be
        // written or made.
        Err(err) => {
            eprintln!("error: {err}");
            ExitCode::from(err.status())
        }
    }
}
