//! A fine-tuned model directory: the source model's files (config, tokenizer, pooling and
//! sentence-transformers settings) copied unchanged, `model.safetensors` with the tuned
//! weights, and `tuning.json` (the source model, the settings and the training report). It
//! is an ordinary sentence-transformers directory, so the encoder (and sentence-transformers
//! itself) loads it; its model id is a new content hash, so no cache mixes it with the source.

use std::collections::HashMap;
use std::path::Path;

use candle_core::Tensor;
use serde::Serialize;

use super::TuneConfig;
use crate::error::EncoderError;
use crate::files::{self, ModelFiles};
use crate::probe_net::io::{io_err, save_weights_and_meta};

/// What the tuning was (not part of the model's identity).
pub const TUNING: &str = "tuning.json";

/// Files some tokenizers ship beside `tokenizer.json`; copied when present.
const OPTIONAL: [&str; 3] = ["tokenizer_config.json", "special_tokens_map.json", "vocab.txt"];

#[derive(Serialize)]
struct Meta<'a> {
    format: u32,
    source_model_id: &'a str,
    source_dir: String,
    config: &'a TuneConfig,
    report: serde_json::Value,
}

/// Write the tuned model into `dir` (created): `source`'s files, then `tensors` and the
/// description.
pub fn save(
    source: &ModelFiles,
    source_model_id: &str,
    tensors: &HashMap<String, Tensor>,
    cfg: &TuneConfig,
    report: serde_json::Value,
    dir: &Path,
) -> Result<(), EncoderError> {
    let copied = files::identity_files(source)
        .into_iter()
        .filter(|f| f != files::WEIGHTS)
        .chain(OPTIONAL.iter().map(|s| s.to_string()).filter(|f| source.dir.join(f).is_file()));
    for rel in copied {
        let (from, to) = (source.dir.join(&rel), dir.join(&rel));
        if let Some(parent) = to.parent() {
            std::fs::create_dir_all(parent).map_err(|e| io_err(parent, "cannot create", e))?;
        }
        std::fs::copy(&from, &to).map_err(|e| io_err(&to, "cannot copy the model's file", e))?;
    }
    let meta = Meta {
        format: 1,
        source_model_id,
        source_dir: source.dir.display().to_string(),
        config: cfg,
        report,
    };
    let json = serde_json::to_string_pretty(&meta)
        .map_err(|e| io_err(&dir.join(TUNING), "cannot encode", e))?;
    save_weights_and_meta(dir, (files::WEIGHTS, tensors), (TUNING, &json))
}
