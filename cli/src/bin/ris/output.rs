//! Where the output goes, written whole or not at all.
//!
//! An output flag (`--out`, `--plot`, `--reference`) names a [`Target`]:
//! `-` is standard output; a path that is not a regular file (a device, a
//! FIFO) is opened and written directly; any other path is written through
//! a temporary file in the same folder and a rename, so that a failure
//! never leaves a partial file there. The report (the table or the JSON
//! object) goes to standard output, or to standard error when the output
//! itself takes standard output.

use std::fmt;
use std::fs::{self, File, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::error::CliError;

/// Where an output flag sends its bytes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Target {
    /// The flag that named it, for messages: `--out`.
    flag: &'static str,
    destination: Destination,
}

#[derive(Debug, Clone, PartialEq, Eq)]
enum Destination {
    /// `-`.
    Stdout,
    /// Any other value.
    Path(PathBuf),
}

impl Target {
    /// The target that flag `flag` names with `value`: standard output for
    /// `-`, else the path.
    pub fn new(flag: &'static str, value: &Path) -> Target {
        let destination = if value.as_os_str() == "-" {
            Destination::Stdout
        } else {
            Destination::Path(value.to_path_buf())
        };
        Target { flag, destination }
    }

    /// Whether the bytes go to standard output.
    pub fn is_stdout(&self) -> bool {
        self.destination == Destination::Stdout
    }

    /// The path, unless the target is standard output.
    pub fn path(&self) -> Option<&Path> {
        match &self.destination {
            Destination::Stdout => None,
            Destination::Path(path) => Some(path),
        }
    }

    /// Where the bytes went, for a report: the path, or `standard output`.
    pub fn place(&self) -> String {
        match &self.destination {
            Destination::Stdout => "standard output".into(),
            Destination::Path(path) => path.display().to_string(),
        }
    }

    /// Fails now, rather than after a long run, if the target surely cannot
    /// be written: a folder, or a regular file's folder where the temporary
    /// file cannot be created (it is created and removed, and nothing is
    /// left behind). Standard output, devices and FIFOs are not tried: a
    /// FIFO's open would wait for a reader.
    pub fn check(&self) -> Result<(), CliError> {
        let Destination::Path(path) = &self.destination else {
            return Ok(());
        };
        let result = match fs::metadata(path) {
            Ok(meta) if meta.is_dir() => Err(is_a_folder()),
            Ok(meta) if !meta.is_file() => Ok(()),
            _ => temporary_for(path).and_then(|temporary| {
                create_new(&temporary)?;
                // Only made to be removed; a failure to remove it is the
                // same as the write's, which will report it.
                fs::remove_file(&temporary)
            }),
        };
        result.map_err(|source| self.error(source))
    }

    /// Writes `bytes` whole: to standard output, directly into a device or
    /// FIFO, or through a temporary file and a rename into a regular file,
    /// so that on failure the path holds what it held before and no
    /// temporary file is left.
    pub fn write(&self, bytes: &[u8]) -> Result<(), CliError> {
        let result = match &self.destination {
            Destination::Stdout => write_stdout(bytes),
            Destination::Path(path) => match fs::metadata(path) {
                Ok(meta) if meta.is_dir() => Err(is_a_folder()),
                Ok(meta) if !meta.is_file() => write_in_place(path, bytes),
                _ => write_through_temporary(path, bytes),
            },
        };
        result.map_err(|source| self.error(source))
    }

    fn error(&self, source: io::Error) -> CliError {
        let target = match &self.destination {
            Destination::Stdout => format!("standard output ({} -)", self.flag),
            Destination::Path(path) => format!("{} {}", self.flag, path.display()),
        };
        CliError::Write { target, source }
    }
}

impl fmt::Display for Target {
    /// The path, or `-` for standard output.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.destination {
            Destination::Stdout => f.write_str("-"),
            Destination::Path(path) => write!(f, "{}", path.display()),
        }
    }
}

fn is_a_folder() -> io::Error {
    io::Error::new(io::ErrorKind::IsADirectory, "is a folder, not a file")
}

fn write_stdout(bytes: &[u8]) -> io::Result<()> {
    let mut out = io::stdout().lock();
    out.write_all(bytes)?;
    out.flush()
}

/// A device or a FIFO: opened as it is, never replaced.
fn write_in_place(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let mut file = OpenOptions::new().write(true).open(path)?;
    file.write_all(bytes)?;
    file.flush()
}

/// The temporary file beside `path` (beside the file a symbolic link
/// points to, so that the rename replaces the file, not the link).
fn temporary_for(path: &Path) -> io::Result<PathBuf> {
    let path = final_path(path);
    let name = path
        .file_name()
        .ok_or_else(|| io::Error::new(io::ErrorKind::InvalidInput, "not a file path"))?;
    let mut temporary = path.clone();
    temporary.set_file_name(format!(
        ".{}.{}.partial",
        name.to_string_lossy(),
        std::process::id()
    ));
    Ok(temporary)
}

/// `path` with symbolic links resolved when it exists, else itself.
fn final_path(path: &Path) -> PathBuf {
    match fs::symlink_metadata(path) {
        Ok(meta) if meta.file_type().is_symlink() => {
            fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf())
        }
        _ => path.to_path_buf(),
    }
}

fn create_new(path: &Path) -> io::Result<File> {
    OpenOptions::new().write(true).create_new(true).open(path)
}

/// Writes, flushes to the disk and renames; on any failure removes the
/// temporary file.
fn write_through_temporary(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let temporary = temporary_for(path)?;
    let result = create_new(&temporary)
        .and_then(|mut file| {
            file.write_all(bytes)?;
            // A full disk may only say so when the data reaches it.
            file.sync_all()
        })
        .and_then(|()| fs::rename(&temporary, final_path(path)));
    if result.is_err() {
        // The write's error is the one to report; the file may never have
        // been created.
        let _ = fs::remove_file(&temporary);
    }
    result
}

/// Where the report goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Channel {
    /// Standard output, the usual place.
    Stdout,
    /// Standard error, when an output takes standard output.
    Stderr,
}

impl Channel {
    /// Standard error when any of `targets` is standard output, else
    /// standard output.
    pub fn beside(targets: &[&Target]) -> Channel {
        if targets.iter().any(|t| t.is_stdout()) {
            Channel::Stderr
        } else {
            Channel::Stdout
        }
    }

    /// Writes the text that `report` makes, whole, to this channel.
    pub fn print(
        self,
        report: impl FnOnce(&mut Vec<u8>) -> io::Result<()>,
    ) -> Result<(), CliError> {
        let mut text = Vec::new();
        report(&mut text).map_err(CliError::failed)?;
        let (result, name) = match self {
            Channel::Stdout => (write_stdout(&text), "standard output"),
            Channel::Stderr => {
                let mut err = io::stderr().lock();
                (
                    err.write_all(&text).and_then(|()| err.flush()),
                    "standard error",
                )
            }
        };
        result.map_err(|source| CliError::Write {
            target: name.into(),
            source,
        })
    }
}

/// Refuses `--json` when an output would share standard output with it.
pub fn json_alone(json: bool, targets: &[&Target]) -> Result<(), CliError> {
    match targets.iter().find(|t| t.is_stdout()) {
        Some(target) if json => Err(CliError::usage(format!(
            "{flag} - and --json both want standard output: give {flag} a file path",
            flag = target.flag
        ))),
        _ => Ok(()),
    }
}

/// Prints `report` as one line of JSON on standard output: the `--json`
/// output of every subcommand.
pub fn print_json(report: &impl Serialize) -> Result<(), CliError> {
    Channel::Stdout.print(|out| {
        serde_json::to_writer(&mut *out, report)?;
        out.push(b'\n');
        Ok(())
    })
}
