//! The files of a sentence-transformers model directory: which ones must be there and what
//! each contributes (architecture, pooling, sequence length).

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::bert_config::BertConfig;

use crate::error::EncoderError;
use crate::pooling::{PoolTokens, Pooling};

/// The weights.
pub const WEIGHTS: &str = "model.safetensors";
/// The transformer config.
pub const CONFIG: &str = "config.json";
/// The tokenizer.
pub const TOKENIZER: &str = "tokenizer.json";
/// sentence-transformers' settings (max_seq_length).
pub const SBERT_CONFIG: &str = "sentence_bert_config.json";
/// sentence-transformers' module list (where pooling lives, whether it normalises).
pub const MODULES: &str = "modules.json";
/// The default pooling config location.
pub const DEFAULT_POOLING: &str = "1_Pooling/config.json";

/// What the directory says, checked.
#[derive(Debug, Clone)]
pub struct ModelFiles {
    /// The directory.
    pub dir: PathBuf,
    /// BERT hyperparameters from `config.json`.
    pub bert: BertConfig,
    /// Pooling from the pooling module's config.
    pub pooling: Pooling,
    /// The pooling config's path relative to `dir`.
    pub pooling_file: String,
    /// `max_seq_length` from `sentence_bert_config.json`.
    pub max_seq_length: usize,
    /// Whether modules.json lists a Normalize module (true when there is no modules.json).
    pub normalize: bool,
}

/// Every file whose content defines the model, relative to the directory (for the model id).
pub fn identity_files(files: &ModelFiles) -> Vec<String> {
    let mut v = vec![
        CONFIG.to_string(),
        TOKENIZER.to_string(),
        WEIGHTS.to_string(),
        SBERT_CONFIG.to_string(),
    ];
    v.push(files.pooling_file.clone());
    if files.dir.join(MODULES).is_file() {
        v.push(MODULES.to_string());
    }
    v
}

/// A required file's path, or a `Missing` error saying what it holds.
pub fn require(dir: &Path, name: &str, what: &'static str) -> Result<PathBuf, EncoderError> {
    let p = dir.join(name);
    if p.is_file() {
        Ok(p)
    } else {
        Err(EncoderError::Missing { path: p, what })
    }
}

fn read_json(path: &Path) -> Result<serde_json::Value, EncoderError> {
    let text = std::fs::read_to_string(path).map_err(|e| EncoderError::Corrupt {
        path: path.to_path_buf(),
        msg: format!("cannot read: {e}"),
    })?;
    serde_json::from_str(&text).map_err(|e| EncoderError::Corrupt {
        path: path.to_path_buf(),
        msg: format!("not valid JSON: {e}"),
    })
}

/// Deserialize with the error saying what the file should look like.
fn parse_as<T: serde::de::DeserializeOwned>(
    path: &Path,
    v: serde_json::Value,
    expected: &str,
) -> Result<T, EncoderError> {
    serde_json::from_value(v).map_err(|e| EncoderError::Corrupt {
        path: path.to_path_buf(),
        msg: format!("{e} (expected {expected})"),
    })
}

impl ModelFiles {
    /// Read and check the directory's configs (not the weights or tokenizer: they are
    /// loaded by the encoder, which reports their errors with the file name too).
    pub fn read(dir: &Path) -> Result<Self, EncoderError> {
        if !dir.is_dir() {
            return Err(EncoderError::Missing {
                path: dir.to_path_buf(),
                what: "the model directory",
            });
        }
        let bert = read_bert_config(&require(dir, CONFIG, "the transformer's architecture")?)?;
        require(dir, TOKENIZER, "the tokenizer")?;
        require(dir, WEIGHTS, "the weights; only safetensors weights are supported")?;
        let (pooling_file, normalize) = read_modules(dir)?;
        let pooling_path = require(dir, &pooling_file, "the pooling settings")?;
        let pooling = Pooling::from_config(&pooling_path, &read_json(&pooling_path)?)?;
        let sbert_path = require(dir, SBERT_CONFIG, "max_seq_length")?;
        let sbert: SbertConfig =
            parse_as(&sbert_path, read_json(&sbert_path)?, "{\"max_seq_length\": <tokens>}")?;
        if sbert.max_seq_length == 0 {
            return Err(EncoderError::Corrupt {
                path: sbert_path,
                msg: "max_seq_length must be positive".into(),
            });
        }
        Ok(Self {
            dir: dir.to_path_buf(),
            bert,
            pooling,
            pooling_file,
            max_seq_length: sbert.max_seq_length,
            normalize,
        })
    }
}

#[derive(Deserialize)]
struct SbertConfig {
    max_seq_length: usize,
}

/// `config.json`: must be a BERT; then its hyperparameters.
fn read_bert_config(path: &Path) -> Result<BertConfig, EncoderError> {
    let v = read_json(path)?;
    let model_type = v.get("model_type").and_then(|m| m.as_str()).unwrap_or("").to_string();
    if model_type != "bert" {
        let model_type =
            if model_type.is_empty() { "(none given)".to_string() } else { model_type };
        return Err(EncoderError::Unsupported { path: path.to_path_buf(), model_type });
    }
    parse_as(path, v, "a BERT config.json with hidden_act gelu, gelu_approximate or relu")
}

/// From `modules.json`: the pooling module's config path and whether a Normalize module
/// follows. Without modules.json: `1_Pooling/config.json`, normalised.
fn read_modules(dir: &Path) -> Result<(String, bool), EncoderError> {
    let path = dir.join(MODULES);
    if !path.is_file() {
        return Ok((DEFAULT_POOLING.to_string(), true));
    }
    let modules: Vec<Module> =
        parse_as(&path, read_json(&path)?, "a list of {\"path\", \"type\"} modules")?;
    let find = |suffix: &str| modules.iter().find(|m| m.kind.ends_with(suffix));
    let pooling = find(".Pooling").ok_or_else(|| EncoderError::Corrupt {
        path: path.clone(),
        msg: "lists no sentence_transformers.models.Pooling module".into(),
    })?;
    let file = if pooling.path.is_empty() {
        "config.json".to_string()
    } else {
        format!("{}/config.json", pooling.path)
    };
    Ok((file, find(".Normalize").is_some()))
}

#[derive(Deserialize)]
struct Module {
    path: String,
    #[serde(rename = "type")]
    kind: String,
}
