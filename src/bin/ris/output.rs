//! Writing output files whole or not at all.

use std::fs;
use std::path::Path;

/// Writes `contents` to `path` through a temporary file in the same folder
/// and a rename, so that a failure never leaves a partial file at `path`.
pub fn write_whole(path: &Path, contents: &[u8]) -> Result<(), String> {
    let name = path
        .file_name()
        .ok_or_else(|| format!("--out {}: not a file path", path.display()))?;
    let mut temporary = path.to_path_buf();
    temporary.set_file_name(format!(".{}.partial", name.to_string_lossy()));
    let result = fs::write(&temporary, contents).and_then(|()| fs::rename(&temporary, path));
    if let Err(err) = result {
        let _ = fs::remove_file(&temporary);
        return Err(format!("--out {}: {err}", path.display()));
    }
    Ok(())
}
