//! Progress bars for the long runs, on a terminal only.

use std::io::{self, IsTerminal};
use std::time::Duration;

use indicatif::{ProgressBar, ProgressStyle};

use crate::error::CliError;

/// A progress bar of `length` steps drawn on standard error with
/// `template` (indicatif's syntax), ticking on its own so that the elapsed
/// time moves during a long step; hidden when `quiet` (under `--json`) or
/// when standard error is not a terminal, so that nothing but the report
/// reaches a file or a pipe.
pub fn bar(quiet: bool, length: u64, template: &str) -> Result<ProgressBar, CliError> {
    if quiet || !io::stderr().is_terminal() {
        return Ok(ProgressBar::hidden());
    }
    let style = ProgressStyle::with_template(template).map_err(CliError::failed)?;
    let bar = ProgressBar::new(length).with_style(style);
    bar.enable_steady_tick(Duration::from_millis(200));
    Ok(bar)
}
