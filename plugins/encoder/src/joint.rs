//! The loop the attention pool and fine-tuning share: a part of the encoder trained jointly
//! with a goal decoder, MSE to the goals over shuffled minibatches, the loss sampled every
//! `eval_every` epochs, and the decoder's final goal error on the training rows.

use candle_core::Tensor;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::error::EncoderError;
use crate::probe_net::train::mean_dist;
use crate::probe_net::ProbeConfig;

/// What a joint training run reports.
#[derive(Debug, Default, Serialize)]
pub struct JointCurve {
    /// Epochs at which the loss was sampled.
    pub epochs: Vec<usize>,
    /// Mean training MSE over that epoch's batches.
    pub train_loss: Vec<f32>,
    /// Mean goal error of the joint decoder on the training rows at the end, metres.
    pub final_train_mean_dist: f32,
    /// Updates made.
    pub steps: usize,
}

/// Train on targets `y` `[n, out]` with `t`'s schedule. `predict(idx, training)` is the
/// decoder's `[b, out]` output for training rows `idx` through the part being trained
/// (`training` is false for the final score, so regularisers like dropout stay off); `update(loss)`
/// takes one optimiser step. A loss that stops being finite is an error naming `what` and
/// `hint` (what to lower).
pub fn train(
    t: &ProbeConfig,
    y: &Tensor,
    rng: &mut ChaCha8Rng,
    (what, hint): (&str, &str),
    predict: &dyn Fn(&Tensor, bool) -> Result<Tensor, EncoderError>,
    update: &mut dyn FnMut(&Tensor) -> Result<(), EncoderError>,
) -> Result<JointCurve, EncoderError> {
    let (n, dev) = (y.dims2()?.0, y.device());
    let mut curve = JointCurve::default();
    let mut order: Vec<u32> = (0..n as u32).collect();
    for epoch in 1..=t.epochs {
        order.shuffle(rng);
        let (mut loss_sum, mut batches) = (0.0f32, 0usize);
        for chunk in order.chunks(t.batch_size) {
            let idx = Tensor::new(chunk, dev)?;
            let loss = (predict(&idx, true)? - y.index_select(&idx, 0)?)?.sqr()?.mean_all()?;
            update(&loss)?;
            let l = loss.to_scalar::<f32>()?;
            if !l.is_finite() {
                return Err(EncoderError::Config(format!(
                    "{what}: training diverged at epoch {epoch} (loss {l}); {hint}"
                )));
            }
            loss_sum += l;
            batches += 1;
        }
        curve.steps += batches;
        if epoch % t.eval_every == 0 || epoch == t.epochs {
            curve.epochs.push(epoch);
            curve.train_loss.push(loss_sum / batches.max(1) as f32);
        }
    }
    let mut dist = 0.0f32;
    for chunk in (0..n as u32).collect::<Vec<_>>().chunks(256) {
        let idx = Tensor::new(chunk, dev)?;
        dist += mean_dist(&predict(&idx, false)?, &y.index_select(&idx, 0)?)? * chunk.len() as f32;
    }
    curve.final_train_mean_dist = dist / n.max(1) as f32;
    Ok(curve)
}
