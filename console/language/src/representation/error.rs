//! What can go wrong configuring, fitting, saving, loading or applying a representation.

use std::path::PathBuf;

use crate::embedding::EmbedError;
use crate::probe::ProbeError;

/// A representation-stage operation failed.
#[derive(Debug, thiserror::Error)]
pub enum RepresentationError {
    /// A setting is wrong (says which and what is allowed).
    #[error("representation: {0}")]
    Config(String),
    /// Vectors of the wrong width.
    #[error("representation: vectors of width {expected} expected, got {got} floats (not a multiple, or another encoder's width)")]
    Dim {
        /// Expected width.
        expected: usize,
        /// What was passed.
        got: usize,
    },
    /// A saved stage is missing, unreadable or inconsistent.
    #[error("representation file {}: {msg}", path.display())]
    File {
        /// The file.
        path: PathBuf,
        /// What is wrong and what to do.
        msg: String,
    },
    /// Embedding failed.
    #[error(transparent)]
    Embed(#[from] EmbedError),
    /// The goal decoder failed.
    #[error(transparent)]
    Probe(#[from] ProbeError),
}
