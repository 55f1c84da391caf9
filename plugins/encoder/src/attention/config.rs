//! What `fit_pool` is told (TOML from the host): the scoring network's width and the joint
//! training, whose decoder has the probe's shape and schedule keys.

use serde::{Deserialize, Serialize};

use crate::error::EncoderError;
use crate::probe::ProbeConfig;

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
    /// The decoder trained jointly with the pool, and the schedule (lr, epochs, batch_size,
    /// seed, weight_decay) both are trained with: the probe's keys.
    pub train: ProbeConfig,
}

impl Default for PoolConfig {
    fn default() -> Self {
        Self {
            hidden: 128,
            mean_share: 0.0,
            train: ProbeConfig { epochs: 60, lr: 1e-3, ..Default::default() },
        }
    }
}

impl PoolConfig {
    /// Parse and check (empty = defaults).
    pub fn parse(text: &str) -> Result<Self, EncoderError> {
        let cfg: Self = toml::from_str(text)
            .map_err(|e| EncoderError::Config(format!("attention pool: {e}")))?;
        if cfg.hidden == 0 {
            return Err(EncoderError::Config("attention pool: hidden must be positive".into()));
        }
        if !(0.0..=1.0).contains(&cfg.mean_share) {
            return Err(EncoderError::Config(format!(
                "attention pool: mean_share must be within 0..=1, got {}",
                cfg.mean_share
            )));
        }
        // The decoder's keys get the probe's own checks.
        let train = toml::to_string(&cfg.train).map_err(|e| EncoderError::Config(e.to_string()))?;
        ProbeConfig::parse(&train)?;
        Ok(cfg)
    }
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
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
        // The default share is not written, so older pools' descriptions stay the same.
        assert!(!toml::to_string(&PoolConfig::default()).unwrap().contains("mean_share"));
        for bad in ["hidden = 0", "heads = 2", "[train]\nepochs = 0", "mean_share = 1.5"] {
            assert!(PoolConfig::parse(bad).is_err(), "{bad}");
        }
    }
}
