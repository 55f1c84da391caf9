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

#[cfg(test)]
mod tests {
    use super::*;
    use candle_core::Device;

    #[test]
    fn targets_bootstrap_only_when_not_done() {
        let y = td_targets(&[1.0, 1.0], &[0.0, 1.0], &[2.0, 2.0], 0.5);
        assert_eq!(y, vec![2.0, 1.0]);
    }

    #[test]
    fn huber_is_quadratic_inside_delta_and_linear_beyond() {
        let dev = Device::Cpu;
        // Two members, two rows: errors 0.5 and 3 (member 0), 0 and -2 (member 1).
        let q = Tensor::new(&[[0.5f32, 3.0], [0.0, -2.0]], &dev).expect("q");
        let y = Tensor::new(&[0.0f32, 0.0], &dev).expect("y");
        let huber = ModelConfig::parse("huber_delta = 1.0").expect("cfg");
        let got = td_loss(&q, &y, &huber).expect("loss").to_scalar::<f32>().expect("s");
        // member 0: (0.125 + 2.5) / 2; member 1: (0 + 1.5) / 2.
        assert!((got - (1.3125 + 0.75)).abs() < 1e-6, "{got}");
        let mse = ModelConfig::parse("loss = \"mse\"").expect("cfg");
        let got = td_loss(&q, &y, &mse).expect("loss").to_scalar::<f32>().expect("s");
        assert!((got - ((0.25 + 9.0) / 2.0 + 4.0 / 2.0)).abs() < 1e-6, "{got}");
    }
}
