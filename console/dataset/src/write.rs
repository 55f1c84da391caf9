//! Writing a dataset: a new file's header appears atomically, then one whole row per write so
//! that a killed collection leaves only complete rows (plus, at worst, one partial line that
//! the reader ignores and the next append cuts off).

use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

use super::format::{META_PREFIX, SESSION_PREFIX};
use super::{load, DatasetError, Meta, Session, Transition, COLUMNS, MAGIC};

/// An open dataset, positioned for appending rows.
#[derive(Debug)]
pub struct DatasetWriter {
    path: PathBuf,
    file: File,
    rows: usize,
}

impl DatasetWriter {
    /// Create a new file; refuses to overwrite one that exists.
    pub fn create(path: &Path, meta: &Meta, session: &Session) -> Result<Self, DatasetError> {
        if path.exists() {
            return Err(DatasetError::Exists { path: path.to_path_buf() });
        }
        let header = format!("{MAGIC}\n{META_PREFIX}{}\n{COLUMNS}\n", json(meta));
        write_whole(path, header.as_bytes()).map_err(DatasetError::io(path))?;
        Self::open_for_rows(path, session, 0)
    }

    /// Open an existing file to add a session; its settings must match `meta`. A truncated
    /// last line (from a killed run) is cut off first so the new rows start on a fresh line.
    /// Returns the writer and any warnings from reading the existing file.
    pub fn append(
        path: &Path,
        meta: &Meta,
        session: &Session,
    ) -> Result<(Self, Vec<String>), DatasetError> {
        let existing = load(path)?;
        if let Some(why) = existing.meta.incompatibility(meta) {
            return Err(DatasetError::Incompatible { path: path.to_path_buf(), why });
        }
        let file = OpenOptions::new().write(true).open(path).map_err(DatasetError::io(path))?;
        file.set_len(existing.complete_len).map_err(DatasetError::io(path))?;
        drop(file);
        let w = Self::open_for_rows(path, session, existing.rows.len())?;
        Ok((w, existing.warnings))
    }

    fn open_for_rows(path: &Path, session: &Session, rows: usize) -> Result<Self, DatasetError> {
        let mut file =
            OpenOptions::new().append(true).open(path).map_err(DatasetError::io(path))?;
        file.write_all(format!("{SESSION_PREFIX}{}\n", json(session)).as_bytes())
            .map_err(DatasetError::io(path))?;
        Ok(Self { path: path.to_path_buf(), file, rows })
    }

    /// Append one row (a single write of the whole line).
    pub fn push(&mut self, t: &Transition) -> Result<(), DatasetError> {
        self.file.write_all(t.to_line().as_bytes()).map_err(DatasetError::io(&self.path))?;
        self.rows += 1;
        Ok(())
    }

    /// Rows in the file, including earlier sessions.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Flush to disk (called at the end; rows are already in the OS after each `push`).
    pub fn finish(self) -> Result<usize, DatasetError> {
        self.file.sync_all().map_err(DatasetError::io(&self.path))?;
        Ok(self.rows)
    }
}

fn json<T: serde::Serialize>(v: &T) -> String {
    // Serialising these plain structs cannot fail; fall back to null rather than panic.
    serde_json::to_string(v).unwrap_or_else(|_| "null".into())
}

/// Write `bytes` to `path` as a whole or not at all: a synced temp file beside it, renamed
/// over it, so a killed run never leaves a header without its columns.
fn write_whole(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let mut tmp = tempfile::NamedTempFile::new_in(dir)?;
    tmp.write_all(bytes)?;
    tmp.as_file().sync_all()?;
    tmp.persist(path).map(drop).map_err(|e| e.error)
}
