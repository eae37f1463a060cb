//! Where the output goes, written whole or not at all.
//!
//! An output flag (`--out`, `--plot`, `--reference`) names a [`Target`]:
//! `-` is standard output; a path that is not a regular file (a device, a
//! FIFO) is opened and written directly; any other path is written through
//! a temporary file in the same folder and a rename, so that a failure
//! never leaves a partial file there. The report (the table or the JSON
//! object) goes to standard output, or to standard error when the output
//! itself takes standard output.
//!
//! Writing over an existing regular file keeps what it replaces: its
//! permission bits (a private 600 file stays 600; the temporary file is
//! made 600 until then) and, where the writer may give files away (root),
//! its owner and group. A file the writer may not write is refused with
//! status 1, before the run: one that the operating system will not open
//! for writing, and, for every user alike, one whose mode has no write bit
//! at all (such as 444), which root could otherwise write. A target named
//! with the wrong extension for its format (`--out pic.jpg` for a PNG) is a
//! usage error, status 2; a path without an extension, a device, a FIFO
//! and `-` are taken as they are.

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
    /// The extension a path must have, if it has one: `png`, `svg`.
    format: Option<&'static str>,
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
        Target {
            flag,
            destination,
            format: None,
        }
    }

    /// The same target for bytes in the format of `extension` (`png`,
    /// `svg`): [`check`](Self::check) refuses a path to a regular file, or
    /// to none yet, whose extension is another.
    pub fn with_format(self, extension: &'static str) -> Target {
        Target {
            format: Some(extension),
            ..self
        }
    }

    /// A usage error if the path's extension is not the format's.
    fn check_format(&self, path: &Path) -> Result<(), CliError> {
        let (Some(format), Some(extension)) = (self.format, path.extension()) else {
            return Ok(());
        };
        match fs::metadata(path) {
            Ok(meta) if !meta.is_file() => return Ok(()),
            _ => {}
        }
        if extension.to_string_lossy().eq_ignore_ascii_case(format) {
            return Ok(());
        }
        Err(CliError::usage(format!(
            "{} {}: the output is {}, so its name must end in .{format} (or use - for standard output)",
            self.flag,
            path.display(),
            format.to_uppercase()
        )))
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
    /// be written: an extension that is not the format's (status 2), a
    /// folder, a regular file the writer may not write ([`writable`]), or a
    /// regular file's folder where the temporary file cannot be created (it
    /// is created and removed, and nothing is left behind). Standard
    /// output, devices and FIFOs are not tried: a FIFO's open would wait
    /// for a reader.
    pub fn check(&self) -> Result<(), CliError> {
        let Destination::Path(path) = &self.destination else {
            return Ok(());
        };
        self.check_format(path)?;
        let result = match fs::metadata(path) {
            Ok(meta) if meta.is_dir() => Err(is_a_folder()),
            Ok(meta) if !meta.is_file() => Ok(()),
            found => found
                .ok()
                .map_or(Ok(()), |meta| writable(&final_path(path), &meta))
                .and_then(|()| temporary_for(path))
                .and_then(|temporary| {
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

/// Whether the writer may replace the regular file `path` (of `meta`): not
/// if it is marked read-only (no write bit in its mode: root would be let
/// through by the operating system), nor if the operating system will not
/// open it for writing. The open neither truncates nor changes the file.
fn writable(path: &Path, meta: &fs::Metadata) -> io::Result<()> {
    if let Some(mark) = platform::read_only(meta) {
        return Err(io::Error::new(
            io::ErrorKind::PermissionDenied,
            format!("a read-only file ({mark}): make it writable to replace it"),
        ));
    }
    OpenOptions::new().write(true).open(path).map(drop)
}

/// What a write keeps of the file it replaces, by platform.
#[cfg(unix)]
mod platform {
    use std::fs::{self, File, OpenOptions};
    use std::io;
    use std::os::unix::fs::{MetadataExt, OpenOptionsExt, PermissionsExt};

    /// `mode 444` when the mode has no write bit at all.
    pub fn read_only(meta: &fs::Metadata) -> Option<String> {
        let mode = meta.permissions().mode() & 0o7777;
        (mode & 0o222 == 0).then(|| format!("mode {mode:o}"))
    }

    /// Makes the temporary file private (600) until it has the mode of the
    /// file it replaces.
    pub fn private(options: &mut OpenOptions) -> &mut OpenOptions {
        options.mode(0o600)
    }

    /// Gives the new file `file` what the file it replaces had (`old`): its
    /// owner and group where the writer may set them (root; others keep
    /// their own), then its permission bits, set after the owner, since a
    /// change of owner clears the set-user-ID bit.
    pub fn keep(file: &File, old: &fs::Metadata) -> io::Result<()> {
        let new = file.metadata()?;
        if (new.uid(), new.gid()) != (old.uid(), old.gid()) {
            // Only root may give a file away; anyone else's new file stays
            // their own, as an editor's does.
            let _ = std::os::unix::fs::fchown(file, Some(old.uid()), Some(old.gid()));
        }
        file.set_permissions(fs::Permissions::from_mode(
            old.permissions().mode() & 0o7777,
        ))
    }
}

/// What a write keeps of the file it replaces, by platform.
#[cfg(not(unix))]
mod platform {
    use std::fs::{self, File, OpenOptions};
    use std::io;

    /// `read-only` when the file is marked so.
    pub fn read_only(meta: &fs::Metadata) -> Option<String> {
        meta.permissions().readonly().then(|| "read-only".into())
    }

    /// The temporary file as it is made.
    pub fn private(options: &mut OpenOptions) -> &mut OpenOptions {
        options
    }

    /// Gives the new file the permissions of the one it replaces.
    pub fn keep(file: &File, old: &fs::Metadata) -> io::Result<()> {
        file.set_permissions(old.permissions())
    }
}

/// Writes, flushes to the disk and renames; on any failure removes the
/// temporary file. Over an existing regular file the new one keeps its
/// mode ([`platform::keep`]) and is private (600) until then.
fn write_through_temporary(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let temporary = temporary_for(path)?;
    let target = final_path(path);
    let old = match fs::metadata(&target) {
        Ok(meta) if meta.is_file() => Some(meta),
        _ => None,
    };
    if let Some(meta) = &old {
        writable(&target, meta)?;
    }
    let created = match &old {
        Some(_) => {
            platform::private(OpenOptions::new().write(true).create_new(true)).open(&temporary)
        }
        None => create_new(&temporary),
    };
    let result = created
        .and_then(|mut file| {
            file.write_all(bytes)?;
            if let Some(meta) = &old {
                platform::keep(&file, meta)?;
            }
            // A full disk may only say so when the data reaches it.
            file.sync_all()
        })
        .and_then(|()| fs::rename(&temporary, &target));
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
