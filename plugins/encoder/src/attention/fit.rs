//! Training the pool jointly with a goal decoder: the token states of every training
//! sentence are computed once (the encoder is frozen), then shuffled minibatches go through
//! pool -> sentence vector -> decoder, MSE on the goals, AdamW on both.

use candle_core::{Device, Tensor};
use candle_nn::{AdamW, Optimizer, ParamsAdamW};
use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::{AttentionPool, PoolConfig};
use crate::error::EncoderError;
use crate::probe::net::Mlp;
use crate::probe::train::mean_dist;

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
    /// Epochs at which the loss was sampled.
    pub epochs: Vec<usize>,
    /// Mean training MSE over that epoch's batches.
    pub train_loss: Vec<f32>,
    /// Mean goal error of the joint decoder on the training rows at the end, metres.
    pub final_train_mean_dist: f32,
    /// Updates made.
    pub steps: usize,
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
    let pool = AttentionPool::init(feature_dim, cfg.hidden, &mut rng, dev)?
        .with_mean_share(cfg.mean_share);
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
    let mut report = PoolReport { rows: n, ..Default::default() };
    let mut order: Vec<u32> = (0..n as u32).collect();
    for epoch in 1..=t.epochs {
        order.shuffle(&mut rng);
        let (mut loss_sum, mut batches) = (0.0f32, 0usize);
        for chunk in order.chunks(t.batch_size) {
            let idx = Tensor::new(chunk, dev)?;
            let (layers, mask) = batch(&idx)?;
            let pred = decoder.forward(&sentence(&layers, &mask, &pool)?)?;
            let loss = (pred - y.index_select(&idx, 0)?)?.sqr()?.mean_all()?;
            opt.backward_step(&loss)?;
            let l = loss.to_scalar::<f32>()?;
            if !l.is_finite() {
                return Err(EncoderError::Config(format!(
                    "attention pool: training diverged at epoch {epoch} (loss {l}); lower train.lr"
                )));
            }
            loss_sum += l;
            batches += 1;
        }
        report.steps += batches;
        if epoch % t.eval_every == 0 || epoch == t.epochs {
            report.epochs.push(epoch);
            report.train_loss.push(loss_sum / batches.max(1) as f32);
        }
    }
    let mut dists = Vec::new();
    for chunk in (0..n as u32).collect::<Vec<_>>().chunks(256) {
        let idx = Tensor::new(chunk, dev)?;
        let (layers, mask) = batch(&idx)?;
        let pred = decoder.forward(&sentence(&layers, &mask, &pool)?)?;
        dists.push(mean_dist(&pred, &y.index_select(&idx, 0)?)? * chunk.len() as f32);
    }
    report.final_train_mean_dist = dists.iter().sum::<f32>() / n.max(1) as f32;
    report.seconds = started.elapsed().as_secs_f64();
    Ok((pool, report))
}
