//! Training the pool jointly with a goal decoder: the token states of every training
//! sentence are computed once (the encoder is frozen), then shuffled minibatches go through
//! pool -> sentence vector -> decoder, MSE on the goals, AdamW on both.

use std::cell::RefCell;

use candle_core::{Device, Tensor};
use candle_nn::{AdamW, Optimizer, ParamsAdamW};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::{AttentionPool, PoolConfig};
use crate::error::EncoderError;
use crate::joint::{self, JointCurve};
use crate::probe_net::net::Mlp;

/// Offset of the token-dropout random stream from the training seed.
const DROPOUT_STREAM: u64 = 0x5eed_d40f;

/// Token states of the training sentences: one `[n, seq, hidden]` tensor per pooled layer
/// and the `[n, seq]` mask (1 = token).
pub struct TokenStates {
    /// Per pooled layer.
    pub layers: Vec<Tensor>,
    /// Which positions are tokens.
    pub mask: Tensor,
}

/// Sentence vectors from (per-layer token states, mask, pool), exactly as the encoder makes
/// them when it uses the pool.
pub type SentenceFn<'a> =
    dyn Fn(&[Tensor], &Tensor, &AttentionPool) -> Result<Tensor, EncoderError> + 'a;

/// What training reports.
#[derive(Debug, Default, Serialize)]
pub struct PoolReport {
    /// Sentences trained on.
    pub rows: usize,
    /// The loss curve and final error.
    #[serde(flatten)]
    pub curve: JointCurve,
    /// Wall time, seconds.
    pub seconds: f64,
}

/// Train a pool on `states` -> `y` `[n, out]`, sentence vectors made by `sentence`.
pub fn fit(
    cfg: &PoolConfig,
    states: &TokenStates,
    y: &Tensor,
    sentence: &SentenceFn<'_>,
    dev: &Device,
) -> Result<(AttentionPool, PoolReport), EncoderError> {
    let started = std::time::Instant::now();
    let t = &cfg.train;
    let (n, out_dim) = y.dims2()?;
    let feature_dim: usize = states.layers.iter().map(|s| s.dims()[2]).sum();
    let mut rng = ChaCha8Rng::seed_from_u64(t.seed);
    let pool = AttentionPool::init(feature_dim, cfg.hidden, &mut rng, dev)?.configured(cfg);
    let batch = |idx: &Tensor| -> Result<(Vec<Tensor>, Tensor), EncoderError> {
        let layers =
            states.layers.iter().map(|s| s.index_select(idx, 0)).collect::<Result<Vec<_>, _>>()?;
        Ok((layers, states.mask.index_select(idx, 0)?))
    };
    let all = Tensor::arange(0u32, n as u32, dev)?;
    let (l0, m0) = batch(&all.narrow(0, 0, 1)?)?;
    let width = sentence(&l0, &m0, &pool)?.dims2()?.1;
    let decoder = Mlp::init(t, width, out_dim, &mut rng, dev)?;
    let mut vars = pool.vars();
    vars.extend(decoder.vars());
    let params = ParamsAdamW { lr: t.lr, weight_decay: t.weight_decay, ..Default::default() };
    let mut opt = AdamW::new(vars, params)?;
    // Its own stream, so a pool without dropout trains exactly as before the key existed.
    let dropout_rng = RefCell::new(ChaCha8Rng::seed_from_u64(t.seed.wrapping_add(DROPOUT_STREAM)));
    let predict = |idx: &Tensor, training: bool| {
        let (layers, mut mask) = batch(idx)?;
        if training && cfg.token_dropout > 0.0 {
            mask = drop_tokens(&mask, cfg.token_dropout, &mut dropout_rng.borrow_mut())?;
        }
        decoder.forward(&sentence(&layers, &mask, &pool)?)
    };
    let mut update = |loss: &Tensor| Ok(opt.backward_step(loss)?);
    let what = ("attention pool", "lower train.lr");
    let curve = joint::train(t, y, &mut rng, what, &predict, &mut update)?;
    let mut report = PoolReport { rows: n, curve, seconds: 0.0 };
    report.seconds = started.elapsed().as_secs_f64();
    Ok((pool, report))
}

/// `mask` `[b, s]` with each token hidden with probability `share`; a sentence that would
/// lose every token keeps them all (an empty sentence has no vector).
fn drop_tokens(mask: &Tensor, share: f64, rng: &mut ChaCha8Rng) -> Result<Tensor, EncoderError> {
    let rows = mask.to_vec2::<u32>()?;
    let kept: Vec<u32> = rows
        .iter()
        .flat_map(|row| {
            let dropped: Vec<u32> =
                row.iter().map(|&m| m * u32::from(rng.gen::<f64>() >= share)).collect();
            if dropped.contains(&1) {
                dropped
            } else {
                row.clone()
            }
        })
        .collect();
    Ok(Tensor::from_vec(kept, mask.dims2()?, mask.device())?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn token_dropout_hides_about_its_share_and_never_a_whole_sentence() {
        let dev = Device::Cpu;
        let mut rows = vec![vec![1u32; 8]; 400];
        rows[0] = vec![1, 0, 0, 0, 0, 0, 0, 0];
        let mask = Tensor::new(rows, &dev).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let dropped = drop_tokens(&mask, 0.25, &mut rng).unwrap().to_vec2::<u32>().unwrap();
        // A one-token sentence keeps its token; padding stays padding.
        assert_eq!(dropped[0], vec![1, 0, 0, 0, 0, 0, 0, 0]);
        let kept: u32 = dropped[1..].iter().flatten().sum();
        let share_hidden = 1.0 - f64::from(kept) / (399.0 * 8.0);
        assert!((share_hidden - 0.25).abs() < 0.03, "{share_hidden}");
        assert!(dropped.iter().all(|r| r.contains(&1)));
        let again = drop_tokens(&mask, 0.25, &mut ChaCha8Rng::seed_from_u64(7)).unwrap();
        assert_eq!(again.to_vec2::<u32>().unwrap(), dropped, "seeded");
    }
}
