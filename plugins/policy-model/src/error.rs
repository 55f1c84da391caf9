//! The plugin's error type; it reaches the host as a message.

use murmur_policy_api::PluginError;

/// Everything that can go wrong inside the model plugin.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// The `[model]` config is malformed or out of range.
    #[error("{0}")]
    Config(String),
    /// Input buffers do not match the model's dimensions.
    #[error("{0}")]
    Shape(String),
    /// A checkpoint cannot be written or read.
    #[error("{0}")]
    Checkpoint(String),
    /// The objective plugin failed.
    #[error("objective: {0}")]
    Objective(String),
    /// A tensor operation failed.
    #[error("tensor operation: {0}")]
    Candle(#[from] candle_core::Error),
}

impl From<ModelError> for PluginError {
    fn from(e: ModelError) -> Self {
        PluginError(e.to_string())
    }
}
