//! Why a dataset could not be read or written; every variant names the file.

use std::path::PathBuf;

/// A dataset problem, naming the file (and the line when there is one).
#[derive(Debug, thiserror::Error)]
pub enum DatasetError {
    /// The file could not be read or written.
    #[error("dataset {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The file is not a murmur dataset or its header is damaged.
    #[error("dataset {path}: not a murmur dataset: {why}")]
    NotDataset {
        /// The file.
        path: PathBuf,
        /// What was wrong.
        why: String,
    },
    /// A line in the body could not be parsed.
    #[error("dataset {path}, line {line}: {why} (the file is corrupt; re-collect or delete the bad line)")]
    Line {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What was wrong.
        why: String,
    },
    /// The file holds no complete transition.
    #[error("dataset {path}: no complete transitions in the file")]
    Empty {
        /// The file.
        path: PathBuf,
    },
    /// Appending would mix data recorded under different settings.
    #[error("dataset {path}: cannot append: {why}")]
    Incompatible {
        /// The file.
        path: PathBuf,
        /// Which setting differs.
        why: String,
    },
    /// Creating would overwrite an existing file.
    #[error("dataset {path} already exists (pass --append to add to it, or choose another file)")]
    Exists {
        /// The file.
        path: PathBuf,
    },
}

impl DatasetError {
    pub(crate) fn io(path: &std::path::Path) -> impl FnOnce(std::io::Error) -> Self + '_ {
        move |source| Self::Io { path: path.to_path_buf(), source }
    }
}
