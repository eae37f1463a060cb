//! The ways a subcommand fails, and the exit status of each.

use std::fmt;
use std::io;

/// Why a subcommand failed.
#[derive(Debug)]
pub enum CliError {
    /// A flag's value that cannot work (a count too large, a reference made
    /// for another scene, `--json` and `--out -` together): exit status 2,
    /// like clap's own usage errors.
    Usage(String),
    /// An output that could not be written, whole: exit status 1.
    Write {
        /// What was being written: `--out figure.svg`, `standard output`.
        target: String,
        /// The operating system's reason.
        source: io::Error,
    },
    /// Making the output failed (drawing a plot, encoding an image): exit
    /// status 1.
    Failed(String),
}

impl CliError {
    /// The process's exit status for this error.
    pub fn status(&self) -> u8 {
        match self {
            CliError::Usage(_) => 2,
            CliError::Write { .. } | CliError::Failed(_) => 1,
        }
    }

    /// A usage error with this message.
    pub fn usage(message: impl Into<String>) -> CliError {
        CliError::Usage(message.into())
    }

    /// A failure to make the output, with this message.
    pub fn failed(message: impl fmt::Display) -> CliError {
        CliError::Failed(message.to_string())
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CliError::Usage(message) | CliError::Failed(message) => f.write_str(message),
            CliError::Write { target, source } => write!(f, "writing {target}: {source}"),
        }
    }
}

impl std::error::Error for CliError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            CliError::Write { source, .. } => Some(source),
            _ => None,
        }
    }
}

impl From<ris::ParamError> for CliError {
    /// A parameter the library rejects came from a flag: a usage error.
    fn from(err: ris::ParamError) -> CliError {
        CliError::Usage(err.to_string())
    }
}
