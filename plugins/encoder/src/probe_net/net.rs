//! The decoder network: `blocks` x (Linear -> LayerNorm -> LeakyReLU), then a Linear output.
//! Parameters are candle `Var`s initialised from a seeded generator (PyTorch's default
//! uniform(+-1/sqrt(fan_in)) for Linear, ones/zeros for LayerNorm), so a seed reproduces a run.

use std::collections::HashMap;

use candle_core::{Device, Tensor, Var, D};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::plain::PlainMlp;
use super::ProbeConfig;
use crate::error::EncoderError;

/// candle runs element-wise ops on tensors of 64K elements or more on a spinning thread
/// pool, which made every optimizer update cost milliseconds on a loaded 2-core machine
/// (measured: 50 ms per step instead of a few). Keeping each weight tensor below that size
/// keeps the whole update on one thread; the layer is the same function.
const MAX_PARAM_ELEMS: usize = 65_535;

/// A linear layer `y = x W^T + b`, `W` `[out, in]`, held as row blocks of `W` (see
/// [`MAX_PARAM_ELEMS`]) whose outputs are concatenated.
pub(crate) struct Linear {
    parts: Vec<Var>,
    b: Var,
    inp: usize,
}

impl Linear {
    pub(crate) fn init(
        rng: &mut ChaCha8Rng,
        inp: usize,
        out: usize,
        dev: &Device,
    ) -> Result<Self, EncoderError> {
        let bound = 1.0 / (inp as f32).sqrt();
        let mut draw =
            |n: usize| (0..n).map(|_| rng.gen_range(-bound..bound)).collect::<Vec<f32>>();
        let w = Tensor::from_vec(draw(out * inp), (out, inp), dev)?;
        let b = Var::from_tensor(&Tensor::from_vec(draw(out), out, dev)?)?;
        let mut lin = Self { parts: Vec::new(), b, inp };
        lin.parts = lin.split(&w)?;
        Ok(lin)
    }

    /// Weight and bias all zero (an output that starts at exactly 0).
    pub(crate) fn zeros(inp: usize, out: usize, dev: &Device) -> Result<Self, EncoderError> {
        let w = Tensor::zeros((out, inp), candle_core::DType::F32, dev)?;
        let b = Var::from_tensor(&Tensor::zeros(out, candle_core::DType::F32, dev)?)?;
        let mut lin = Self { parts: Vec::new(), b, inp };
        lin.parts = lin.split(&w)?;
        Ok(lin)
    }

    /// `w` `[out, inp]` as row blocks of fewer than [`MAX_PARAM_ELEMS`] elements.
    fn split(&self, w: &Tensor) -> Result<Vec<Var>, EncoderError> {
        let out = w.dims()[0];
        let rows = (MAX_PARAM_ELEMS / self.inp.max(1)).max(1);
        (0..out)
            .step_by(rows)
            .map(|r| Ok(Var::from_tensor(&w.narrow(0, r, rows.min(out - r))?.contiguous()?)?))
            .collect()
    }

    /// The whole weight `[out, in]`.
    pub(crate) fn weight(&self) -> Result<Tensor, EncoderError> {
        let parts: Vec<&Tensor> = self.parts.iter().map(Var::as_tensor).collect();
        Ok(Tensor::cat(&parts, 0)?)
    }

    /// The bias `[out]`.
    pub(crate) fn bias(&self) -> &Tensor {
        self.b.as_tensor()
    }

    pub(crate) fn forward(&self, x: &Tensor) -> Result<Tensor, EncoderError> {
        let outs = self
            .parts
            .iter()
            .map(|w| x.matmul(&w.as_tensor().t()?))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Tensor::cat(&outs, 1)?.broadcast_add(self.b.as_tensor())?)
    }

    pub(crate) fn vars(&self) -> Vec<Var> {
        self.parts.iter().cloned().chain([self.b.clone()]).collect()
    }

    /// Replace weight and bias with `w` `[out, in]` and `b` `[out]` of the same shapes.
    pub(crate) fn set(&mut self, w: &Tensor, b: &Tensor) -> Result<(), String> {
        let (ws, bs) =
            (self.weight().map_err(|e| e.to_string())?.dims().to_vec(), self.b.dims().to_vec());
        if w.dims() != ws.as_slice() || b.dims() != bs.as_slice() {
            return Err(format!(
                "shapes {:?} and {:?}, the config implies {ws:?} and {bs:?}",
                w.dims(),
                b.dims()
            ));
        }
        self.parts = self.split(w).map_err(|e| e.to_string())?;
        self.b.set(b).map_err(|e| e.to_string())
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

    /// The same decoder on plain arrays, for a few rows at a time (`None`: its weights do
    /// not fit f16).
    pub(crate) fn to_plain(&self) -> Result<Option<PlainMlp>, EncoderError> {
        let blocks = self
            .blocks
            .iter()
            .map(|(lin, norm)| {
                Ok((
                    lin.weight()?,
                    lin.bias().clone(),
                    norm.gamma.as_tensor().clone(),
                    norm.beta.as_tensor().clone(),
                    norm.eps,
                ))
            })
            .collect::<Result<Vec<_>, EncoderError>>()?;
        PlainMlp::of(&blocks, (&self.head.weight()?, self.head.bias()), self.slope)
    }

    /// Every trainable parameter (for the optimizer).
    pub fn vars(&self) -> Vec<Var> {
        let mut v = Vec::new();
        for (lin, norm) in &self.blocks {
            v.extend(lin.vars());
            v.extend([norm.gamma.clone(), norm.beta.clone()]);
        }
        v.extend(self.head.vars());
        v
    }

    fn prefixes(&self) -> Vec<String> {
        (0..self.blocks.len()).map(|i| format!("blocks.{i}")).collect()
    }

    /// The parameters by name, whole (the safetensors layout: PyTorch-style names and shapes).
    pub fn state(&self) -> Result<HashMap<String, Tensor>, EncoderError> {
        let mut m = HashMap::new();
        for (p, (lin, norm)) in self.prefixes().iter().zip(&self.blocks) {
            m.insert(format!("{p}.linear.weight"), lin.weight()?);
            m.insert(format!("{p}.linear.bias"), lin.b.as_tensor().clone());
            m.insert(format!("{p}.norm.weight"), norm.gamma.as_tensor().clone());
            m.insert(format!("{p}.norm.bias"), norm.beta.as_tensor().clone());
        }
        m.insert("head.weight".into(), self.head.weight()?);
        m.insert("head.bias".into(), self.head.b.as_tensor().clone());
        Ok(m)
    }

    /// Overwrite every parameter from `tensors` (names as [`Mlp::state`]); shapes must match.
    pub fn set_from(&mut self, tensors: &HashMap<String, Tensor>) -> Result<(), String> {
        let get = |name: String| tensors.get(&name).ok_or_else(|| format!("no tensor `{name}`"));
        let prefixes = self.prefixes();
        for (p, (lin, norm)) in prefixes.iter().zip(self.blocks.iter_mut()) {
            lin.set(get(format!("{p}.linear.weight"))?, get(format!("{p}.linear.bias"))?)
                .map_err(|e| format!("{p}.linear: {e}"))?;
            for (var, name) in [(&norm.gamma, "weight"), (&norm.beta, "bias")] {
                let t = get(format!("{p}.norm.{name}"))?;
                if t.dims() != var.dims() {
                    return Err(format!(
                        "{p}.norm.{name} has shape {:?}, expected {:?}",
                        t.dims(),
                        var.dims()
                    ));
                }
                var.set(t).map_err(|e| format!("{p}.norm.{name}: {e}"))?;
            }
        }
        self.head
            .set(get("head.weight".into())?, get("head.bias".into())?)
            .map_err(|e| format!("head: {e}"))
    }
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;

    use super::*;

    #[test]
    fn split_linear_is_one_linear() {
        let dev = Device::Cpu;
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        // 300 x 400 = 120k elements: row blocks of at most 163 rows.
        let lin = Linear::init(&mut rng, 400, 300, &dev).unwrap();
        assert_eq!(lin.parts.len(), 2);
        assert!(lin.parts.iter().all(|p| p.elem_count() <= MAX_PARAM_ELEMS));
        let x = Tensor::randn(0f32, 1.0, (5, 400), &dev).unwrap();
        let whole = x
            .matmul(&lin.weight().unwrap().t().unwrap())
            .unwrap()
            .broadcast_add(lin.b.as_tensor())
            .unwrap();
        let diff = (lin.forward(&x).unwrap() - whole).unwrap().abs().unwrap().max_all().unwrap();
        assert!(diff.to_scalar::<f32>().unwrap() < 1e-5);
    }

    #[test]
    fn no_blocks_is_a_linear_readout() {
        let dev = Device::Cpu;
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let cfg = ProbeConfig { blocks: 0, ..Default::default() };
        let mlp = Mlp::init(&cfg, 6, 2, &mut rng, &dev).unwrap();
        let (a, b) = (
            Tensor::randn(0f32, 3.0, (4, 6), &dev).unwrap(),
            Tensor::randn(0f32, 3.0, (4, 6), &dev).unwrap(),
        );
        let f = |x: &Tensor| mlp.forward(x).unwrap();
        // Affine: f(a + b) = f(a) + f(b) - f(0), so votes of summed states add up.
        let zero = a.zeros_like().unwrap();
        let lhs = f(&(&a + &b).unwrap());
        let rhs = ((f(&a) + f(&b)).unwrap() - f(&zero)).unwrap();
        let diff = (lhs - rhs).unwrap().abs().unwrap().max_all().unwrap();
        assert!(diff.to_scalar::<f32>().unwrap() < 1e-4);
        let flat = a.flatten_all().unwrap().to_vec1::<f32>().unwrap();
        let plain = mlp.to_plain().unwrap().unwrap().forward(&flat, 6);
        let want = f(&a).flatten_all().unwrap().to_vec1::<f32>().unwrap();
        assert!(plain.iter().zip(&want).all(|(p, w)| (p - w).abs() < 1e-3 * (1.0 + w.abs())));
        assert!(ProbeConfig::parse("blocks = 0").is_ok());
    }

    #[test]
    fn the_plain_forward_pass_equals_candles() {
        let dev = Device::Cpu;
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let cfg = ProbeConfig::default();
        let mut mlp = Mlp::init(&cfg, 768, 3, &mut rng, &dev).unwrap();
        // Non-trivial norms, as after training.
        for (_, norm) in &mut mlp.blocks {
            norm.gamma.set(&Tensor::randn(1f32, 0.3, 256, &dev).unwrap()).unwrap();
            norm.beta.set(&Tensor::randn(0f32, 0.3, 256, &dev).unwrap()).unwrap();
        }
        let x = Tensor::randn(0f32, 0.05, (5, 768), &dev).unwrap();
        let want = mlp.forward(&x).unwrap().flatten_all().unwrap().to_vec1::<f32>().unwrap();
        let flat = x.flatten_all().unwrap().to_vec1::<f32>().unwrap();
        let got = mlp.to_plain().unwrap().unwrap().forward(&flat, 768);
        assert_eq!(got.len(), want.len());
        for (g, w) in got.iter().zip(&want) {
            assert!((g - w).abs() < 1e-3 * (1.0 + w.abs()), "{g} vs {w}");
        }
    }
}
