//! What `fit_pool` is told (TOML from the host): the scoring network's width and the joint
//! training, whose decoder has the probe's shape and schedule keys.

use serde::{Deserialize, Serialize};

use crate::{is_false, is_one, is_zero, to_toml, ConfigError, ProbeConfig};

/// Attention pooling settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PoolConfig {
    /// Hidden width of the token-scoring network.
    pub hidden: usize,
    /// Share of plain mean pooling kept in every token weight (0 = pure attention, 1 =
    /// mean pooling): a floor under each word's weight, so a sentence's vector cannot drop
    /// words the training catalogue taught it to ignore. Left out of the file at 0, so pools
    /// fitted before the key existed keep their content hash.
    #[serde(skip_serializing_if = "is_zero")]
    pub mean_share: f64,
    /// Pooled layers (numbers as in the encoder's `layers`) the pool leaves out: they keep
    /// the model's own pooling, while the others get the learned weights. Non-contextual
    /// input embeddings (layer 0) compose by plain averaging, so a word pair never seen
    /// together still adds up. Left out of the file when empty, like `mean_share`.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub plain_layers: Vec<usize>,
    /// Share of each training sentence's tokens hidden from the pooling at every update
    /// (word dropout): the decoder cannot lean on one word, so directions spread over all
    /// the words that carry them. Prediction always sees every token. Left out at 0.
    #[serde(skip_serializing_if = "is_zero")]
    pub token_dropout: f64,
    /// Gate each token on its own (weight = sigmoid(score), no softmax) and sum, without
    /// normalising: the sentence vector is the sum of its relevant words' states, so with
    /// a linear decoder (`train.blocks = 0`) each word adds its own vote and a word pair
    /// never seen together still adds up ("north" + "west"), while words the catalogue
    /// shows carry no direction get gates near 0. Left out of the file when false.
    #[serde(skip_serializing_if = "is_false")]
    pub gate: bool,
    /// The weight, 0..=1, of a token id that is in none of the sentences the pool was
    /// fitted on: its gate and vote are extrapolations, since nothing taught the pool what
    /// the word means. 1 reads it like any other token (the default, left out of the
    /// file); 0 leaves it out of the sentence vector (any pool); between, its gate is
    /// scaled (a gated pool only, whose sum is linear in the weights).
    #[serde(skip_serializing_if = "is_one")]
    pub unseen_weight: f64,
    /// With `[sense]`: also learn, from the same sentences, when a location word is used in
    /// a sense they never show (the plugin's sense check), saved beside the pool. Not part of the
    /// pool's own description: the pool is the same with or without it.
    #[serde(default, skip_serializing)]
    pub sense: Option<SenseConfig>,
    /// The decoder trained jointly with the pool, and the schedule (lr, epochs, batch_size,
    /// seed, weight_decay) both are trained with: the probe's keys.
    pub train: ProbeConfig,
}

/// What the host tells `fit_pool` (the pool's `[sense]` table).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SenseConfig {
    /// The encoder layer whose token states are compared (1 = after the first block).
    pub layer: usize,
    /// The catalogue's location words (lower case); those the tokenizer keeps whole are
    /// checked.
    pub words: Vec<String>,
}

impl Default for PoolConfig {
    fn default() -> Self {
        Self {
            hidden: 128,
            mean_share: 0.0,
            plain_layers: Vec::new(),
            token_dropout: 0.0,
            gate: false,
            unseen_weight: 1.0,
            sense: None,
            train: ProbeConfig { epochs: 60, lr: 1e-3, ..Default::default() },
        }
    }
}

impl PoolConfig {
    /// What the host sends `fit_pool`: the pool's description, then its `[sense]` table
    /// when there is one (the description leaves it out).
    pub fn fit_toml(&self) -> String {
        #[derive(Serialize)]
        struct Sense<'a> {
            sense: &'a SenseConfig,
        }
        let mut text = to_toml(self);
        if let Some(sense) = &self.sense {
            text.push_str(&to_toml(&Sense { sense }));
        }
        text
    }

    /// Parse and check (empty = defaults).
    pub fn parse(text: &str) -> Result<Self, ConfigError> {
        let cfg: Self =
            toml::from_str(text).map_err(|e| ConfigError(format!("attention pool: {e}")))?;
        if cfg.hidden == 0 {
            return Err(ConfigError("attention pool: hidden must be positive".into()));
        }
        for (key, value, top) in [
            ("mean_share", cfg.mean_share, 1.0),
            ("token_dropout", cfg.token_dropout, 0.9),
            ("unseen_weight", cfg.unseen_weight, 1.0),
        ] {
            if !(0.0..=top).contains(&value) {
                return Err(ConfigError(format!(
                    "attention pool: {key} must be within 0..={top}, got {value}"
                )));
            }
        }
        if cfg.gate && cfg.mean_share > 0.0 {
            return Err(ConfigError(
                "attention pool: mean_share mixes mean pooling into a softmax, and a gated \
                 pool has none; set one of gate and mean_share"
                    .into(),
            ));
        }
        if !cfg.gate && cfg.unseen_weight > 0.0 && cfg.unseen_weight < 1.0 {
            return Err(ConfigError(format!(
                "attention pool: unseen_weight = {} scales a gate, and this pool has none; \
                 set gate = true, or use 0 (leave unseen tokens out) or 1",
                cfg.unseen_weight
            )));
        }
        if cfg.sense.as_ref().is_some_and(|s| s.layer == 0 || s.words.is_empty()) {
            return Err(ConfigError(
                "attention pool: sense needs a layer of at least 1 (layer 0 has no context) \
                 and the catalogue's location words"
                    .into(),
            ));
        }
        cfg.train.check_joint("attention pool")?;
        Ok(cfg)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_refuses_bad_keys() {
        let c = PoolConfig::parse("hidden = 32\n[train]\nepochs = 5\nlr = 0.01\n").unwrap();
        assert_eq!((c.hidden, c.train.epochs, c.train.lr), (32, 5, 0.01));
        assert_eq!(PoolConfig::parse("").unwrap(), PoolConfig::default());
        assert_eq!(PoolConfig::parse("mean_share = 0.5").unwrap().mean_share, 0.5);
        let c = PoolConfig::parse("plain_layers = [0]\ntoken_dropout = 0.2").unwrap();
        assert_eq!((c.plain_layers, c.token_dropout), (vec![0], 0.2));
        let c = PoolConfig::parse("gate = true\n[train]\nblocks = 0").unwrap();
        assert_eq!((c.gate, c.train.blocks), (true, 0));
        let c = PoolConfig::parse("unseen_weight = 0").unwrap();
        assert_eq!(c.unseen_weight, 0.0);
        assert!(toml::to_string(&c).unwrap().contains("unseen_weight = 0.0"));
        assert_eq!(
            PoolConfig::parse("gate = true\nunseen_weight = 0.5").unwrap().unseen_weight,
            0.5
        );
        let c = PoolConfig::parse("[sense]\nlayer = 3\nwords = [\"north\"]").unwrap();
        assert_eq!(c.sense.as_ref().map(|s| s.layer), Some(3));
        // The pool's description is the same with or without it.
        assert_eq!(toml::to_string(&c).unwrap(), toml::to_string(&PoolConfig::default()).unwrap());
        // Defaults are not written, so older pools' descriptions stay the same.
        let default = toml::to_string(&PoolConfig::default()).unwrap();
        // (The `[train]` table too: it is hashed with the pool into the embedding key.)
        for key in ["mean_share", "plain_layers", "token_dropout", "gate", "bounded", "unseen"] {
            assert!(!default.contains(key), "{default}");
        }
        let bad = [
            "hidden = 0",
            "heads = 2",
            "[train]\nepochs = 0",
            "mean_share = 1.5",
            "token_dropout = 0.95",
            "token_dropout = -0.1",
            "gate = true\nmean_share = 0.5",
            "unseen_weight = 1.5",
            "unseen_weight = -0.1",
            "unseen_weight = 0.5",
            "[sense]\nlayer = 0\nwords = [\"north\"]",
            "[sense]\nlayer = 3\nwords = []",
            "[sense]\nlayer = 3",
        ];
        for bad in bad {
            assert!(PoolConfig::parse(bad).is_err(), "{bad}");
        }
        let e = PoolConfig::parse("[train]\nbounded = true").unwrap_err().to_string();
        assert!(e.contains("attention pool: train.bounded"), "{e}");
    }

    #[test]
    fn what_the_host_sends_reads_back_as_the_same_settings() {
        let sense = SenseConfig { layer: 3, words: vec!["north".into(), "west".into()] };
        let with = PoolConfig {
            gate: true,
            unseen_weight: 0.0,
            sense: Some(sense),
            train: ProbeConfig { blocks: 0, epochs: 7, ..Default::default() },
            ..Default::default()
        };
        for cfg in [PoolConfig::default(), with] {
            assert_eq!(PoolConfig::parse(&cfg.fit_toml()).unwrap(), cfg, "{}", cfg.fit_toml());
        }
    }
}
