//! What `fit_model` is told (TOML from the host): how many of the encoder's top blocks are
//! trained, at what rate, and the goal decoder trained with them.

use serde::{Deserialize, Serialize};

use crate::{ConfigError, ProbeConfig};

/// Fine-tuning settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TuneConfig {
    /// Transformer blocks trained, counted from the top; the ones below and the embeddings
    /// stay as they are.
    pub top_layers: usize,
    /// AdamW learning rate of the encoder's weights (small: they start trained).
    pub lr: f64,
    /// The goal decoder trained jointly (its own `lr`) and the schedule (epochs,
    /// batch_size, seed, weight_decay): the probe's keys.
    pub train: ProbeConfig,
}

impl Default for TuneConfig {
    fn default() -> Self {
        Self {
            top_layers: 2,
            lr: 3e-5,
            train: ProbeConfig { epochs: 8, lr: 1e-3, ..Default::default() },
        }
    }
}

impl TuneConfig {
    /// Parse and check (empty = defaults).
    pub fn parse(text: &str) -> Result<Self, ConfigError> {
        let cfg: Self =
            toml::from_str(text).map_err(|e| ConfigError(format!("fine-tuning: {e}")))?;
        if cfg.top_layers == 0 || !(cfg.lr.is_finite() && cfg.lr > 0.0) {
            return Err(ConfigError(
                "fine-tuning: top_layers must be at least 1 and lr positive".into(),
            ));
        }
        cfg.train.check_joint("fine-tuning")?;
        Ok(cfg)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_refuses_bad_keys() {
        let c = TuneConfig::parse("top_layers = 1\nlr = 1e-4\n[train]\nepochs = 3\n").unwrap();
        assert_eq!((c.top_layers, c.lr, c.train.epochs), (1, 1e-4, 3));
        assert_eq!(TuneConfig::parse("").unwrap(), TuneConfig::default());
        for bad in ["top_layers = 0", "lr = -1", "layers = 2", "[train]\nepochs = 0"] {
            assert!(TuneConfig::parse(bad).is_err(), "{bad}");
        }
        let e = TuneConfig::parse("[train]\nbounded = true").unwrap_err().to_string();
        assert!(e.contains("fine-tuning: train.bounded"), "{e}");
    }
}
