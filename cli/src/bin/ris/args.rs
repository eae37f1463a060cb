//! Flag parsing shared by the subcommands: one-line errors, exit status 2.

use std::process::ExitCode;

use clap::error::ErrorKind;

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

/// Parses a positive integer count such as `--m 100`.
pub fn positive(text: &str) -> Result<usize, String> {
    match text.trim().parse::<u64>() {
        Ok(0) => Err("must be at least 1".into()),
        Ok(n) => usize::try_from(n).map_err(|_| "is too large".into()),
        Err(_) => Err("must be a positive integer".into()),
    }
}

/// Parses a 64-bit seed.
pub fn seed(text: &str) -> Result<u64, String> {
    text.trim()
        .parse::<u64>()
        .map_err(|_| "must be an integer from 0 to 18446744073709551615".into())
}
