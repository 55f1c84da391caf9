//! Turning token states into one sentence vector, as sentence-transformers' Pooling module
//! does: the mode comes from the model's pooling config (MiniLM: mean; BGE: CLS).

use std::path::Path;

use candle_core::{DType, Tensor, D};

use crate::error::EncoderError;

pub use murmur_encoder_config::Pooling;

/// What the plugin does with a [`Pooling`] mode (the mode itself is the settings schema's).
pub trait PoolTokens: Sized {
    /// Read a sentence-transformers pooling config: exactly one mode must be on.
    fn from_config(path: &Path, v: &serde_json::Value) -> Result<Self, EncoderError>;
    /// Pool `states` `[batch, seq, hidden]` under `mask` `[batch, seq]` (1 = token, 0 = pad)
    /// into `[batch, hidden]`.
    fn apply(self, states: &Tensor, mask: &Tensor) -> Result<Tensor, EncoderError>;
}

impl PoolTokens for Pooling {
    fn from_config(path: &Path, v: &serde_json::Value) -> Result<Self, EncoderError> {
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

    fn apply(self, states: &Tensor, mask: &Tensor) -> Result<Tensor, EncoderError> {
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
