//! A pool directory: `pool.safetensors` (weights) and `pool.json` (widths, the token
//! features it was trained on, its config and training report), written like the probe's
//! pair (`probe_net::io::save_weights_and_meta`).

use std::path::Path;

use candle_core::Device;
use rand::SeedableRng;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::{AttentionPool, PoolConfig};
use crate::config::LayerMix;
use crate::error::EncoderError;
use crate::model_id::hex;
use crate::probe_net::io::{io_err, save_weights_and_meta};

/// Weights file.
pub const WEIGHTS: &str = "pool.safetensors";
/// Metadata file.
pub const META: &str = "pool.json";

/// Which token states a pool scores: an encoder must produce the same to use it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoolFeatures {
    /// The model's content hash.
    pub model_id: String,
    /// Pooled layers (empty: the last).
    pub layers: Vec<usize>,
    /// How they combine.
    pub layer_mix: LayerMix,
    /// Whether vectors are L2-normalised.
    pub normalize: bool,
    /// Whether layer 0 carries the position embeddings (not written when true, so pools
    /// fitted before the setting existed keep their hashes).
    #[serde(default = "crate::config::yes", skip_serializing_if = "crate::config::is_true")]
    pub positions: bool,
}

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Meta {
    format: u32,
    in_dim: usize,
    features: PoolFeatures,
    config: PoolConfig,
    report: serde_json::Value,
    /// The token ids of its fitted sentences (with `unseen_weight` below 1; absent otherwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    vocabulary: Option<Vec<u32>>,
}

/// Save `pool` into `dir`; `report` is the training report kept beside it.
pub fn save(
    pool: &AttentionPool,
    cfg: &PoolConfig,
    features: &PoolFeatures,
    report: serde_json::Value,
    dir: &Path,
) -> Result<(), EncoderError> {
    let meta = Meta {
        format: 1,
        in_dim: pool.in_dim(),
        features: features.clone(),
        config: cfg.clone(),
        report,
        vocabulary: pool.vocabulary().map(<[u32]>::to_vec),
    };
    let json = serde_json::to_string_pretty(&meta)
        .map_err(|e| io_err(&dir.join(META), "cannot encode", e))?;
    save_weights_and_meta(dir, (WEIGHTS, &pool.state()?), (META, &json))
}

/// Load the pool in `dir` for an encoder producing `features`; returns it and a content
/// hash of both files (part of the encoder's embedding key). A pool trained on other token
/// features is refused, naming both.
pub fn load(
    dir: &Path,
    features: &PoolFeatures,
    dev: &Device,
) -> Result<(AttentionPool, String), EncoderError> {
    let (w, m) = (dir.join(WEIGHTS), dir.join(META));
    for (p, what) in
        [(&m, "the attention pool's description"), (&w, "the attention pool's weights")]
    {
        if !p.is_file() {
            return Err(EncoderError::Corrupt {
                path: p.clone(),
                msg: format!(
                    "missing ({what}): attention_pool must name a directory that fitting a pool wrote"
                ),
            });
        }
    }
    let text = std::fs::read(&m).map_err(|e| io_err(&m, "cannot read", e))?;
    let meta: Meta = serde_json::from_slice(&text)
        .map_err(|e| io_err(&m, "not an attention pool description", e))?;
    if meta.format != 1 {
        return Err(io_err(&m, "unsupported format", meta.format));
    }
    if &meta.features != features {
        return Err(io_err(
            &m,
            "trained on other token states",
            format!(
                "{:?}; this encoder gives {:?}: use the encoder settings it was fitted with, or fit it again",
                meta.features, features
            ),
        ));
    }
    let bytes = std::fs::read(&w).map_err(|e| io_err(&w, "cannot read", e))?;
    let tensors = candle_core::safetensors::load_buffer(&bytes, dev)
        .map_err(|e| io_err(&w, "not a safetensors file", e))?;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    let mut pool = AttentionPool::init(meta.in_dim, meta.config.hidden, &mut rng, dev)?
        .configured(&meta.config);
    pool.set_from(&tensors).map_err(|e| io_err(&w, "does not match pool.json", e))?;
    let pool = with_vocabulary(pool, &meta, &m)?;
    // Weights and what they mean, not the report (its wall time differs between refits).
    let what = serde_json::to_string(&(meta.in_dim, &meta.features, &meta.config))
        .map_err(|e| io_err(&m, "cannot encode", e))?;
    let mut h = Sha256::new();
    h.update(&bytes);
    h.update(what.as_bytes());
    // Only when there is one, so pools without keep their hashes.
    for id in pool.vocabulary().unwrap_or_default() {
        h.update(id.to_le_bytes());
    }
    Ok((pool, hex(&h.finalize())))
}

/// `pool` with the saved vocabulary, which must be there exactly when its config weighs
/// unseen tokens differently.
fn with_vocabulary(
    pool: AttentionPool,
    meta: &Meta,
    path: &Path,
) -> Result<AttentionPool, EncoderError> {
    match (meta.config.unseen_weight < 1.0, &meta.vocabulary) {
        (true, Some(ids)) => Ok(pool.with_vocabulary([ids])),
        (false, None) => Ok(pool),
        (true, None) => Err(io_err(
            path,
            "has no vocabulary",
            "its config weighs unseen tokens differently (unseen_weight below 1), so it must \
             list the ids it was fitted on: fit it again",
        )),
        (false, Some(_)) => Err(io_err(
            path,
            "lists a vocabulary",
            "but its config reads every token alike: fit it again",
        )),
    }
}
