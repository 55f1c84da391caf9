//! The encoder plugin's own settings (the TOML string the host passes to `create`). Every
//! key is optional; the defaults come from the model directory.

use serde::Deserialize;

use crate::error::EncoderError;
use crate::pooling::Pooling;

/// `[encoder]` settings.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EncoderConfig {
    /// Override the model's pooling (`mean`, `cls`, `max`, `mean_sqrt_len`).
    pub pooling: Option<Pooling>,
    /// Override sentence_bert_config.json's `max_seq_length` (tokens, including [CLS]/[SEP]).
    pub max_seq_length: Option<usize>,
    /// L2-normalise vectors (default: whether modules.json has a Normalize module).
    pub normalize: Option<bool>,
    /// Sentences per forward pass (default 32); larger inputs are split.
    pub batch_size: Option<usize>,
    /// 1 (default): every forward pass on one thread; 0: small passes on one thread,
    /// batches on all cores. One thread was faster for both on a busy 2-core machine
    /// (docs/encoder.md, Benchmark).
    pub threads: Option<usize>,
}

impl EncoderConfig {
    /// Parse the host's TOML (empty = defaults).
    pub fn parse(text: &str) -> Result<Self, EncoderError> {
        let cfg: Self = toml::from_str(text).map_err(|e| EncoderError::Config(e.to_string()))?;
        if cfg.batch_size == Some(0) || cfg.max_seq_length == Some(0) {
            return Err(EncoderError::Config(
                "batch_size and max_seq_length must be positive".into(),
            ));
        }
        Ok(cfg)
    }
}
