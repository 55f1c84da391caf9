//! The latent-space probe: the paper's decoder from a task vector to its 2-D goal, trained
//! and run here with candle (the host sees only flat buffers through the encoder contract).

mod bounds;
mod dot_f16;
pub(crate) mod io;
pub(crate) mod net;
mod plain;
pub(crate) mod train;

use candle_core::{Device, Tensor};
use murmur_policy_api::encoder::{Probe, ProbeDataView};
use murmur_policy_api::PluginError;

use crate::error::EncoderError;

pub use bounds::Bounds;
pub use murmur_encoder_config::ProbeConfig;
pub use train::TrainReport;

use net::Mlp;
use plain::PlainMlp;

/// Up to this many rows are decoded by the plain-array forward pass (a sentence or a
/// few); more go through candle, whose matmuls win on large batches.
const PLAIN_ROWS: usize = 16;

/// A trained decoder.
pub struct MlpProbe {
    cfg: ProbeConfig,
    net: Mlp,
    /// The same weights as plain arrays (none when they do not fit f16: then candle
    /// decodes every batch).
    plain: Option<PlainMlp>,
    /// The training targets' box (`bounded = true` only).
    bounds: Option<Bounds>,
    in_dim: usize,
    out_dim: usize,
    device: Device,
}

fn matrix(v: &[f32], width: usize, dev: &Device) -> Result<Tensor, candle_core::Error> {
    Tensor::from_slice(v, (v.len() / width.max(1), width), dev)
}

impl MlpProbe {
    /// Train on `data` with `cfg`.
    pub fn train(
        cfg: ProbeConfig,
        data: &ProbeDataView<'_>,
    ) -> Result<(Self, TrainReport), EncoderError> {
        let device = Device::Cpu;
        let x = matrix(data.x, data.in_dim, &device)?;
        let y = matrix(data.y, data.out_dim, &device)?;
        let val = if data.val_x.is_empty() {
            None
        } else {
            Some((
                matrix(data.val_x, data.in_dim, &device)?,
                matrix(data.val_y, data.out_dim, &device)?,
            ))
        };
        let val = val.as_ref().map(|(a, b)| (a, b));
        let bounds =
            if cfg.bounded { Some(Bounds::of_targets(data.y, data.out_dim)?) } else { None };
        let (net, report) = crate::threads::limited(cfg.threads, || {
            train::fit(&cfg, &x, &y, val, bounds.as_ref(), &device)
        })?;
        Ok((Self::new(cfg, net, bounds, (data.in_dim, data.out_dim), device)?, report))
    }

    /// `dims` = (in, out).
    fn new(
        cfg: ProbeConfig,
        net: Mlp,
        bounds: Option<Bounds>,
        dims: (usize, usize),
        device: Device,
    ) -> Result<Self, EncoderError> {
        let (in_dim, out_dim) = dims;
        Ok(Self { cfg, plain: net.to_plain()?, net, bounds, in_dim, out_dim, device })
    }

    /// Decode `x` (`rows * in_dim`) into `rows * out_dim` values.
    pub fn decode(&self, x: &[f32]) -> Result<Vec<f32>, EncoderError> {
        let mut out = self.decode_raw(x)?;
        if let Some(b) = &self.bounds {
            b.clamp_rows(&mut out);
        }
        Ok(out)
    }

    /// The network's outputs, before any bounds.
    fn decode_raw(&self, x: &[f32]) -> Result<Vec<f32>, EncoderError> {
        let few = x.len() <= PLAIN_ROWS * self.in_dim && x.len().is_multiple_of(self.in_dim.max(1));
        if let (true, Some(plain)) = (few, &self.plain) {
            return Ok(plain.forward(x, self.in_dim));
        }
        let t = matrix(x, self.in_dim, &self.device)?;
        crate::threads::limited(self.cfg.threads, || {
            Ok(self.net.forward(&t)?.flatten_all()?.to_vec1::<f32>()?)
        })
    }
}

impl Probe for MlpProbe {
    fn fit(config: &str, data: &ProbeDataView<'_>) -> Result<(Self, String), PluginError> {
        let cfg = ProbeConfig::parse(config).map_err(EncoderError::from)?;
        let (probe, report) = Self::train(cfg, data)?;
        let json = serde_json::to_string(&report).map_err(PluginError::msg)?;
        Ok((probe, json))
    }

    fn in_dim(&self) -> usize {
        self.in_dim
    }

    fn out_dim(&self) -> usize {
        self.out_dim
    }

    fn predict(&mut self, x: &[f32], out: &mut [f32]) -> Result<(), PluginError> {
        let v = self.decode(x)?;
        if v.len() != out.len() {
            return Err(PluginError(format!(
                "probe predict: {} outputs for a buffer of {}",
                v.len(),
                out.len()
            )));
        }
        out.copy_from_slice(&v);
        Ok(())
    }

    fn describe(&self) -> String {
        io::Meta::of(self).to_json()
    }

    fn save(&self, dir: &str) -> Result<(), PluginError> {
        Ok(io::save(self, std::path::Path::new(dir))?)
    }

    fn load(dir: &str) -> Result<Self, PluginError> {
        Ok(io::load(std::path::Path::new(dir))?)
    }
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;

    use super::*;

    #[test]
    fn a_decoder_beyond_the_f16_range_decodes_a_row_with_candle() {
        let dev = Device::Cpu;
        let cfg = ProbeConfig::default();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let mut net = Mlp::init(&cfg, 8, 2, &mut rng, &dev).unwrap();
        // Copies: a variable cannot be set from its own storage.
        let mut state: std::collections::HashMap<_, _> =
            net.state().unwrap().into_iter().map(|(k, v)| (k, v.copy().unwrap())).collect();
        let key = state.keys().find(|k| k.starts_with("head") && k.ends_with("weight")).cloned();
        let w = state.get_mut(&key.unwrap()).unwrap();
        *w = (w.ones_like().unwrap() * 1e5).unwrap();
        net.set_from(&state).unwrap();
        let probe = MlpProbe::new(cfg, net, None, (8, 2), dev.clone()).unwrap();
        assert!(probe.plain.is_none(), "1e5 does not fit f16");
        let row = [0.1f32; 8];
        let one = probe.decode(&row).unwrap();
        let want = probe.net.forward(&matrix(&row, 8, &dev).unwrap()).unwrap();
        assert_eq!(one, want.flatten_all().unwrap().to_vec1::<f32>().unwrap());
        assert!(one.iter().all(|v| v.is_finite()));
    }
}
