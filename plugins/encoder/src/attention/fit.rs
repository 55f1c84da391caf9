//! Training the pool jointly with a goal decoder: the token states of every training
//! sentence are computed once (the encoder is frozen), then shuffled minibatches go through
//! pool -> sentence vector -> decoder, MSE on the goals, AdamW on both.

use candle_core::{Device, Tensor};
use candle_nn::{AdamW, Optimizer, ParamsAdamW};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::{AttentionPool, PoolConfig};
use crate::error::EncoderError;
use crate::joint::{self, JointCurve};
use crate::probe::net::Mlp;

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
    let predict = |idx: &Tensor| {
        let (layers, mask) = batch(idx)?;
        decoder.forward(&sentence(&layers, &mask, &pool)?)
    };
    let mut update = |loss: &Tensor| Ok(opt.backward_step(loss)?);
    let what = ("attention pool", "lower train.lr");
    let curve = joint::train(t, y, &mut rng, what, &predict, &mut update)?;
    let mut report = PoolReport { rows: n, curve, seconds: 0.0 };
    report.seconds = started.elapsed().as_secs_f64();
    Ok((pool, report))
}
