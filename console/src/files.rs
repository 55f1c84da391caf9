//! Atomic file replacement for the pipeline's outputs (checkpoint metadata, metrics rewrites,
//! plots, transition models): readers see the old file or the new one, never a torn one.

use std::io::Write;
use std::path::{Path, PathBuf};

/// A temp name beside `path`, unique to this process.
pub fn temp_beside(path: &Path) -> PathBuf {
    let mut name = std::ffi::OsString::from(".");
    name.push(path.file_name().unwrap_or_default());
    name.push(format!(".tmp-{}", std::process::id()));
    path.with_file_name(name)
}

/// Replace `path` with `bytes` via a synced temp file and a rename.
pub fn replace(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let tmp = temp_beside(path);
    let written = std::fs::File::create(&tmp).and_then(|mut f| {
        f.write_all(bytes)?;
        f.sync_all()
    });
    let result = written.and_then(|()| std::fs::rename(&tmp, path));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// [`replace`] with an error naming the file.
pub fn replace_named(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    replace(path, bytes).map_err(|e| anyhow::anyhow!("writing {}: {e}", path.display()))
}
