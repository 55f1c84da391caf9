//! The acting path: the online network's weights copied out of candle once per weight change,
//! and a forward for a few agents in plain loops (no tensor allocation, no GEMM packing),
//! each ensemble member on its own core. Same math as `GraphQ::forward`; a test holds them
//! equal.

use rayon::prelude::*;

use crate::config::ActPrecision;
use crate::ln_leaky::{forward_acc, Act, RowParams};
use crate::matvec::{matmul_wt, F32Rows};
use crate::matvec_bf16::{matmul_wt_bf16, Bf16Rows};
use crate::network::GraphQ;

/// Rows (batch x agents) up to which acting uses this path rather than candle's GEMM.
pub const MAX_ROWS: usize = 32;

/// A block's `[H, H]` weight in the acting precision.
#[derive(Debug, Clone)]
enum BlockWeight {
    /// Row-major f32.
    F32(Vec<f32>),
    /// bf16, packed for the bf16 kernel.
    Bf16(Bf16Rows),
}

impl BlockWeight {
    fn new(w: Vec<f32>, h: usize, precision: ActPrecision) -> Self {
        match precision {
            // Without the native bf16 dot product the rounded weights would only cost
            // precision, not save time: such CPUs keep the exact f32 path.
            ActPrecision::Bf16 if crate::matvec_bf16::native() => Self::Bf16(Bf16Rows::pack(&w, h)),
            ActPrecision::F32 | ActPrecision::Bf16 => Self::F32(w),
        }
    }

    /// `y = x W^T`.
    fn apply(&self, x: &[f32], h: usize, y: &mut [f32]) {
        match self {
            Self::F32(w) => matmul_wt(x, &F32Rows { w, width: h }, y),
            Self::Bf16(w) => matmul_wt_bf16(x, w, y),
        }
    }
}

/// One member's weights as flat row-major buffers (the blocks in the acting precision).
#[derive(Debug, Clone)]
struct Member {
    /// `[2H, obs_dim]`.
    pair_obs: Vec<f32>,
    /// `[3, H]`: bias, gamma, beta.
    pair_params: Vec<f32>,
    /// Per block: weight `[H, H]`, params `[3, H]`.
    blocks: Vec<(BlockWeight, Vec<f32>)>,
    /// `[1 + actions, H]`.
    head_weight: Vec<f32>,
    /// `[1 + actions]`.
    head_bias: Vec<f32>,
}

/// Weights for acting.
#[derive(Debug, Clone)]
pub struct Snapshot {
    members: Vec<Member>,
    obs_dim: usize,
    hidden: usize,
    actions: usize,
    act: Act,
}

fn flat(t: &candle_core::Tensor) -> candle_core::Result<Vec<f32>> {
    t.flatten_all()?.to_vec1::<f32>()
}

fn params(
    bias: &candle_core::Tensor,
    g: &candle_core::Tensor,
    b: &candle_core::Tensor,
    e: usize,
) -> candle_core::Result<Vec<f32>> {
    Ok([flat(&bias.get(e)?)?, flat(&g.get(e)?)?, flat(&b.get(e)?)?].concat())
}

fn row_params(p: &[f32], h: usize) -> RowParams<'_> {
    RowParams { bias: &p[..h], gamma: &p[h..2 * h], beta: &p[2 * h..3 * h] }
}

/// `B(x + bias)` on every row of `x`, in place.
fn block_rows(x: &mut [f32], p: &[f32], h: usize, act: Act) {
    let rp = row_params(p, h);
    let mut u = vec![0f32; h];
    for row in x.chunks_exact_mut(h) {
        for ((u, x), b) in u.iter_mut().zip(row.iter()).zip(rp.bias) {
            *u = x + b;
        }
        row.fill(0.0);
        forward_acc(&u, rp, act, 1.0, row);
    }
}

impl Snapshot {
    /// Copy the network's current weights, the blocks (nearly all the bytes acting streams)
    /// in `precision`.
    pub fn of(net: &GraphQ, precision: ActPrecision) -> candle_core::Result<Self> {
        let (e, _, obs_dim) = net.pair_obs.dims3()?;
        let (_, a1, hidden) = net.head_weight.dims3()?;
        let members = (0..e)
            .map(|m| {
                Ok(Member {
                    pair_obs: flat(&net.pair_obs.get(m)?)?,
                    pair_params: params(
                        &net.pair_bias,
                        &net.pair_norm_weight,
                        &net.pair_norm_bias,
                        m,
                    )?,
                    blocks: net
                        .blocks
                        .iter()
                        .map(|b| {
                            Ok((
                                BlockWeight::new(flat(&b.weight.get(m)?)?, hidden, precision),
                                params(&b.bias, &b.norm_weight, &b.norm_bias, m)?,
                            ))
                        })
                        .collect::<candle_core::Result<_>>()?,
                    head_weight: flat(&net.head_weight.get(m)?)?,
                    head_bias: flat(&net.head_bias.get(m)?)?,
                })
            })
            .collect::<candle_core::Result<_>>()?;
        Ok(Self { members, obs_dim, hidden, actions: a1 - 1, act: net.act })
    }

    /// Ensemble-min Q `[rows, actions]` from observations `[rows, obs_dim]` and the rows' task
    /// products `[rows, E * 2H]` (rows = batch x agents).
    pub fn q_min(
        &self,
        obs: &[f32],
        task_products: &[f32],
        batch: usize,
        agents: usize,
    ) -> Vec<f32> {
        let per: Vec<Vec<f32>> = (0..self.members.len())
            .into_par_iter()
            .map(|m| self.member_q(m, obs, task_products, batch, agents))
            .collect();
        let mut out = per[0].clone();
        for q in &per[1..] {
            for (o, v) in out.iter_mut().zip(q) {
                *o = o.min(*v);
            }
        }
        out
    }

    fn member_q(
        &self,
        m: usize,
        obs: &[f32],
        task_products: &[f32],
        batch: usize,
        agents: usize,
    ) -> Vec<f32> {
        let (h, w) = (self.hidden, self.members.len() * 2 * self.hidden);
        let mem = &self.members[m];
        let rows = batch * agents;
        // Per-agent products: [W1 o; W3 o] + cached [W2 z; W4 z].
        let mut p = vec![0f32; rows * 2 * h];
        matmul_wt(obs, &F32Rows { w: &mem.pair_obs, width: self.obs_dim }, &mut p);
        for (dst, tp) in p.chunks_exact_mut(2 * h).zip(task_products.chunks_exact(w)) {
            for (d, t) in dst.iter_mut().zip(&tp[m * 2 * h..(m + 1) * 2 * h]) {
                *d += t;
            }
        }
        let mut x = self.graph_layer(&p, &mem.pair_params, batch, agents);
        let mut y = vec![0f32; rows * h];
        for (wt, bp) in &mem.blocks {
            wt.apply(&x, h, &mut y);
            block_rows(&mut y, bp, h, self.act);
            std::mem::swap(&mut x, &mut y);
        }
        let a1 = self.actions + 1;
        let mut head = vec![0f32; rows * a1];
        matmul_wt(&x, &F32Rows { w: &mem.head_weight, width: h }, &mut head);
        let mut q = Vec::with_capacity(rows * self.actions);
        for row in head.chunks_exact_mut(a1) {
            for (v, b) in row.iter_mut().zip(&mem.head_bias) {
                *v += b;
            }
            let mean_adv = row[1..].iter().sum::<f32>() / self.actions as f32;
            q.extend(row[1..].iter().map(|adv| row[0] + adv - mean_adv));
        }
        q
    }

    /// `s_i = mean_j B(P_i,self + P_j,other + bias)` for every agent of every batch row.
    fn graph_layer(&self, p: &[f32], params: &[f32], batch: usize, agents: usize) -> Vec<f32> {
        let h = self.hidden;
        let rp = row_params(params, h);
        let mut out = vec![0f32; batch * agents * h];
        let mut u = vec![0f32; h];
        let scale = 1.0 / agents as f32;
        for b in 0..batch {
            let rows = &p[b * agents * 2 * h..(b + 1) * agents * 2 * h];
            for i in 0..agents {
                let own = &rows[i * 2 * h..i * 2 * h + h];
                let acc = &mut out[(b * agents + i) * h..(b * agents + i + 1) * h];
                for j in 0..agents {
                    let other = &rows[j * 2 * h + h..(j + 1) * 2 * h];
                    for (((u, a), c), bias) in u.iter_mut().zip(own).zip(other).zip(rp.bias) {
                        *u = a + c + bias;
                    }
                    forward_acc(&u, rp, self.act, scale, acc);
                }
            }
        }
        out
    }
}
