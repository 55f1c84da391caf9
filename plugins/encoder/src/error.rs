//! Why a model directory could not be loaded or a batch not encoded. Every message names the
//! file and says what was expected.

use std::path::PathBuf;

use murmur_policy_api::PluginError;

/// What the encoder plugin reports.
#[derive(Debug, thiserror::Error)]
pub enum EncoderError {
    /// A required file is absent.
    #[error("{}: missing ({what}); a sentence-transformers model directory holds config.json, \
             tokenizer.json, model.safetensors, sentence_bert_config.json and 1_Pooling/config.json",
            path.display())]
    Missing {
        /// The file looked for.
        path: PathBuf,
        /// What it should hold.
        what: &'static str,
    },
    /// A file is present but unusable.
    #[error("{}: {msg}", path.display())]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        msg: String,
    },
    /// `config.json` names a model family this plugin does not run.
    #[error("{}: unsupported architecture: model_type `{model_type}`; the `bert` encoder runs \
             BERT-family models (model_type \"bert\", e.g. MiniLM, GTE, BGE, E5)", path.display())]
    Unsupported {
        /// The config file.
        path: PathBuf,
        /// What it says.
        model_type: String,
    },
    /// The plugin's own TOML config is wrong.
    #[error("encoder config: {0}")]
    Config(String),
    /// Tokenization failed.
    #[error("tokenizer: {0}")]
    Tokenize(String),
    /// A tensor operation failed.
    #[error("encoder: {0}")]
    Tensor(#[from] candle_core::Error),
}

impl From<murmur_encoder_config::ConfigError> for EncoderError {
    fn from(e: murmur_encoder_config::ConfigError) -> Self {
        EncoderError::Config(e.0)
    }
}

impl From<EncoderError> for PluginError {
    fn from(e: EncoderError) -> Self {
        PluginError(e.to_string())
    }
}
