//! The probe's training settings as the console chooses them. The schema is the plugin's
//! (`murmur_encoder_config::ProbeConfig`: hidden width, blocks, batch size, ...); the console
//! sets what it varies: learning rate, epochs, the decoder's shape and the seed of each
//! ensemble member.

use murmur_encoder_config::{to_toml, ProbeConfig};

/// The defaults as chosen on leave-one-template-out validation folds of the training tasks
/// (`murmur probe --validate --lrs 1e-4,1e-3,3e-3 --epochs 300`: best mean fold error
/// 0.171 m at lr 3e-3, epoch 270; docs/research/language.md). The test tasks played no part.
pub const DEFAULT_LR: f64 = 3e-3;
/// See [`DEFAULT_LR`].
pub const DEFAULT_EPOCHS: usize = 270;
/// Ensemble members (seeds 0..N) trained and saved by `murmur probe`.
pub const DEFAULT_SEEDS: usize = 5;

/// What to train with.
#[derive(Debug, Clone, PartialEq)]
pub struct ProbeSettings {
    /// AdamW learning rate.
    pub lr: f64,
    /// Passes over the training tasks.
    pub epochs: usize,
    /// Validation scoring interval (epochs), for curves.
    pub eval_every: usize,
    /// Hidden blocks (`None`: the plugin's default; 0 = a linear readout).
    pub blocks: Option<usize>,
    /// Clamp each output to the box of the training targets.
    pub bounded: bool,
}

impl Default for ProbeSettings {
    fn default() -> Self {
        Self {
            lr: DEFAULT_LR,
            epochs: DEFAULT_EPOCHS,
            eval_every: 10,
            blocks: None,
            bounded: false,
        }
    }
}

impl ProbeSettings {
    /// The plugin config for the member trained with `seed`.
    pub fn to_toml(&self, seed: u64) -> String {
        let default = ProbeConfig::default();
        to_toml(&ProbeConfig {
            lr: self.lr,
            epochs: self.epochs,
            eval_every: self.eval_every,
            seed,
            blocks: self.blocks.unwrap_or(default.blocks),
            bounded: self.bounded,
            ..default
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_plugin_reads_what_is_set_and_its_defaults_for_the_rest() {
        let s =
            ProbeSettings { lr: 3e-4, epochs: 7, eval_every: 1, blocks: Some(0), bounded: true };
        let c = ProbeConfig::parse(&s.to_toml(42)).unwrap();
        assert_eq!((c.lr, c.epochs, c.eval_every, c.seed), (3e-4, 7, 1, 42));
        assert_eq!((c.blocks, c.bounded), (0, true));
        assert_eq!(c.hidden, ProbeConfig::default().hidden);
        let plain = ProbeConfig::parse(&ProbeSettings::default().to_toml(0)).unwrap();
        assert_eq!((plain.blocks, plain.bounded), (ProbeConfig::default().blocks, false));
    }
}
