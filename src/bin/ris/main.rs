//! `ris`: experiments with streaming resampled importance sampling.

#![forbid(unsafe_code)]
#![warn(missing_docs, missing_debug_implementations)]

mod args;
mod book;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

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
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(err) => return args::report(err),
    };
    let result = match cli.command {
        Command::Book(args) => book::run(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("error: {message}");
            ExitCode::FAILURE
        }
    }
}
