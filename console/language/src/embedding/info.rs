//! What an encoder plugin says about itself (`describe()`), checked.

use murmur_policy_api::host::EncoderInstance;
use serde_json::Value;

use super::EmbedError;

/// The parsed description of a loaded encoder.
#[derive(Debug, Clone)]
pub struct EncoderInfo {
    /// Content hash of the model's weights and config files.
    pub model_id: String,
    /// What the cache is keyed by: the model id, plus the representation settings when the
    /// plugin reports any (`embedding_key`), so a different pooling never reads stale vectors.
    pub cache_key: String,
    /// Vector width.
    pub dim: usize,
    /// Tokens kept per sentence (longer input is truncated), when the plugin reports it.
    pub max_seq_length: Option<usize>,
    /// The full description, verbatim.
    pub json: String,
}

impl EncoderInfo {
    /// Ask `encoder` and check the fields the contract promises.
    pub fn from_instance(encoder: &EncoderInstance, plugin: &str) -> Result<Self, EmbedError> {
        let bad = |msg: String| EmbedError::Describe { plugin: plugin.to_string(), msg };
        let json = encoder.describe().map_err(|e| EmbedError::Encode(e.to_string()))?;
        let v: Value =
            serde_json::from_str(&json).map_err(|e| bad(format!("not JSON ({e}): {json}")))?;
        let model_id = v
            .get("model_id")
            .and_then(Value::as_str)
            .filter(|s| !s.is_empty())
            .ok_or_else(|| bad(format!("no `model_id` string in {json}")))?
            .to_string();
        let dim = v.get("dim").and_then(Value::as_u64).map(|d| d as usize);
        if dim != Some(encoder.dim()) || encoder.dim() == 0 {
            return Err(bad(format!(
                "`dim` {dim:?} disagrees with the plugin's width {}",
                encoder.dim()
            )));
        }
        let cache_key =
            v.get("embedding_key").and_then(Value::as_str).unwrap_or(&model_id).to_string();
        let max_seq_length = v.get("max_seq_length").and_then(Value::as_u64).map(|m| m as usize);
        Ok(Self { model_id, cache_key, dim: encoder.dim(), max_seq_length, json })
    }
}
