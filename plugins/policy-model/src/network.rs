//! The graph Q network, every ensemble member at once.
//!
//! Parameters are stacked over the ensemble (leading dimension `E`), so each layer is one
//! batched matmul for all members. The graph layer's weight over `o_i || z_i || o_j || z_j`
//! is stored split by input: `pair.obs_weight [E, 2H, obs_dim]` and `pair.task_weight
//! [E, 2H, task_dim]`, rows `0..H` acting on agent i (W1, W2) and rows `H..2H` on neighbour j
//! (W3, W4). Then `W x = W1 o_i + W2 z_i + W3 o_j + W4 z_j` is built from per-agent products,
//! and the task part `task_products` depends on the task alone (cacheable for acting).

use std::collections::HashMap;

use candle_core::{Device, Tensor, D};
use candle_nn::VarBuilder;

use crate::config::ModelConfig;
use crate::ln_leaky::Act;
use crate::{composed, fused};

/// How a parameter starts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Init {
    /// Uniform in `(-b, b)`: PyTorch's Linear default `b = 1/sqrt(fan_in)`.
    Uniform(f32),
    /// Every element the same.
    Const(f32),
}

/// One parameter: name, shape, initialisation.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamSpec {
    /// Full name in the checkpoint (`q.` prefix).
    pub name: String,
    /// Shape.
    pub shape: Vec<usize>,
    /// Initialisation.
    pub init: Init,
}

/// The block names after the graph layer.
pub const BLOCKS: [&str; 2] = ["block1", "block2"];

/// Every parameter of the network, in a fixed order (initialisation draws in this order).
pub fn param_specs(cfg: &ModelConfig) -> Vec<ParamSpec> {
    let (e, h, a) = (cfg.ensemble, cfg.hidden, cfg.actions);
    let pair_fan_in = 2 * (cfg.obs_dim + cfg.task_dim);
    let lin = |fan_in: usize| Init::Uniform(1.0 / (fan_in as f32).sqrt());
    let spec = |name: String, shape: Vec<usize>, init| ParamSpec { name, shape, init };
    let mut out = vec![
        spec("q.pair.obs_weight".into(), vec![e, 2 * h, cfg.obs_dim], lin(pair_fan_in)),
        spec("q.pair.task_weight".into(), vec![e, 2 * h, cfg.task_dim], lin(pair_fan_in)),
    ];
    out.extend(norm_specs("q.pair", e, h, lin(pair_fan_in)));
    for b in BLOCKS {
        out.push(spec(format!("q.{b}.weight"), vec![e, h, h], lin(h)));
        out.extend(norm_specs(&format!("q.{b}"), e, h, lin(h)));
    }
    out.push(spec("q.head.weight".into(), vec![e, 1 + a, h], lin(h)));
    out.push(spec("q.head.bias".into(), vec![e, 1 + a], lin(h)));
    out
}

fn norm_specs(prefix: &str, e: usize, h: usize, bias: Init) -> [ParamSpec; 3] {
    [
        ParamSpec { name: format!("{prefix}.bias"), shape: vec![e, h], init: bias },
        ParamSpec {
            name: format!("{prefix}.norm.weight"),
            shape: vec![e, h],
            init: Init::Const(1.0),
        },
        ParamSpec {
            name: format!("{prefix}.norm.bias"),
            shape: vec![e, h],
            init: Init::Const(0.0),
        },
    ]
}

/// A block's parameters: linear weight (absent for the graph layer, whose products are built
/// outside) and the stacked `[E, 3, H]` (bias, norm weight, norm bias) the fused op takes.
#[derive(Debug, Clone)]
pub struct BlockParams {
    /// `[E, H, H]`.
    pub weight: Tensor,
    /// Linear bias `[E, H]`.
    pub bias: Tensor,
    /// LayerNorm scale `[E, H]`.
    pub norm_weight: Tensor,
    /// LayerNorm shift `[E, H]`.
    pub norm_bias: Tensor,
}

/// The fused CPU kernels where they exist, stock candle ops elsewhere.
fn pair_layer(p: &Tensor, params: &Tensor, act: Act) -> candle_core::Result<Tensor> {
    if p.device().is_cpu() {
        fused::pair(p, params, act)
    } else {
        composed::pair(p, params, act)
    }
}

fn block_layer(x: &Tensor, params: &Tensor, act: Act) -> candle_core::Result<Tensor> {
    if x.device().is_cpu() {
        fused::block(x, params, act)
    } else {
        composed::block(x, params, act)
    }
}

fn stacked(bias: &Tensor, w: &Tensor, b: &Tensor) -> candle_core::Result<Tensor> {
    Tensor::stack(&[bias, w, b], 1)
}

/// The network (online or target: it only reads the tensors it was built from).
#[derive(Debug, Clone)]
pub struct GraphQ {
    /// `[E, 2H, obs_dim]`: W1 then W3.
    pub pair_obs: Tensor,
    /// `[E, 2H, task_dim]`: W2 then W4.
    pub pair_task: Tensor,
    /// Graph-layer bias `[E, H]`.
    pub pair_bias: Tensor,
    /// Graph-layer LayerNorm scale `[E, H]`.
    pub pair_norm_weight: Tensor,
    /// Graph-layer LayerNorm shift `[E, H]`.
    pub pair_norm_bias: Tensor,
    /// The two blocks after the graph layer.
    pub blocks: Vec<BlockParams>,
    /// Dueling head `[E, 1 + actions, H]`: row 0 is the value, rows 1.. the advantages.
    pub head_weight: Tensor,
    /// `[E, 1 + actions]`.
    pub head_bias: Tensor,
    /// Activation constants.
    pub act: Act,
    ensemble: usize,
    hidden: usize,
    actions: usize,
}

impl GraphQ {
    /// Fetch every parameter from `vb` (names as in [`param_specs`], under `q`).
    pub fn new(cfg: &ModelConfig, vb: VarBuilder) -> candle_core::Result<Self> {
        let shapes: HashMap<String, Vec<usize>> =
            param_specs(cfg).into_iter().map(|s| (s.name, s.shape)).collect();
        let get = |name: &str| -> candle_core::Result<Tensor> {
            let full = format!("q.{name}");
            let shape = shapes.get(&full).cloned().unwrap_or_default();
            vb.get(shape, &full)
        };
        let blocks = BLOCKS
            .iter()
            .map(|b| {
                Ok(BlockParams {
                    weight: get(&format!("{b}.weight"))?,
                    bias: get(&format!("{b}.bias"))?,
                    norm_weight: get(&format!("{b}.norm.weight"))?,
                    norm_bias: get(&format!("{b}.norm.bias"))?,
                })
            })
            .collect::<candle_core::Result<Vec<_>>>()?;
        Ok(Self {
            pair_obs: get("pair.obs_weight")?,
            pair_task: get("pair.task_weight")?,
            pair_bias: get("pair.bias")?,
            pair_norm_weight: get("pair.norm.weight")?,
            pair_norm_bias: get("pair.norm.bias")?,
            blocks,
            head_weight: get("head.weight")?,
            head_bias: get("head.bias")?,
            act: Act { slope: cfg.leaky_slope, eps: cfg.norm_eps },
            ensemble: cfg.ensemble,
            hidden: cfg.hidden,
            actions: cfg.actions,
        })
    }

    /// Build from plain tensors (a target network).
    pub fn from_tensors(
        cfg: &ModelConfig,
        tensors: HashMap<String, Tensor>,
        device: &Device,
    ) -> candle_core::Result<Self> {
        Self::new(cfg, VarBuilder::from_tensors(tensors, candle_core::DType::F32, device))
    }

    /// Width of one row of task (or observation) products: `E * 2H`.
    pub fn product_width(&self) -> usize {
        self.ensemble * 2 * self.hidden
    }

    /// `[W2 z; W4 z]` for every member: `tasks [U, task_dim]` -> `[U, E * 2H]`.
    pub fn task_products(&self, tasks: &Tensor) -> candle_core::Result<Tensor> {
        let w = self.pair_task.reshape((self.product_width(), ()))?;
        tasks.matmul(&w.t()?)
    }

    /// `[W1 o; W3 o]` for every member: `obs [R, obs_dim]` -> `[R, E * 2H]`.
    pub fn obs_products(&self, obs: &Tensor) -> candle_core::Result<Tensor> {
        let w = self.pair_obs.reshape((self.product_width(), ()))?;
        obs.matmul(&w.t()?)
    }

    /// Q values of every member, `[E, batch * agents, actions]`, from observations
    /// `[batch * agents, obs_dim]` and the rows' task products `[batch * agents, E * 2H]`.
    pub fn forward(
        &self,
        obs: &Tensor,
        task_products: &Tensor,
        batch: usize,
        agents: usize,
    ) -> candle_core::Result<Tensor> {
        let (e, h) = (self.ensemble, self.hidden);
        let p = (self.obs_products(obs)? + task_products)?.reshape((batch, agents, e, 2 * h))?;
        let pair_params = stacked(&self.pair_bias, &self.pair_norm_weight, &self.pair_norm_bias)?;
        let mut x = pair_layer(&p, &pair_params, self.act)?.reshape((e, batch * agents, h))?;
        for b in &self.blocks {
            let y = x.matmul(&b.weight.t()?)?;
            x = block_layer(&y, &stacked(&b.bias, &b.norm_weight, &b.norm_bias)?, self.act)?;
        }
        self.dueling(&x)
    }

    /// The dueling head: value + advantage - mean advantage.
    pub fn dueling(&self, x: &Tensor) -> candle_core::Result<Tensor> {
        let out = x.matmul(&self.head_weight.t()?)?.broadcast_add(&self.head_bias.unsqueeze(1)?)?;
        let value = out.narrow(D::Minus1, 0, 1)?;
        let adv = out.narrow(D::Minus1, 1, self.actions)?;
        value.broadcast_add(&adv.broadcast_sub(&adv.mean_keepdim(D::Minus1)?)?)
    }
}
