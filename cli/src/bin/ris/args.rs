//! Flag parsing shared by the subcommands: one-line errors, exit status 2.

use std::process::ExitCode;

use clap::error::ErrorKind;

use crate::error::CliError;

/// Prints a clap error as one line (help and version as they are) and
/// returns the exit status: 2 for a usage error, 0 for help or version (1
/// when they cannot be written).
pub fn report(err: clap::Error) -> ExitCode {
    match err.kind() {
        ErrorKind::DisplayHelp
        | ErrorKind::DisplayVersion
        | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
            // clap prints help to stdout; a missing subcommand is a usage error.
            let code = if err.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
                2
            } else {
                0
            };
            // The help itself is output: a failure to print it is a write
            // error, status 1.
            if let Err(source) = err.print() {
                eprintln!("error: writing standard output: {source}");
                return ExitCode::from(1);
            }
            ExitCode::from(code)
        }
        _ => {
            let text = err.render().to_string();
            let mut lines = text.lines().map(str::trim).filter(|l| !l.is_empty());
            let first = lines.next().unwrap_or("error: invalid arguments");
            // "the following required arguments were not provided:" names
            // them on the next line; keep the message on one line.
            match (first.ends_with(':'), lines.next()) {
                (true, Some(next)) => eprintln!("{first} {next}"),
                _ => eprintln!("{first}"),
            }
            ExitCode::from(2)
        }
    }
}

/// The most work a run may need, in work units: one unit is one candidate
/// drawn and weighed, one sample, one target evaluation or one shadow ray.
/// The default `ris book` needs 4.4·10⁷ units and takes about a second on
/// two cores, so 10¹⁰ units are some minutes.
pub const MAX_WORK: u128 = 10_000_000_000;

/// The most memory a run may need, in bytes: 4 GiB.
pub const MAX_MEMORY: u128 = 4 << 30;

/// Parses a count from 1 to `MAX`, for a flag whose help states that
/// maximum: `value_parser = super::args::at_most::<65536>`. A number past
/// it (or past 64 bits) is "too large (at most MAX)".
pub fn at_most<const MAX: u64>(text: &str) -> Result<usize, String> {
    let too_large = || format!("too large (at most {MAX})");
    match text.trim().parse::<u64>() {
        Ok(0) => Err("must be at least 1".into()),
        Ok(n) if n > MAX => Err(too_large()),
        Ok(n) => usize::try_from(n).map_err(|_| too_large()),
        Err(e) if *e.kind() == std::num::IntErrorKind::PosOverflow => Err(too_large()),
        Err(_) => Err("must be a positive integer".into()),
    }
}

/// `a · b · …`, saturating: an estimate of a run's need that cannot wrap.
pub fn product(factors: &[u128]) -> u128 {
    factors.iter().fold(1, |p: u128, &f| p.saturating_mul(f))
}

/// Refuses, before it starts, a run that would need more than `limit` of
/// something: exit 2, naming the flags and their values that set the need
/// (`flags`, such as `--m 100 --n 1000`), the need and the limit, with
/// `unit` (such as `work units`, `bytes`).
pub fn within(flags: &str, need: u128, limit: u128, unit: &str) -> Result<(), CliError> {
    if need <= limit {
        return Ok(());
    }
    Err(CliError::usage(format!(
        "{flags}: the run would need about {} {unit}, too large (at most {} {unit})",
        short(need),
        short(limit)
    )))
}

/// A large count in three significant digits: `4.29e9`, or as it is below
/// 10⁶.
fn short(n: u128) -> String {
    if n < 1_000_000 {
        n.to_string()
    } else {
        format!("{:.2e}", n as f64)
    }
}

/// The threads a parallel batch runs on: each keeps its own buffers.
pub fn threads() -> u128 {
    rayon::current_num_threads() as u128
}

/// The flags (by clap id) that the command line gave subcommand
/// `subcommand`, not its defaults.
pub fn given(matches: &clap::ArgMatches, subcommand: &str) -> Vec<String> {
    let Some(sub) = matches.subcommand_matches(subcommand) else {
        return Vec::new();
    };
    sub.ids()
        .filter(|id| sub.value_source(id.as_str()) == Some(clap::parser::ValueSource::CommandLine))
        .map(|id| id.as_str().to_string())
        .collect()
}

/// Parses a 64-bit seed.
pub fn seed(text: &str) -> Result<u64, String> {
    text.trim()
        .parse::<u64>()
        .map_err(|_| "must be an integer from 0 to 18446744073709551615".into())
}

/// The flags of subcommand `command` on the command line `line`, for the
/// unit tests of the subcommands.
///
/// # Panics
///
/// When `line` is not a valid command line.
#[cfg(test)]
pub fn parse_line<A: clap::Args + clap::FromArgMatches>(command: &'static str, line: &str) -> A {
    let matches = A::augment_args(clap::Command::new(command))
        .try_get_matches_from(std::iter::once(command).chain(line.split_whitespace()))
        .unwrap_or_else(|e| panic!("{command} {line}: {e}"));
    A::from_arg_matches(&matches).unwrap()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The maximum itself is accepted; one past it, and a number past 64
    /// bits, are "too large" with the maximum; 0 and words are not counts.
    #[test]
    fn counts_have_a_stated_maximum() {
        assert_eq!(at_most::<10>("10"), Ok(10));
        assert_eq!(at_most::<10>(" 1 "), Ok(1));
        assert_eq!(at_most::<10>("11"), Err("too large (at most 10)".into()));
        assert_eq!(
            at_most::<10>("99999999999999999999"),
            Err("too large (at most 10)".into())
        );
        assert_eq!(
            at_most::<{ u64::MAX }>("99999999999999999999"),
            Err("too large (at most 18446744073709551615)".into())
        );
        assert_eq!(at_most::<10>("0"), Err("must be at least 1".into()));
        assert_eq!(
            at_most::<10>("-3"),
            Err("must be a positive integer".into())
        );
    }

    /// A need at its limit runs; one unit past it is refused with the
    /// flags, the need and the limit; products saturate instead of wrapping.
    #[test]
    fn needs_past_their_limit_are_refused() {
        assert!(within("--n 5", 10, 10, "units").is_ok());
        let err = within("--n 5", 2_000_000, 1_000_000, "work units").unwrap_err();
        assert_eq!(err.status(), 2);
        assert_eq!(
            err.to_string(),
            "--n 5: the run would need about 2.00e6 work units, too large (at most 1.00e6 work units)"
        );
        assert_eq!(product(&[u128::MAX, 2]), u128::MAX);
        assert_eq!(product(&[3, 4, 5]), 60);
    }
}
