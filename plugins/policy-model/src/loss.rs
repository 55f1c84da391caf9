//! The TD target and loss.

use candle_core::{Tensor, D};

use crate::config::{LossKind, ModelConfig};

/// `r + (1 - done) * gamma * V(s')` per row.
pub fn td_targets(rewards: &[f32], dones: &[f32], next_value: &[f32], gamma: f32) -> Vec<f32> {
    rewards.iter().zip(dones).zip(next_value).map(|((r, d), v)| r + (1.0 - d) * gamma * v).collect()
}

/// The TD loss of every member, `q_data [E, rows]` against `target [rows]`: the mean over rows
/// for each member, summed over members (each member fits the target on its own).
pub fn td_loss(q_data: &Tensor, target: &Tensor, cfg: &ModelConfig) -> candle_core::Result<Tensor> {
    let diff = q_data.broadcast_sub(&target.unsqueeze(0)?)?;
    let per = match cfg.loss {
        LossKind::Mse => diff.sqr()?,
        LossKind::Huber => {
            // 0.5 min(|d|, k)^2 + k (|d| - min(|d|, k)): quadratic inside k, linear beyond.
            let delta = f64::from(cfg.huber_delta);
            let a = diff.abs()?;
            let quad = a.clamp(0.0, delta)?;
            ((quad.sqr()? * 0.5)? + ((a - &quad)? * delta)?)?
        }
    };
    per.mean(D::Minus1)?.sum_all()
}
