//! The probe's training settings as the console chooses them. The plugin owns the full
//! schema (hidden width, blocks, batch size, ...); the console only sets what it varies:
//! learning rate, epochs and the seed of each ensemble member.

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
    /// Further TOML lines for the plugin's probe config (e.g. `hidden = 128`).
    pub extra: String,
}

impl Default for ProbeSettings {
    fn default() -> Self {
        Self { lr: DEFAULT_LR, epochs: DEFAULT_EPOCHS, eval_every: 10, extra: String::new() }
    }
}

impl ProbeSettings {
    /// The plugin config for the member trained with `seed`.
    pub fn to_toml(&self, seed: u64) -> String {
        format!(
            "lr = {:e}\nepochs = {}\neval_every = {}\nseed = {seed}\n{}",
            self.lr, self.epochs, self.eval_every, self.extra
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn toml_round_trips_floats() {
        let s = ProbeSettings { lr: 3e-4, epochs: 7, eval_every: 1, extra: "hidden = 8\n".into() };
        let v: toml::Value = toml::from_str(&s.to_toml(42)).unwrap();
        assert_eq!(v["lr"].as_float(), Some(3e-4));
        assert_eq!(v["epochs"].as_integer(), Some(7));
        assert_eq!(v["seed"].as_integer(), Some(42));
        assert_eq!(v["hidden"].as_integer(), Some(8));
    }
}
