//! The model's configuration: the `[model]` table of a training config, resolved with defaults.

use serde::{Deserialize, Serialize};

use crate::error::ModelError;

/// The TD loss applied to each ensemble member's `Q(s, a_data) - target`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LossKind {
    /// Smooth L1 with `huber_delta`: quadratic near zero, linear beyond (robust to the large
    /// TD errors of early offline training).
    Huber,
    /// Mean squared error.
    Mse,
}

/// Precision of the block weights on the acting path (training is always f32).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ActPrecision {
    /// The training weights as they are.
    F32,
    /// Weights and block inputs rounded to bf16, accumulated in f32: half the bytes per call
    /// (acting is bound by streaming them); `vdpbf16ps` where the CPU has AVX-512 BF16.
    Bf16,
}

/// Every knob of the graph Q network and its optimiser. Defaults are the paper's table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ModelConfig {
    /// Observation width per agent.
    pub obs_dim: usize,
    /// Task-vector width (the sentence encoder's dimension).
    pub task_dim: usize,
    /// Number of discrete actions.
    pub actions: usize,
    /// Hidden width of every block.
    pub hidden: usize,
    /// Q networks in the ensemble (reduced by min).
    pub ensemble: usize,
    /// Discount.
    pub gamma: f32,
    /// Polyak weight of the online network in each target update.
    pub polyak: f32,
    /// AdamW peak learning rate.
    pub lr: f64,
    /// AdamW decoupled weight decay.
    pub weight_decay: f64,
    /// Updates of linear learning-rate warm-up.
    pub warmup: u64,
    /// Update at which a linear decay after warm-up reaches `lr * lr_final`; 0 = no decay
    /// (the paper's constant rate). A decaying rate settles the Q values a short run ends on.
    pub decay_until: u64,
    /// Fraction of `lr` left at `decay_until` (and kept after it).
    pub lr_final: f64,
    /// Seed of the weight initialisation.
    pub seed: u64,
    /// Negative slope of LeakyReLU.
    pub leaky_slope: f32,
    /// TD loss kind.
    pub loss: LossKind,
    /// Huber threshold (ignored for MSE).
    pub huber_delta: f32,
    /// AdamW first-moment decay.
    pub adam_beta1: f64,
    /// AdamW second-moment decay.
    pub adam_beta2: f64,
    /// AdamW denominator epsilon.
    pub adam_eps: f64,
    /// LayerNorm epsilon.
    pub norm_eps: f32,
    /// Precision of the acting path's block weights (`"f32"` or `"bf16"`); does not change
    /// the trained weights, so checkpoints load whatever it is.
    pub act_precision: ActPrecision,
}

impl Default for ModelConfig {
    fn default() -> Self {
        Self {
            obs_dim: 4,
            task_dim: 384,
            actions: 9,
            hidden: 1024,
            ensemble: 2,
            gamma: 0.95,
            polyak: 0.0005,
            lr: 1e-4,
            weight_decay: 1e-4,
            warmup: 1000,
            decay_until: 0,
            lr_final: 1.0,
            seed: 0,
            leaky_slope: 0.01,
            loss: LossKind::Huber,
            huber_delta: 1.0,
            adam_beta1: 0.9,
            adam_beta2: 0.999,
            adam_eps: 1e-8,
            norm_eps: 1e-5,
            act_precision: ActPrecision::Bf16,
        }
    }
}

impl ModelConfig {
    /// Parse the `[model]` table (TOML text). A JSON object (a checkpoint's `model.json`, or
    /// `describe()`) is accepted too, so a checkpoint's own config can rebuild its model.
    pub fn parse(text: &str) -> Result<Self, ModelError> {
        let cfg: Self = if text.trim_start().starts_with('{') {
            serde_json::from_str(text)
                .map_err(|e| ModelError::Config(format!("JSON model config: {e}")))?
        } else {
            toml::from_str(text).map_err(|e| ModelError::Config(format!("model config: {e}")))?
        };
        cfg.validate()?;
        Ok(cfg)
    }

    /// The learning rate of update number `step` (1-based): linear warm-up to `lr`, then
    /// (with `decay_until`) linear decay to `lr * lr_final`.
    pub fn lr_at(&self, step: u64) -> f64 {
        let warm = if self.warmup == 0 { 1.0 } else { (step as f64 / self.warmup as f64).min(1.0) };
        let decay = if self.decay_until > self.warmup && step > self.warmup {
            let t = (step - self.warmup) as f64 / (self.decay_until - self.warmup) as f64;
            1.0 - t.min(1.0) * (1.0 - self.lr_final)
        } else {
            1.0
        };
        self.lr * warm * decay
    }

    /// Refuse values the network cannot work with, saying which key and what is allowed.
    pub fn validate(&self) -> Result<(), ModelError> {
        let bad =
            |key: &str, why: &str| Err(ModelError::Config(format!("model config: `{key}` {why}")));
        // Upper bounds before any weight is allocated: `hidden = 100000000` would abort the
        // process on the allocation instead of saying which key is wrong.
        if !(1..=4096).contains(&self.obs_dim) {
            return bad("obs_dim", "must be 1 to 4096");
        }
        if !(1..=16_384).contains(&self.task_dim) {
            return bad("task_dim", "must be 1 to 16384");
        }
        if !(2..=1024).contains(&self.actions) {
            return bad("actions", "must be 2 to 1024");
        }
        if !(2..=8192).contains(&self.hidden) {
            return bad("hidden", "must be 2 to 8192");
        }
        if !(1..=32).contains(&self.ensemble) {
            return bad("ensemble", "must be 1 to 32");
        }
        if !(0.0..1.0).contains(&self.gamma) {
            return bad("gamma", "must be in [0, 1)");
        }
        if !(self.polyak > 0.0 && self.polyak <= 1.0) {
            return bad("polyak", "must be in (0, 1]");
        }
        if !(self.lr > 0.0 && self.lr.is_finite()) {
            return bad("lr", "must be a positive number");
        }
        if !(self.lr_final > 0.0 && self.lr_final <= 1.0) {
            return bad("lr_final", "must be in (0, 1] (a fraction of `lr`)");
        }
        if self.decay_until != 0 && self.decay_until <= self.warmup {
            return bad("decay_until", "must be 0 (no decay) or later than `warmup`");
        }
        if !(self.weight_decay >= 0.0 && self.weight_decay.is_finite()) {
            return bad("weight_decay", "must be >= 0");
        }
        if !(self.leaky_slope >= 0.0 && self.leaky_slope < 1.0) {
            return bad("leaky_slope", "must be in [0, 1)");
        }
        if !(self.huber_delta > 0.0 && self.huber_delta.is_finite()) {
            return bad("huber_delta", "must be a positive number");
        }
        if !(0.0..1.0).contains(&self.adam_beta1) || !(0.0..1.0).contains(&self.adam_beta2) {
            return bad("adam_beta1/adam_beta2", "must be in [0, 1)");
        }
        if !(self.adam_eps > 0.0 && self.norm_eps > 0.0) {
            return bad("adam_eps/norm_eps", "must be positive");
        }
        Ok(())
    }

    /// The resolved config as a JSON object (what `describe()` returns and `model.json` holds).
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::to_value(self).unwrap_or_default()
    }

    /// Keys whose values differ between two resolved configs, as `key: ours vs theirs`.
    pub fn differences(&self, other: &serde_json::Value) -> Vec<String> {
        let ours = self.to_json();
        let (Some(a), Some(given)) = (ours.as_object(), other.as_object()) else {
            return vec!["(not a JSON object)".into()];
        };
        // A key the checkpoint lacks was added later, with a default that keeps the older
        // behaviour: compare against that default, so older checkpoints still load.
        let mut b = Self::default().to_json().as_object().cloned().unwrap_or_default();
        b.extend(given.iter().map(|(k, v)| (k.clone(), v.clone())));
        // Keys that leave the weights alone: any value acts on the same checkpoint.
        for k in RUNTIME_ONLY {
            if let Some(v) = a.get(*k) {
                b.insert((*k).into(), v.clone());
            }
        }
        let mut keys: Vec<&String> = a.keys().chain(b.keys()).collect();
        keys.sort();
        keys.dedup();
        keys.into_iter()
            .filter(|k| a.get(*k) != b.get(*k))
            .map(|k| {
                format!("{k}: {} here vs {} in the checkpoint", show(a.get(k)), show(b.get(k)))
            })
            .collect()
    }

    /// Width of the graph layer's per-agent product: self part then neighbour part.
    pub fn pair_width(&self) -> usize {
        2 * self.hidden
    }
}

/// Config keys that change how the weights are used, not what they are.
const RUNTIME_ONLY: &[&str] = &["act_precision"];

fn show(v: Option<&serde_json::Value>) -> String {
    v.map_or_else(|| "absent".into(), |v| v.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_paper_table() {
        let c = ModelConfig::parse("").expect("empty config");
        assert_eq!(
            (c.hidden, c.ensemble, c.task_dim, c.actions, c.warmup),
            (1024, 2, 384, 9, 1000)
        );
    }

    #[test]
    fn learning_rate_warms_up_then_decays_linearly() {
        let c = ModelConfig::parse("lr = 1.0\nwarmup = 10\ndecay_until = 110\nlr_final = 0.1")
            .expect("config");
        let at = |s| c.lr_at(s);
        assert!((at(5) - 0.5).abs() < 1e-12);
        assert!((at(10) - 1.0).abs() < 1e-12);
        assert!((at(60) - 0.55).abs() < 1e-12);
        assert!((at(110) - 0.1).abs() < 1e-12);
        assert!((at(5000) - 0.1).abs() < 1e-12);
        let flat = ModelConfig::parse("lr = 1.0\nwarmup = 10").expect("config");
        assert!((flat.lr_at(5000) - 1.0).abs() < 1e-12);
        assert!(ModelConfig::parse("warmup = 10\ndecay_until = 5").is_err());
        assert!(ModelConfig::parse("lr_final = 0").is_err());
    }

    #[test]
    fn keys_added_later_compare_as_their_defaults() {
        let c = ModelConfig::parse("hidden = 64").expect("config");
        let mut old = c.to_json();
        old.as_object_mut().expect("object").remove("lr_final");
        assert!(c.differences(&old).is_empty());
        let d = ModelConfig::parse("hidden = 64\nlr_final = 0.5\ndecay_until = 5000").expect("c");
        assert_eq!(d.differences(&old).len(), 2, "{:?}", d.differences(&old));
    }

    #[test]
    fn act_precision_parses_and_does_not_block_checkpoints() {
        let c = ModelConfig::parse("act_precision = \"f32\"").expect("config");
        assert_eq!(c.act_precision, ActPrecision::F32);
        let mut theirs = c.to_json();
        theirs["act_precision"] = "bf16".into();
        assert!(c.differences(&theirs).is_empty(), "{:?}", c.differences(&theirs));
        let e = ModelConfig::parse("act_precision = \"f16\"").expect_err("unknown precision");
        assert!(e.to_string().contains("f16"), "{e}");
    }

    #[test]
    fn sizes_past_memory_are_refused_by_key_before_anything_is_allocated() {
        for (text, key) in [
            ("hidden = 100000000", "`hidden` must be 2 to 8192"),
            ("ensemble = 1000", "`ensemble` must be 1 to 32"),
            ("task_dim = 0", "`task_dim` must be 1 to 16384"),
            ("obs_dim = 100000", "`obs_dim`"),
            ("actions = 1", "`actions`"),
        ] {
            let e = ModelConfig::parse(text).expect_err(text).to_string();
            assert!(e.contains(key), "{text}: {e}");
        }
    }

    #[test]
    fn unknown_key_is_refused() {
        let e = ModelConfig::parse("hiden = 3").expect_err("typo must fail");
        assert!(e.to_string().contains("hiden"), "{e}");
    }

    #[test]
    fn json_round_trip_and_differences() {
        let c = ModelConfig::parse("hidden = 64\nloss = \"mse\"").expect("config");
        let back = ModelConfig::parse(&c.to_json().to_string()).expect("json");
        assert_eq!(c, back);
        let mut other = c.to_json();
        other["hidden"] = 32.into();
        let d = c.differences(&other);
        assert_eq!(d.len(), 1);
        assert!(d[0].starts_with("hidden: 64 here vs 32"), "{d:?}");
    }

    #[test]
    fn bad_value_names_the_key() {
        let e = ModelConfig::parse("gamma = 1.5").expect_err("gamma out of range");
        assert!(e.to_string().contains("gamma"));
    }
}
