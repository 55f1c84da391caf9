//! Shared test helpers: small configs, seeded random inputs and the literal reference network.
#![allow(dead_code)]

use candle_core::{Device, Tensor, D};
use murmur_policy_model::network::GraphQ;
use murmur_policy_model::ModelConfig;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A small config (fast in debug builds); keys in `extra` override the base.
pub fn small_config(extra: &str) -> ModelConfig {
    let mut t: toml::Table =
        toml::from_str("obs_dim = 4\ntask_dim = 6\nactions = 5\nhidden = 16\nensemble = 2")
            .expect("base");
    t.extend(toml::from_str::<toml::Table>(extra).expect("extra"));
    ModelConfig::parse(&toml::to_string(&t).expect("toml")).expect("small config")
}

/// Uniform values in (-scale, scale).
pub fn random(n: usize, scale: f32, seed: u64) -> Vec<f32> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n).map(|_| rng.gen_range(-scale..scale)).collect()
}

fn leaky(x: &Tensor, slope: f64) -> Tensor {
    x.maximum(&(x * slope).expect("scale")).expect("leaky")
}

/// B(x) of member `e` with stock candle ops on `[.., H]` input.
fn block_fn(
    u: &Tensor,
    bias: &Tensor,
    gamma: &Tensor,
    beta: &Tensor,
    e: usize,
    net: &GraphQ,
) -> Tensor {
    let u = u.broadcast_add(&bias.get(e).expect("bias")).expect("add");
    let y = candle_nn::ops::layer_norm_slow(
        &u,
        &gamma.get(e).expect("g"),
        &beta.get(e).expect("b"),
        net.act.eps,
    )
    .expect("norm");
    leaky(&y, f64::from(net.act.slope))
}

/// The graph layer of member `e` in its literal form: every pair's concatenation
/// `o_i || z_i || o_j || z_j` times the full weight `[W1 W2 W3 W4]`. Returns `[B, n, H]`.
pub fn literal_pair(
    net: &GraphQ,
    e: usize,
    obs: &Tensor,
    tasks: &Tensor,
    b: usize,
    n: usize,
) -> Tensor {
    let h = net.pair_bias.dim(1).expect("h");
    let po = net.pair_obs.get(e).expect("po");
    let pt = net.pair_task.get(e).expect("pt");
    let w = Tensor::cat(
        &[
            po.narrow(0, 0, h).expect("w1"),
            pt.narrow(0, 0, h).expect("w2"),
            po.narrow(0, h, h).expect("w3"),
            pt.narrow(0, h, h).expect("w4"),
        ],
        1,
    )
    .expect("w");
    let x = Tensor::cat(&[obs, tasks], 1).expect("x").reshape((b, n, ())).expect("x3");
    let d = x.dim(2).expect("d");
    let xi = x.unsqueeze(2).expect("xi").broadcast_as((b, n, n, d)).expect("bi");
    let xj = x.unsqueeze(1).expect("xj").broadcast_as((b, n, n, d)).expect("bj");
    let pairs = Tensor::cat(&[xi, xj], 3).expect("pairs"); // [B, i, j, 2d]
    let flat = pairs.contiguous().expect("c").reshape((b * n * n, 2 * d)).expect("flat");
    let u = flat.matmul(&w.t().expect("wt")).expect("mm").reshape((b, n, n, h)).expect("u");
    block_fn(&u, &net.pair_bias, &net.pair_norm_weight, &net.pair_norm_bias, e, net)
        .mean(2)
        .expect("mean")
}

/// The whole network of member `e`, literal form: `[B * n, actions]`.
pub fn literal_q(
    net: &GraphQ,
    e: usize,
    obs: &Tensor,
    tasks: &Tensor,
    b: usize,
    n: usize,
) -> Tensor {
    let mut x = literal_pair(net, e, obs, tasks, b, n).reshape((b * n, ())).expect("flat");
    for blk in &net.blocks {
        let u = x.matmul(&blk.weight.get(e).expect("w").t().expect("t")).expect("mm");
        x = block_fn(&u, &blk.bias, &blk.norm_weight, &blk.norm_bias, e, net);
    }
    let out = x
        .matmul(&net.head_weight.get(e).expect("hw").t().expect("t"))
        .expect("head")
        .broadcast_add(&net.head_bias.get(e).expect("hb"))
        .expect("hb");
    let a = out.dim(1).expect("a") - 1;
    let v = out.narrow(1, 0, 1).expect("v");
    let adv = out.narrow(1, 1, a).expect("adv");
    v.broadcast_add(&adv.broadcast_sub(&adv.mean_keepdim(D::Minus1).expect("m")).expect("c"))
        .expect("q")
}

/// Largest absolute difference.
pub fn max_diff(a: &Tensor, b: &Tensor) -> f32 {
    (a - b)
        .expect("sub")
        .abs()
        .expect("abs")
        .flatten_all()
        .expect("f")
        .max(0)
        .expect("max")
        .to_scalar::<f32>()
        .expect("s")
}

/// Inputs as tensors.
pub fn tensor(v: &[f32], rows: usize) -> Tensor {
    Tensor::from_slice(v, (rows, v.len() / rows), &Device::Cpu).expect("tensor")
}

/// A batch owned by the test; `view()` lends it to a training step.
pub struct Batch {
    pub batch: usize,
    pub agents: usize,
    pub obs: Vec<f32>,
    pub next_obs: Vec<f32>,
    pub tasks: Vec<f32>,
    pub actions: Vec<u32>,
    pub rewards: Vec<f32>,
    pub dones: Vec<f32>,
}

impl Batch {
    /// Random states, tasks from a pool of 4, random actions; rewards and dones zero.
    pub fn random(batch: usize, agents: usize, actions: u32, seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let rows = batch * agents;
        let pool = random(4 * 6, 1.0, 99);
        Self {
            batch,
            agents,
            obs: (0..rows * 4).map(|_| rng.gen_range(-1.0..1.0)).collect(),
            next_obs: (0..rows * 4).map(|_| rng.gen_range(-1.0..1.0)).collect(),
            tasks: (0..rows)
                .flat_map(|_| {
                    let k = rng.gen_range(0..4);
                    pool[k * 6..(k + 1) * 6].to_vec()
                })
                .collect(),
            actions: (0..rows).map(|_| rng.gen_range(0..actions)).collect(),
            rewards: vec![0.0; rows],
            dones: vec![0.0; rows],
        }
    }

    pub fn view(&self) -> murmur_policy_api::TrainBatchView<'_> {
        murmur_policy_api::TrainBatchView {
            batch: self.batch,
            agents: self.agents,
            obs_dim: 4,
            task_dim: 6,
            obs: &self.obs,
            next_obs: &self.next_obs,
            tasks: &self.tasks,
            actions: &self.actions,
            rewards: &self.rewards,
            dones: &self.dones,
        }
    }
}

/// Ensemble-min Q of a fixed probe batch.
pub fn probe_q(model: &mut murmur_policy_model::GraphQModel) -> Vec<f32> {
    let b = Batch::random(2, 3, 5, 1234);
    let mut out = vec![0.0; 2 * 3 * 5];
    model.q_values(&b.obs, &b.tasks, 2, 3, &mut out).expect("q_values");
    out
}
