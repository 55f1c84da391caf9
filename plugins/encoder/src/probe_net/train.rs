//! Training the decoder: shuffled minibatches, MSE, AdamW; validation rows (if given) scored
//! every `eval_every` epochs for the report, never used for the updates.

use candle_core::{Device, Tensor};
use candle_nn::{AdamW, Optimizer, ParamsAdamW};
use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::net::Mlp;
use super::{Bounds, ProbeConfig};
use crate::error::EncoderError;

/// What training reports (as JSON to the host).
#[derive(Debug, Default, Serialize)]
pub struct TrainReport {
    /// The epochs at which the curves were sampled.
    pub epochs: Vec<usize>,
    /// Mean training MSE over that epoch's batches.
    pub train_loss: Vec<f32>,
    /// Mean Euclidean error on the validation rows (empty without them).
    pub val_mean_dist: Vec<f32>,
    /// Mean Euclidean error on the training rows at the end.
    pub final_train_mean_dist: f32,
    /// Updates made.
    pub steps: usize,
    /// Wall time, seconds.
    pub seconds: f64,
}

/// Mean Euclidean row distance between `pred` and `target` `[n, d]`.
pub fn mean_dist(pred: &Tensor, target: &Tensor) -> Result<f32, EncoderError> {
    Ok((pred - target)?.sqr()?.sum(1)?.sqrt()?.mean_all()?.to_scalar::<f32>()?)
}

/// The decoder's outputs for `x`, clamped to `bounds` if given (what it will predict).
fn predicted(net: &Mlp, x: &Tensor, bounds: Option<&Bounds>) -> Result<Tensor, EncoderError> {
    let raw = net.forward(x)?;
    match bounds {
        Some(b) => b.clamp_tensor(&raw),
        None => Ok(raw),
    }
}

/// Train a fresh decoder on `x` `[n, in]` -> `y` `[n, out]`. The loss is on the raw outputs
/// (a clamped output has no gradient); the reported distances are on what it will predict,
/// clamped to `bounds` when given.
pub fn fit(
    cfg: &ProbeConfig,
    x: &Tensor,
    y: &Tensor,
    val: Option<(&Tensor, &Tensor)>,
    bounds: Option<&Bounds>,
    dev: &Device,
) -> Result<(Mlp, TrainReport), EncoderError> {
    let started = std::time::Instant::now();
    let (n, in_dim) = x.dims2()?;
    let out_dim = y.dims2()?.1;
    let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
    let net = Mlp::init(cfg, in_dim, out_dim, &mut rng, dev)?;
    let vars = net.vars();
    let params = ParamsAdamW { lr: cfg.lr, weight_decay: cfg.weight_decay, ..Default::default() };
    let mut opt = AdamW::new(vars, params)?;
    let mut report = TrainReport::default();
    let mut order: Vec<u32> = (0..n as u32).collect();
    for epoch in 1..=cfg.epochs {
        order.shuffle(&mut rng);
        let mut loss_sum = 0.0f32;
        let mut batches = 0usize;
        for chunk in order.chunks(cfg.batch_size) {
            let idx = Tensor::new(chunk, dev)?;
            let (bx, by) = (x.index_select(&idx, 0)?, y.index_select(&idx, 0)?);
            let loss = (net.forward(&bx)? - by)?.sqr()?.mean_all()?;
            opt.backward_step(&loss)?;
            loss_sum += loss.to_scalar::<f32>()?;
            batches += 1;
        }
        report.steps += batches;
        if epoch % cfg.eval_every == 0 || epoch == cfg.epochs {
            report.epochs.push(epoch);
            report.train_loss.push(loss_sum / batches.max(1) as f32);
            if let Some((vx, vy)) = val {
                report.val_mean_dist.push(mean_dist(&predicted(&net, vx, bounds)?, vy)?);
            }
        }
    }
    report.final_train_mean_dist = mean_dist(&predicted(&net, x, bounds)?, y)?;
    report.seconds = started.elapsed().as_secs_f64();
    Ok((net, report))
}
