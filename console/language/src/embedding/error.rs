//! What can go wrong between a sentence and its vector.

use std::path::PathBuf;

/// An embedding could not be produced.
#[derive(Debug, thiserror::Error)]
pub enum EmbedError {
    /// The model directory is missing.
    #[error("model directory {}: {hint}", dir.display())]
    ModelDir {
        /// The directory looked for.
        dir: PathBuf,
        /// What to do.
        hint: String,
    },
    /// The encoder plugin is not on the plugin path or refused to load.
    #[error("encoder plugin: {0}")]
    Plugin(String),
    /// The encoder's description is not what the contract promises.
    #[error("encoder plugin `{plugin}` describes itself badly: {msg}")]
    Describe {
        /// Plugin name.
        plugin: String,
        /// What is missing.
        msg: String,
    },
    /// Encoding failed inside the plugin.
    #[error("{0}")]
    Encode(String),
}
