//! The decoder network: `blocks` x (Linear -> LayerNorm -> LeakyReLU), then a Linear output.
//! Parameters are candle `Var`s initialised from a seeded generator (PyTorch's default
//! uniform(+-1/sqrt(fan_in)) for Linear, ones/zeros for LayerNorm), so a seed reproduces a run.

use std::collections::HashMap;

use candle_core::{Device, Tensor, Var, D};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::ProbeConfig;
use crate::error::EncoderError;

/// A linear layer `y = x W^T + b`, `W` `[out, in]`.
struct Linear {
    w: Var,
    b: Var,
}

impl Linear {
    fn init(
        rng: &mut ChaCha8Rng,
        inp: usize,
        out: usize,
        dev: &Device,
    ) -> Result<Self, EncoderError> {
        let bound = 1.0 / (inp as f32).sqrt();
        let mut draw =
            |n: usize| (0..n).map(|_| rng.gen_range(-bound..bound)).collect::<Vec<f32>>();
        Ok(Self {
            w: Var::from_tensor(&Tensor::from_vec(draw(out * inp), (out, inp), dev)?)?,
            b: Var::from_tensor(&Tensor::from_vec(draw(out), out, dev)?)?,
        })
    }

    fn forward(&self, x: &Tensor) -> Result<Tensor, EncoderError> {
        Ok(x.matmul(&self.w.as_tensor().t()?)?.broadcast_add(self.b.as_tensor())?)
    }
}

/// LayerNorm over the last dimension, written with differentiable primitives.
struct Norm {
    gamma: Var,
    beta: Var,
    eps: f64,
}

impl Norm {
    fn init(width: usize, eps: f64, dev: &Device) -> Result<Self, EncoderError> {
        Ok(Self {
            gamma: Var::from_tensor(&Tensor::ones(width, candle_core::DType::F32, dev)?)?,
            beta: Var::from_tensor(&Tensor::zeros(width, candle_core::DType::F32, dev)?)?,
            eps,
        })
    }

    fn forward(&self, x: &Tensor) -> Result<Tensor, EncoderError> {
        let centred = x.broadcast_sub(&x.mean_keepdim(D::Minus1)?)?;
        let var = centred.sqr()?.mean_keepdim(D::Minus1)?;
        let normed = centred.broadcast_div(&(var + self.eps)?.sqrt()?)?;
        Ok(normed.broadcast_mul(self.gamma.as_tensor())?.broadcast_add(self.beta.as_tensor())?)
    }
}

/// The decoder.
pub struct Mlp {
    blocks: Vec<(Linear, Norm)>,
    head: Linear,
    slope: f64,
}

impl Mlp {
    /// Fresh weights for `in_dim -> out_dim`.
    pub fn init(
        cfg: &ProbeConfig,
        in_dim: usize,
        out_dim: usize,
        rng: &mut ChaCha8Rng,
        dev: &Device,
    ) -> Result<Self, EncoderError> {
        let mut blocks = Vec::with_capacity(cfg.blocks);
        let mut width = in_dim;
        for _ in 0..cfg.blocks {
            blocks.push((
                Linear::init(rng, width, cfg.hidden, dev)?,
                Norm::init(cfg.hidden, cfg.layer_norm_eps, dev)?,
            ));
            width = cfg.hidden;
        }
        let head = Linear::init(rng, width, out_dim, dev)?;
        Ok(Self { blocks, head, slope: cfg.leaky_slope })
    }

    /// `[n, in_dim] -> [n, out_dim]`.
    pub fn forward(&self, x: &Tensor) -> Result<Tensor, EncoderError> {
        let mut h = x.clone();
        for (lin, norm) in &self.blocks {
            let z = norm.forward(&lin.forward(&h)?)?;
            // LeakyReLU as relu(z) - slope * relu(-z): both parts have gradients in candle.
            h = (z.relu()? - (z.neg()?.relu()? * self.slope)?)?;
        }
        self.head.forward(&h)
    }

    /// Every parameter with its name (the safetensors keys).
    pub fn named_vars(&self) -> Vec<(String, &Var)> {
        let mut v = Vec::new();
        for (i, (lin, norm)) in self.blocks.iter().enumerate() {
            v.push((format!("blocks.{i}.linear.weight"), &lin.w));
            v.push((format!("blocks.{i}.linear.bias"), &lin.b));
            v.push((format!("blocks.{i}.norm.weight"), &norm.gamma));
            v.push((format!("blocks.{i}.norm.bias"), &norm.beta));
        }
        v.push(("head.weight".into(), &self.head.w));
        v.push(("head.bias".into(), &self.head.b));
        v
    }

    /// Overwrite every parameter from `tensors` (names as [`Mlp::named_vars`]); shapes must match.
    pub fn set_from(&self, tensors: &HashMap<String, Tensor>) -> Result<(), String> {
        for (name, var) in self.named_vars() {
            let t = tensors.get(&name).ok_or_else(|| format!("no tensor `{name}`"))?;
            if t.dims() != var.dims() {
                return Err(format!(
                    "`{name}` has shape {:?}, the config implies {:?}",
                    t.dims(),
                    var.dims()
                ));
            }
            var.set(t).map_err(|e| format!("`{name}`: {e}"))?;
        }
        Ok(())
    }
}
