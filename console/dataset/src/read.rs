//! Loading a dataset: header checks, row parsing, truncated-tail detection and the content hash.

use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};

use super::format::{META_PREFIX, SESSION_PREFIX};
use super::{DatasetError, Meta, Session, Transition, COLUMNS, MAGIC};

/// A loaded dataset.
#[derive(Debug, Clone)]
pub struct Dataset {
    /// Where it was read from.
    pub path: PathBuf,
    /// Shared settings.
    pub meta: Meta,
    /// Every collection run recorded in it.
    pub sessions: Vec<Session>,
    /// The transitions, in file order.
    pub rows: Vec<Transition>,
    /// SHA-256 (hex) of the complete lines of the file: identifies the data a model saw.
    pub hash: String,
    /// Byte length of the complete lines (a truncated tail starts here).
    pub complete_len: u64,
    /// Problems that were tolerated (a truncated last line), for the caller to show.
    pub warnings: Vec<String>,
}

/// Read and check a dataset file.
pub fn load(path: &Path) -> Result<Dataset, DatasetError> {
    let bytes = std::fs::read(path).map_err(DatasetError::io(path))?;
    let complete_len = bytes.iter().rposition(|b| *b == b'\n').map_or(0, |i| i + 1);
    let mut warnings = Vec::new();
    if complete_len < bytes.len() {
        let line_no = bytes[..complete_len].iter().filter(|b| **b == b'\n').count() + 1;
        warnings.push(format!(
            "dataset {}: line {line_no} is incomplete (the collection was probably interrupted); ignoring it",
            path.display()
        ));
    }
    let text = std::str::from_utf8(&bytes[..complete_len]).map_err(|e| {
        DatasetError::NotDataset { path: path.to_path_buf(), why: format!("not UTF-8 text ({e})") }
    })?;
    let (meta, sessions, rows) = parse(path, text)?;
    if rows.is_empty() {
        return Err(DatasetError::Empty { path: path.to_path_buf() });
    }
    let hash = hex(&Sha256::digest(&bytes[..complete_len]));
    Ok(Dataset {
        path: path.to_path_buf(),
        meta,
        sessions,
        rows,
        hash,
        complete_len: complete_len as u64,
        warnings,
    })
}

type Parsed = (Meta, Vec<Session>, Vec<Transition>);

/// Check the text of a dataset file (`path` names it in errors): its header, sessions and
/// rows, as [`load`] does.
pub fn parse_text(path: &Path, text: &str) -> Result<Parsed, DatasetError> {
    parse(path, text)
}

fn parse(path: &Path, text: &str) -> Result<Parsed, DatasetError> {
    let not = |why: String| DatasetError::NotDataset { path: path.to_path_buf(), why };
    let mut lines = text.lines();
    match lines.next() {
        Some(MAGIC) => {}
        Some(other) => return Err(not(format!("line 1 is {:?}, expected {MAGIC:?}", clip(other)))),
        None => return Err(not("the file is empty".into())),
    }
    let meta_line = lines.next().ok_or_else(|| not("no metadata line (line 2)".into()))?;
    let meta_json = meta_line
        .strip_prefix(META_PREFIX)
        .ok_or_else(|| not(format!("line 2 should start with {META_PREFIX:?}")))?;
    let meta: Meta =
        serde_json::from_str(meta_json).map_err(|e| not(format!("line 2 metadata: {e}")))?;
    if meta.format_version != super::FORMAT_VERSION {
        return Err(not(format!(
            "format version {} (this build reads {})",
            meta.format_version,
            super::FORMAT_VERSION
        )));
    }
    super::format::check_meta(&meta).map_err(|e| not(format!("line 2 metadata: {e}")))?;
    if lines.next() != Some(COLUMNS) {
        return Err(not(format!("line 3 should be the column header {COLUMNS:?}")));
    }
    let mut sessions = Vec::new();
    let mut rows = Vec::new();
    for (i, line) in lines.enumerate() {
        let line_no = i + 4;
        let bad = |why: String| DatasetError::Line { path: path.to_path_buf(), line: line_no, why };
        if let Some(json) = line.strip_prefix(SESSION_PREFIX) {
            sessions
                .push(serde_json::from_str(json).map_err(|e| bad(format!("session line: {e}")))?);
        } else if line.starts_with('#') || line.trim().is_empty() {
            continue;
        } else {
            rows.push(Transition::parse(line).map_err(bad)?);
        }
    }
    Ok((meta, sessions, rows))
}

fn clip(s: &str) -> String {
    s.chars().take(60).collect()
}

/// Lower-case hex of `bytes`.
pub(crate) fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}
