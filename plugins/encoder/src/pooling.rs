//! Turning token states into one sentence vector, as sentence-transformers' Pooling module
//! does: the mode comes from the model's pooling config (MiniLM: mean; BGE: CLS).

use std::path::Path;

use candle_core::{DType, Tensor, D};
use serde::{Deserialize, Serialize};

use crate::error::EncoderError;

/// A pooling mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Pooling {
    /// Mean over the attention-masked tokens.
    Mean,
    /// The first ([CLS]) token's state.
    Cls,
    /// Element-wise max over the masked tokens.
    Max,
    /// Sum over masked tokens divided by sqrt(token count).
    MeanSqrtLen,
}

impl Pooling {
    /// Read a sentence-transformers pooling config: exactly one mode must be on.
    pub fn from_config(path: &Path, v: &serde_json::Value) -> Result<Self, EncoderError> {
        let on = |key: &str| v.get(key).and_then(serde_json::Value::as_bool).unwrap_or(false);
        let modes = [
            ("pooling_mode_mean_tokens", Pooling::Mean),
            ("pooling_mode_cls_token", Pooling::Cls),
            ("pooling_mode_max_tokens", Pooling::Max),
            ("pooling_mode_mean_sqrt_len_tokens", Pooling::MeanSqrtLen),
        ];
        let chosen: Vec<Pooling> = modes.iter().filter(|(k, _)| on(k)).map(|(_, p)| *p).collect();
        match chosen.as_slice() {
            [one] => Ok(*one),
            _ => Err(EncoderError::Corrupt {
                path: path.to_path_buf(),
                msg: format!(
                    "{} pooling modes are on; exactly one of pooling_mode_mean_tokens, \
                     pooling_mode_cls_token, pooling_mode_max_tokens, \
                     pooling_mode_mean_sqrt_len_tokens must be true",
                    chosen.len()
                ),
            }),
        }
    }

    /// Pool `states` `[batch, seq, hidden]` under `mask` `[batch, seq]` (1 = token, 0 = pad)
    /// into `[batch, hidden]`.
    pub fn apply(self, states: &Tensor, mask: &Tensor) -> Result<Tensor, EncoderError> {
        let m = mask.to_dtype(DType::F32)?.unsqueeze(D::Minus1)?; // [b, s, 1]
        let count = || -> Result<Tensor, EncoderError> { Ok(m.sum(1)?.clamp(1e-9f32, f32::MAX)?) };
        let summed = || -> Result<Tensor, EncoderError> { Ok(states.broadcast_mul(&m)?.sum(1)?) };
        Ok(match self {
            Pooling::Mean => summed()?.broadcast_div(&count()?)?,
            Pooling::MeanSqrtLen => summed()?.broadcast_div(&count()?.sqrt()?)?,
            Pooling::Cls => states.narrow(1, 0, 1)?.squeeze(1)?,
            Pooling::Max => {
                // Padding gets a very negative value so it never wins (as sentence-transformers).
                let neg = ((m.ones_like()? - &m)? * -1e9f64)?;
                states.broadcast_add(&neg)?.max(1)?
            }
        })
    }
}

/// Divide each row by its L2 norm (rows of zeros stay zero).
pub fn l2_normalize(x: &Tensor) -> Result<Tensor, EncoderError> {
    let norm = x.sqr()?.sum_keepdim(D::Minus1)?.sqrt()?.clamp(1e-12f32, f32::MAX)?;
    Ok(x.broadcast_div(&norm)?)
}
