//! Writing output files whole or not at all.

use std::fs;
use std::path::Path;

use serde::Serialize;

/// Prints `report` as one line of JSON: the `--json` output of every
/// subcommand.
pub fn print_json(report: &impl Serialize) -> Result<(), String> {
    println!(
        "{}",
        serde_json::to_string(report).map_err(|e| e.to_string())?
    );
    Ok(())
}

/// Fails now, rather than after a long run, if `path` cannot be written:
/// creates and removes the temporary file that [`write_whole`] would use,
/// and leaves nothing behind.
pub fn check_writable(path: &Path) -> Result<(), String> {
    let temporary = temporary_for(path)?;
    fs::write(&temporary, b"").map_err(|err| format!("--out {}: {err}", path.display()))?;
    let _ = fs::remove_file(&temporary);
    Ok(())
}

/// The temporary file beside `path`.
fn temporary_for(path: &Path) -> Result<std::path::PathBuf, String> {
    let name = path
        .file_name()
        .ok_or_else(|| format!("--out {}: not a file path", path.display()))?;
    let mut temporary = path.to_path_buf();
    temporary.set_file_name(format!(".{}.partial", name.to_string_lossy()));
    Ok(temporary)
}

/// Writes `contents` to `path` through a temporary file in the same folder
/// and a rename, so that a failure never leaves a partial file at `path`.
pub fn write_whole(path: &Path, contents: &[u8]) -> Result<(), String> {
    let temporary = temporary_for(path)?;
    let result = fs::write(&temporary, contents).and_then(|()| fs::rename(&temporary, path));
    if let Err(err) = result {
        let _ = fs::remove_file(&temporary);
        return Err(format!("--out {}: {err}", path.display()));
    }
    Ok(())
}
