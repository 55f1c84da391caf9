//! `[encoder]`: the settings an encoder is opened with (the TOML string the host passes to
//! `create`). Every key is optional; the defaults come from the model directory. The host
//! writes only the keys it sets.

use serde::{Deserialize, Serialize};

use crate::ConfigError;

/// A pooling mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Pooling {
    /// Mean over the attention-masked tokens.
    Mean,
    /// The first ([CLS]) token's state.
    Cls,
    /// Element-wise max over the masked tokens.
    Max,
    /// Sum over masked tokens divided by sqrt(token count).
    MeanSqrtLen,
}

/// `[encoder]` settings.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EncoderConfig {
    /// Override the model's pooling (`mean`, `cls`, `max`, `mean_sqrt_len`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pooling: Option<Pooling>,
    /// Override sentence_bert_config.json's `max_seq_length` (tokens, including [CLS]/[SEP]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_seq_length: Option<usize>,
    /// L2-normalise vectors (default: whether modules.json has a Normalize module).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normalize: Option<bool>,
    /// Sentences per forward pass (default 32); larger inputs are split.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub batch_size: Option<usize>,
    /// 1 (default): every forward pass on one thread; 0: small passes on one thread,
    /// batches on all cores. One thread was faster for both on a busy 2-core machine
    /// (docs/language.md, Measured).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub threads: Option<usize>,
    /// Pool these layers instead of the last: 0 = the embedding layer's output (the
    /// non-contextual input token embeddings after its LayerNorm), N = after encoder layer N.
    /// Unset: the last layer (the model's own sentence vector).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub layers: Option<Vec<usize>>,
    /// How several `layers` combine: `mean` (default) averages the pooled layer vectors,
    /// `concat` joins them (width = hidden x layers).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub layer_mix: Option<LayerMix>,
    /// `false`: layer 0 without the position embeddings (word and token-type embeddings,
    /// then the embedding LayerNorm), so a word's state is the same wherever it stands in
    /// the sentence. Only with `layers = [0]`: the encoder layers need positions. Default
    /// true (BERT's own embedding output).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub positions: Option<bool>,
    /// A learned attention pooling (a directory `fit_pool` wrote) used instead of
    /// `pooling`, over the same layers. Its token features must match these settings.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub attention_pool: Option<String>,
    /// `true`: a word the pool never saw is read through the words it did see by its
    /// spelling: a closed compound of two as both ("northeast" as "north" "east"), else a
    /// word beginning with one (at least 3 letters and half the word) as it ("northern" as
    /// "north"; `stems`). Needs an `attention_pool` that keeps its vocabulary
    /// (`unseen_weight` below 1). Default false.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stems: Option<bool>,
    /// `true`: a word the tokenizer splits into pieces (so not a word it knows) that is one
    /// edit (a letter replaced, inserted, deleted, or two neighbours swapped) from exactly
    /// one fitted word of at least 4 letters is read as that word ("rigth" as "right";
    /// `typos`); with `stems` too, also one the stems read ("norhteast" as "northeast").
    /// Needs an `attention_pool` that keeps its vocabulary. Default false.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub typos: Option<bool>,
    /// `true`: a single letter the pool never saw, with a word in the table the host keeps
    /// beside the pool (`initials.json`, learned from the catalogue's own abbreviations:
    /// "NE corner" beside "north east corner"), is read as that word ("N wall" as "north
    /// wall"), unless it follows an apostrophe (`initials`). Needs an `attention_pool` that
    /// keeps its vocabulary and has the table. Default false.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initials: Option<bool>,
    /// `true`: a word piece ("##r") counts as one the pool saw only inside a word whose
    /// first token it saw, so a piece a fitted compound taught ("left ##lowe ##r") casts no
    /// vote inside a word the pool never saw ("ct ##r", "ctr"). Needs an `attention_pool`
    /// that keeps its vocabulary. Default false.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub whole_words: Option<bool>,
    /// `true`: a location word whose contextual state is further from its centroid over
    /// the pool's fitted sentences than any of them (the table fitted with the pool,
    /// `sense.json`) is left out before anything else reads the sentence ("right in the
    /// middle"; `sense`). Needs an `attention_pool` fitted with `[sense]`. Default false.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sense: Option<bool>,
}

/// How pooled vectors of several layers are combined.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LayerMix {
    /// Element-wise mean (width stays `hidden`).
    #[default]
    Mean,
    /// Concatenation in the listed order (width `hidden * layers`).
    Concat,
}

impl EncoderConfig {
    /// Parse the host's TOML (empty = defaults).
    pub fn parse(text: &str) -> Result<Self, ConfigError> {
        let cfg: Self = toml::from_str(text).map_err(|e| ConfigError(e.to_string()))?;
        if cfg.batch_size == Some(0) || cfg.max_seq_length == Some(0) {
            return Err(ConfigError("batch_size and max_seq_length must be positive".into()));
        }
        if let Some(layers) = &cfg.layers {
            let mut sorted = layers.clone();
            sorted.sort_unstable();
            sorted.dedup();
            if layers.is_empty() || sorted.len() != layers.len() {
                return Err(ConfigError(format!(
                    "layers = {layers:?}: list one or more distinct layers (0 = embeddings)"
                )));
            }
        } else if cfg.layer_mix.is_some() {
            return Err(ConfigError("layer_mix needs `layers` (two or more)".into()));
        }
        if cfg.positions == Some(false) && cfg.layers.as_deref() != Some(&[0]) {
            return Err(ConfigError(
                "positions = false needs layers = [0]: the encoder layers need the position embeddings"
                    .into(),
            ));
        }
        let readings = [
            ("stems", cfg.stems),
            ("typos", cfg.typos),
            ("initials", cfg.initials),
            ("whole_words", cfg.whole_words),
            ("sense", cfg.sense),
        ];
        for (key, on) in readings {
            if on == Some(true) && cfg.attention_pool.is_none() {
                return Err(ConfigError(format!(
                    "{key} = true reads unseen words by the pool's vocabulary: set \
                     attention_pool to a fitted pool's directory (one fitted with \
                     unseen_weight below 1)"
                )));
            }
        }
        Ok(cfg)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_what_it_writes_and_refuses_bad_settings() {
        let cfg = EncoderConfig {
            pooling: Some(Pooling::MeanSqrtLen),
            layers: Some(vec![0, 6]),
            layer_mix: Some(LayerMix::Concat),
            attention_pool: Some("/x/pool".into()),
            stems: Some(true),
            ..Default::default()
        };
        let text = crate::to_toml(&cfg);
        assert!(!text.contains("threads") && !text.contains("sense"), "unset keys: {text}");
        assert_eq!(EncoderConfig::parse(&text).unwrap(), cfg);
        assert_eq!(EncoderConfig::parse("").unwrap(), EncoderConfig::default());
        for bad in [
            "colour = 1",
            "pooling = \"median\"",
            "batch_size = 0",
            "layers = []",
            "layers = [3, 3]",
            "layer_mix = \"mean\"",
            "positions = false",
            "stems = true",
            "sense = true",
        ] {
            assert!(EncoderConfig::parse(bad).is_err(), "{bad}");
        }
    }
}
