//! A learned attention pooling over the encoder's token states, in place of mean pooling:
//! each token gets a score from a small network on its states (every pooled layer's,
//! concatenated), the sentence vector is the softmax-weighted sum (or, with `gate`, the
//! unnormalised sum of each token's state times its own sigmoid gate). It is trained jointly
//! with a goal decoder on the training catalogue ([`fit`]), so the weights learn which
//! tokens carry the direction, then saved ([`save`]) and loaded by the encoder when its
//! config names the directory: every later vector (probe, policy, console) goes through it.
//! The score layer starts at zero, so an untrained pool is exactly mean pooling (gated: half
//! the plain sum).

mod file;
mod fit;
pub(crate) mod plain;

use std::collections::HashMap;

use candle_core::{DType, Device, Tensor, Var, D};
use rand_chacha::ChaCha8Rng;

use crate::error::EncoderError;
use crate::probe_net::net::Linear;

pub use file::{load, save, PoolFeatures, META, WEIGHTS};
pub use fit::{fit, PoolReport, SentenceFn, TokenStates};
pub use murmur_encoder_config::PoolConfig;

/// The scoring network: `tanh(x W1^T + b1) w2^T + b2` per token.
pub struct AttentionPool {
    hidden: Linear,
    score: Linear,
    in_dim: usize,
    /// Share of mean pooling mixed into every token weight.
    mean_share: f64,
    /// Layers left to the model's own pooling.
    plain_layers: Vec<usize>,
    /// Each token gated by its own sigmoid (no softmax), the weighted sum not normalised.
    gate: bool,
    /// With `unseen_weight` below 1: the token ids of the sentences it was fitted on
    /// (sorted, each once); every other token's weight is scaled by `unseen_weight`.
    seen: Option<Vec<u32>>,
    /// With `whole_words`: which token ids continue a word ("##…"); such a piece counts as
    /// seen only after a seen word start.
    pieces: Option<std::sync::Arc<[bool]>>,
    /// Weight of a token outside `seen` (0 leaves it out).
    unseen_weight: f32,
}

impl AttentionPool {
    /// Fresh weights for token features of width `in_dim` (the output layer at zero).
    pub fn init(
        in_dim: usize,
        hidden: usize,
        rng: &mut ChaCha8Rng,
        dev: &Device,
    ) -> Result<Self, EncoderError> {
        Ok(Self {
            hidden: Linear::init(rng, in_dim, hidden, dev)?,
            score: Linear::zeros(hidden, 1, dev)?,
            in_dim,
            mean_share: 0.0,
            plain_layers: Vec::new(),
            gate: false,
            seen: None,
            pieces: None,
            unseen_weight: 1.0,
        })
    }

    /// The same pool with `cfg`'s mean share and plain layers.
    pub fn configured(self, cfg: &PoolConfig) -> Self {
        Self {
            mean_share: cfg.mean_share,
            plain_layers: cfg.plain_layers.clone(),
            gate: cfg.gate,
            unseen_weight: cfg.unseen_weight as f32,
            ..self
        }
    }

    /// Whether the learned weights pool `layer` (else it keeps the model's pooling).
    pub fn weighs(&self, layer: usize) -> bool {
        !self.plain_layers.contains(&layer)
    }

    /// Width of the token features it scores.
    pub fn in_dim(&self) -> usize {
        self.in_dim
    }

    /// The same pool knowing the token ids in `sentences` (the ones it was fitted on), so
    /// it can weigh every other token by `unseen_weight`.
    pub fn with_vocabulary<'a>(self, sentences: impl IntoIterator<Item = &'a Vec<u32>>) -> Self {
        let mut seen: Vec<u32> = sentences.into_iter().flatten().copied().collect();
        seen.sort_unstable();
        seen.dedup();
        Self { seen: Some(seen), ..self }
    }

    /// The same pool counting a word piece as seen only after a seen word start
    /// (`whole_words`); `pieces[id]`: the token continues a word.
    pub fn with_whole_words(self, pieces: Vec<bool>) -> Self {
        Self { pieces: Some(pieces.into()), ..self }
    }

    /// [`plain::seen_mask`] of `ids` padded to `len` by its vocabulary, when it keeps one.
    pub fn seen_mask(&self, ids: &[&Vec<u32>], len: usize) -> Option<Vec<u32>> {
        let seen = self.seen.as_deref()?;
        Some(plain::seen_mask(ids, len, seen, self.pieces.as_deref()))
    }

    /// The token ids it was fitted on, when it weighs the others apart.
    pub fn vocabulary(&self) -> Option<&[u32]> {
        self.seen.as_deref()
    }

    /// `mask` `[b, s]` of the sequences `ids`, with every token this pool never saw at 0
    /// when it leaves them out (`unseen_weight = 0`; else unchanged). [CLS] and [SEP] are
    /// in every fitted sentence, so no sentence is left empty.
    pub fn keep_seen(&self, ids: &[&Vec<u32>], mask: &Tensor) -> Result<Tensor, EncoderError> {
        if self.unseen_weight == 0.0 {
            let (b, s) = mask.dims2()?;
            if let Some(kept) = self.seen_mask(ids, s) {
                return Ok(Tensor::from_vec(kept, (b, s), mask.device())?);
            }
        }
        Ok(mask.clone())
    }

    /// Per-token factors `[b * len]` for a gated pool's weights: `unseen_weight` for a token
    /// this pool never saw, 1 for the others; `None` unless the weight is strictly between
    /// 0 and 1 (0 is [`Self::keep_seen`]'s).
    pub fn unseen_scale(&self, ids: &[&Vec<u32>], len: usize) -> Option<Vec<f32>> {
        if self.unseen_weight <= 0.0 {
            return None;
        }
        let w = self.unseen_weight;
        Some(self.seen_mask(ids, len)?.iter().map(|&k| if k == 1 { 1.0 } else { w }).collect())
    }

    /// Whether tokens are gated one by one and summed (so sentence vectors stay unnormalised).
    pub fn gates(&self) -> bool {
        self.gate
    }

    /// Each token's score `[b, s]` (before the softmax) for features `[b, s, in_dim]`.
    pub fn scores(&self, features: &Tensor) -> Result<Tensor, EncoderError> {
        let (b, s, f) = features.dims3()?;
        if f != self.in_dim {
            return Err(EncoderError::Config(format!(
                "attention pool scores {}-wide token features, got {f}",
                self.in_dim
            )));
        }
        let flat = features.reshape((b * s, f))?;
        Ok(self.score.forward(&self.hidden.forward(&flat)?.tanh()?)?.reshape((b, s))?)
    }

    /// Token weights `[b, s]` for features `[b, s, in_dim]`: rows sum to 1 over the tokens
    /// `mask` keeps, or with `gate` each kept token's own sigmoid (padding at 0).
    pub fn weights(&self, features: &Tensor, mask: &Tensor) -> Result<Tensor, EncoderError> {
        let scores = self.scores(features)?;
        let m = mask.to_dtype(DType::F32)?;
        if self.gate {
            return Ok(candle_nn::ops::sigmoid(&scores)?.mul(&m)?);
        }
        // Padding gets a very negative score, so softmax gives it no weight.
        let masked = (scores + ((m.ones_like()? - &m)? * -1e9f64)?)?;
        let learned = candle_nn::ops::softmax(&masked, D::Minus1)?;
        if self.mean_share == 0.0 {
            return Ok(learned);
        }
        let mean = m.broadcast_div(&m.sum_keepdim(D::Minus1)?.clamp(1.0, f64::MAX)?)?;
        Ok(((mean * self.mean_share)? + (learned * (1.0 - self.mean_share))?)?)
    }

    /// [`Self::weights`] on plain arrays, from this pool's `scores` `[b, s]` and `mask`.
    pub(crate) fn plain_weights(&self, scores: &[f32], mask: &[u32], s: usize) -> Vec<f32> {
        if self.gate {
            plain::gate_weights(scores, mask)
        } else {
            plain::token_weights(scores, mask, s, self.mean_share as f32)
        }
    }

    /// Every trainable parameter.
    pub fn vars(&self) -> Vec<Var> {
        let mut v = self.hidden.vars();
        v.extend(self.score.vars());
        v
    }

    /// Parameters by name (the safetensors layout).
    pub fn state(&self) -> Result<HashMap<String, Tensor>, EncoderError> {
        let mut m = HashMap::new();
        for (name, lin) in [("hidden", &self.hidden), ("score", &self.score)] {
            m.insert(format!("{name}.weight"), lin.weight()?);
            m.insert(format!("{name}.bias"), lin.bias().clone());
        }
        Ok(m)
    }

    /// Overwrite every parameter from `tensors` (names as [`AttentionPool::state`]).
    pub fn set_from(&mut self, tensors: &HashMap<String, Tensor>) -> Result<(), String> {
        for (name, lin) in [("hidden", &mut self.hidden), ("score", &mut self.score)] {
            let get = |k: String| tensors.get(&k).ok_or_else(|| format!("no tensor `{k}`"));
            lin.set(get(format!("{name}.weight"))?, get(format!("{name}.bias"))?)
                .map_err(|e| format!("{name}: {e}"))?;
        }
        Ok(())
    }
}

/// Weighted sum `[b, h]` of states `[b, s, h]` with token weights `[b, s]`.
pub fn weighted_sum(states: &Tensor, weights: &Tensor) -> Result<Tensor, EncoderError> {
    Ok(states.broadcast_mul(&weights.unsqueeze(D::Minus1)?)?.sum(1)?)
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;

    use super::*;
    use crate::pooling::{PoolTokens, Pooling};

    #[test]
    fn an_untrained_pool_is_mean_pooling_and_ignores_padding() {
        let dev = Device::Cpu;
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let pool = AttentionPool::init(6, 4, &mut rng, &dev).unwrap();
        let states = Tensor::randn(0f32, 1.0, (2, 5, 6), &dev).unwrap();
        let mask = Tensor::new(&[[1u32, 1, 1, 0, 0], [1, 1, 1, 1, 1]], &dev).unwrap();
        let w = pool.weights(&states, &mask).unwrap();
        let pooled = weighted_sum(&states, &w).unwrap();
        let mean = Pooling::Mean.apply(&states, &mask).unwrap();
        let diff = (pooled - mean).unwrap().abs().unwrap().max_all().unwrap();
        assert!(diff.to_scalar::<f32>().unwrap() < 1e-6);
        let w = w.to_vec2::<f32>().unwrap();
        assert_eq!(&w[0][3..], &[0.0, 0.0]);
    }

    #[test]
    fn a_mean_share_keeps_a_floor_under_every_token() {
        let dev = Device::Cpu;
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut pool = AttentionPool::init(6, 4, &mut rng, &dev).unwrap();
        // A score layer that strongly prefers some tokens.
        let w = Tensor::new(&[[9f32, -9.0, 9.0, -9.0]], &dev).unwrap();
        pool.score.set(&w, &Tensor::zeros(1, DType::F32, &dev).unwrap()).unwrap();
        let states = Tensor::randn(0f32, 1.0, (1, 4, 6), &dev).unwrap();
        let mask = Tensor::new(&[[1u32, 1, 1, 0]], &dev).unwrap();
        let pure = pool.weights(&states, &mask).unwrap().to_vec2::<f32>().unwrap();
        let pool = pool.configured(&PoolConfig { mean_share: 0.5, ..Default::default() });
        let mixed = pool.weights(&states, &mask).unwrap().to_vec2::<f32>().unwrap();
        for (p, m) in pure[0][..3].iter().zip(&mixed[0][..3]) {
            assert!((m - (0.5 / 3.0 + 0.5 * p)).abs() < 1e-6, "{m} vs {p}");
        }
        assert_eq!(mixed[0][3], 0.0);
        assert!((mixed[0].iter().sum::<f32>() - 1.0).abs() < 1e-6);
    }

    #[test]
    fn a_gated_pool_weighs_each_token_alone_and_sums() {
        let dev = Device::Cpu;
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let cfg = PoolConfig { gate: true, ..Default::default() };
        let mut pool = AttentionPool::init(6, 4, &mut rng, &dev).unwrap().configured(&cfg);
        let states = Tensor::randn(0f32, 1.0, (2, 4, 6), &dev).unwrap();
        let mask = Tensor::new(&[[1u32, 1, 1, 0], [1, 1, 1, 1]], &dev).unwrap();
        // Untrained (score layer at zero): every token at 1/2, so half the plain sum.
        let w = pool.weights(&states, &mask).unwrap().to_vec2::<f32>().unwrap();
        assert_eq!(w, vec![vec![0.5, 0.5, 0.5, 0.0], vec![0.5; 4]]);
        // A token's gate depends on that token only: one more token leaves the others'
        // weights as they were (a softmax would shrink them).
        let w = Tensor::new(&[[3f32, -2.0, 1.0, -1.0]], &dev).unwrap();
        pool.score.set(&w, &Tensor::zeros(1, DType::F32, &dev).unwrap()).unwrap();
        let one = states.narrow(0, 0, 1).unwrap();
        let gates = |m: &[u32]| {
            let mask = Tensor::new(m, &dev).unwrap().unsqueeze(0).unwrap();
            pool.weights(&one, &mask).unwrap().to_vec2::<f32>().unwrap().remove(0)
        };
        let (three, four) = (gates(&[1, 1, 1, 0]), gates(&[1, 1, 1, 1]));
        assert_eq!(three[..3], four[..3]);
        assert_eq!(three[3], 0.0);
        assert!(four[3] > 0.0 && four.iter().any(|&g| (g - 0.5).abs() > 0.01), "{four:?}");
    }

    #[test]
    fn state_round_trips_and_refuses_other_shapes() {
        let dev = Device::Cpu;
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let a = AttentionPool::init(6, 4, &mut rng, &dev).unwrap();
        let mut b = AttentionPool::init(6, 4, &mut rng, &dev).unwrap();
        b.set_from(&a.state().unwrap()).unwrap();
        let x = Tensor::randn(0f32, 1.0, (1, 3, 6), &dev).unwrap();
        let m = Tensor::new(&[[1u32, 1, 1]], &dev).unwrap();
        let (wa, wb) = (a.weights(&x, &m).unwrap(), b.weights(&x, &m).unwrap());
        assert_eq!(wa.to_vec2::<f32>().unwrap(), wb.to_vec2::<f32>().unwrap());
        let mut c = AttentionPool::init(7, 4, &mut rng, &dev).unwrap();
        let e = c.set_from(&a.state().unwrap()).unwrap_err();
        assert!(e.contains("hidden"), "{e}");
    }
}
