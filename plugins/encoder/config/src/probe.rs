//! The probe's settings (`fit_probe`, and the `[train]` table of every joint training): the
//! paper's decoder shape and its training schedule.

use serde::{Deserialize, Serialize};

use crate::{is_false, ConfigError};

/// Decoder shape and training schedule. Defaults: the paper's decoder (three
/// Linear-LayerNorm-LeakyReLU blocks of 256, then a linear output) trained with AdamW on MSE;
/// lr and epochs as chosen on validation folds of the training tasks (docs/research/language.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ProbeConfig {
    /// Hidden width of each block.
    pub hidden: usize,
    /// Number of Linear-LayerNorm-LeakyReLU blocks; 0 leaves the output layer alone, a
    /// linear readout (what a gated attention pool's summed token votes need: a LayerNorm
    /// would rescale the sum and undo the adding up).
    pub blocks: usize,
    /// Clamp each output to the range of that output over the training rows (a projection
    /// onto the box of the training targets: never farther from a target inside it). Not
    /// written when false: a pool's `[train]` table is part of its content hash, and so of
    /// the embedding key every checkpoint made before this key checks.
    #[serde(skip_serializing_if = "is_false")]
    pub bounded: bool,
    /// AdamW learning rate.
    pub lr: f64,
    /// AdamW weight decay.
    pub weight_decay: f64,
    /// Passes over the training rows.
    pub epochs: usize,
    /// Rows per update.
    pub batch_size: usize,
    /// Seeds the initial weights and the shuffling.
    pub seed: u64,
    /// LeakyReLU negative slope.
    pub leaky_slope: f64,
    /// LayerNorm epsilon.
    pub layer_norm_eps: f64,
    /// Score the validation rows (if any) every this many epochs, for the report.
    pub eval_every: usize,
    /// CPU threads for training and prediction. The matrices are small, so one thread is
    /// fastest (measured: 3x faster than two on a loaded 2-core machine).
    pub threads: usize,
}

impl Default for ProbeConfig {
    fn default() -> Self {
        Self {
            hidden: 256,
            blocks: 3,
            bounded: false,
            lr: 3e-3,
            weight_decay: 0.01,
            epochs: 270,
            batch_size: 32,
            seed: 0,
            leaky_slope: 0.01,
            layer_norm_eps: 1e-5,
            eval_every: 10,
            threads: 1,
        }
    }
}

impl ProbeConfig {
    /// Parse and check.
    pub fn parse(text: &str) -> Result<Self, ConfigError> {
        let cfg: Self = toml::from_str(text).map_err(|e| ConfigError(format!("probe: {e}")))?;
        let positive = [
            ("hidden", cfg.hidden),
            ("epochs", cfg.epochs),
            ("batch_size", cfg.batch_size),
            ("eval_every", cfg.eval_every),
            ("threads", cfg.threads),
        ];
        if let Some((k, _)) = positive.iter().find(|(_, v)| *v == 0) {
            return Err(ConfigError(format!("probe: {k} must be positive")));
        }
        let rates_ok = cfg.lr.is_finite()
            && cfg.lr > 0.0
            && cfg.weight_decay.is_finite()
            && cfg.weight_decay >= 0.0;
        if !rates_ok {
            return Err(ConfigError(format!(
                "probe: lr {} must be positive and weight_decay {} non-negative",
                cfg.lr, cfg.weight_decay
            )));
        }
        Ok(cfg)
    }

    /// Check the `[train]` table of a decoder trained jointly with something else (`what`:
    /// an attention pool, fine-tuning): the probe's own checks, and no `bounded`, which only
    /// clamps predictions and so cannot shape what the joint training learns.
    pub fn check_joint(&self, what: &str) -> Result<(), ConfigError> {
        let text = toml::to_string(self).map_err(|e| ConfigError(e.to_string()))?;
        Self::parse(&text)?;
        if self.bounded {
            return Err(ConfigError(format!(
                "{what}: train.bounded clamps a goal decoder's predictions and has no effect on \
                 joint training; set bounded on the goal decoders ([decoder] of the stage), not here"
            )));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_serialises_as_it_did_before_bounded_existed() {
        // A pool hashes its `[train]` table into the embedding key: a new key written at its
        // default would change every pool's hash and refuse every checkpoint made before it.
        let json = serde_json::to_string(&ProbeConfig::default()).unwrap();
        assert_eq!(
            json,
            "{\"hidden\":256,\"blocks\":3,\"lr\":0.003,\"weight_decay\":0.01,\"epochs\":270,\
             \"batch_size\":32,\"seed\":0,\"leaky_slope\":0.01,\"layer_norm_eps\":0.00001,\
             \"eval_every\":10,\"threads\":1}"
        );
        let bounded = ProbeConfig::parse("bounded = true").unwrap();
        let json = serde_json::to_string(&bounded).unwrap();
        assert!(json.contains("\"bounded\":true"), "{json}");
        assert_eq!(serde_json::from_str::<ProbeConfig>(&json).unwrap(), bounded);
    }
}
