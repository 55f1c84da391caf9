//! A BERT model's `config.json`: the hyperparameters the forward pass ([`crate::layered`])
//! is built from, named as Hugging Face transformers writes them. Keys the pass does not use
//! (dropout rates, initialiser range, ...) are ignored, as transformers ignores unknown ones.

use serde::Deserialize;

/// The activation inside each block's feed-forward layer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HiddenAct {
    /// The exact GELU (with erf), transformers' `gelu`.
    Gelu,
    /// The tanh approximation of GELU.
    GeluApproximate,
    /// ReLU.
    Relu,
}

/// How positions enter the embeddings: learned absolute embeddings only (BERT's own).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PositionEmbeddingType {
    /// One learned vector per position.
    #[default]
    Absolute,
}

/// BERT hyperparameters.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct BertConfig {
    /// Token vocabulary size.
    pub vocab_size: usize,
    /// Width of every hidden state.
    pub hidden_size: usize,
    /// Transformer blocks.
    pub num_hidden_layers: usize,
    /// Attention heads per block.
    pub num_attention_heads: usize,
    /// Width of the feed-forward layer.
    pub intermediate_size: usize,
    /// The feed-forward activation.
    pub hidden_act: HiddenAct,
    /// Positions the position embeddings cover.
    pub max_position_embeddings: usize,
    /// Token types the token-type embeddings cover.
    pub type_vocab_size: usize,
    /// LayerNorm epsilon.
    pub layer_norm_eps: f64,
    /// The token id padding is filled with.
    pub pad_token_id: usize,
    /// Only `absolute` is supported.
    #[serde(default)]
    pub position_embedding_type: PositionEmbeddingType,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_a_minilm_config_and_refuses_what_the_pass_cannot_run() {
        let minilm = r#"{"architectures":["BertModel"],"attention_probs_dropout_prob":0.1,
            "gradient_checkpointing":false,"hidden_act":"gelu","hidden_dropout_prob":0.1,
            "hidden_size":384,"initializer_range":0.02,"intermediate_size":1536,
            "layer_norm_eps":1e-12,"max_position_embeddings":512,"model_type":"bert",
            "num_attention_heads":12,"num_hidden_layers":6,"pad_token_id":0,
            "position_embedding_type":"absolute","transformers_version":"4.8.2",
            "type_vocab_size":2,"use_cache":true,"vocab_size":30522}"#;
        let c: BertConfig = serde_json::from_str(minilm).unwrap();
        assert_eq!((c.hidden_size, c.num_hidden_layers, c.hidden_act), (384, 6, HiddenAct::Gelu));
        assert_eq!((c.layer_norm_eps, c.pad_token_id), (1e-12, 0));
        for (from, to) in [("\"gelu\"", "\"swish\""), ("\"absolute\"", "\"relative_key\"")] {
            let bad = minilm.replace(from, to);
            assert!(serde_json::from_str::<BertConfig>(&bad).is_err(), "{to}");
        }
        let missing = minilm.replace("\"hidden_size\":384,", "");
        assert!(serde_json::from_str::<BertConfig>(&missing).is_err());
    }
}
