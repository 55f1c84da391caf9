//! What can go wrong training, saving, loading or asking the goal probe.

use std::path::PathBuf;

use crate::embedding::EmbedError;

/// A probe operation failed.
#[derive(Debug, thiserror::Error)]
pub enum ProbeError {
    /// Embedding the sentences failed.
    #[error(transparent)]
    Embed(#[from] EmbedError),
    /// The encoder plugin's probe entries failed (message from the plugin).
    #[error("{0}")]
    Plugin(String),
    /// No trained probe where one was expected.
    #[error("no trained goal probe in {}: run `murmur probe` (it saves one there)", dir.display())]
    NotTrained {
        /// Where it was looked for.
        dir: PathBuf,
    },
    /// The saved probe is unreadable or inconsistent.
    #[error("goal probe {}: {msg}", path.display())]
    Saved {
        /// The file or directory.
        path: PathBuf,
        /// What is wrong.
        msg: String,
    },
    /// The probe was trained on another encoder's vectors.
    #[error("the goal probe in {} was trained on vectors of encoder key {trained}, but the encoder \
             in use has key {current}: run `murmur probe` with this model", dir.display())]
    OtherEncoder {
        /// The probe directory.
        dir: PathBuf,
        /// Key it was trained with.
        trained: String,
        /// Key of the encoder now.
        current: String,
    },
    /// Bad arguments (empty data, no seeds, ...).
    #[error("probe: {0}")]
    Invalid(String),
}

impl ProbeError {
    pub(crate) fn plugin(e: impl std::fmt::Display) -> Self {
        Self::Plugin(e.to_string())
    }
}
