//! The two fused kernels of the network on CPU slices, and their candle custom ops (so
//! autograd reaches the parameters through them).
//!
//! * Pair: the graph layer. Input `P [batch, agents, ensemble, 2*hidden]` holds, per agent,
//!   the self product `W1 o + W2 z` then the neighbour product `W3 o + W4 z`; output
//!   `[ensemble, batch, agents, hidden]` with `s_i = mean_j B(P_i,self + P_j,other + bias)`.
//!   The `[batch, agents, agents, hidden]` pairs are never stored, not even for backward.
//! * Block: `B(x + bias)` row by row, `x [ensemble, rows, hidden]`.
//!
//! Parameters of either: `[ensemble, 3, hidden]` = (bias, LayerNorm gamma, LayerNorm beta).
//! Reductions over rows use fixed chunks summed in order, so results do not depend on how
//! rayon schedules the work (determinism on CPU).

use candle_core::{CpuStorage, CustomOp2, CustomOp3, Layout, Shape, Tensor};
use rayon::prelude::*;

pub use crate::ln_leaky::Act;
use crate::ln_leaky::{backward, forward_acc, ParamGrads, RowParams};

/// Rows of a block backward that share one partial parameter-gradient buffer.
const BLOCK_CHUNK_ROWS: usize = 32;
/// Batch rows of a pair backward that share one partial parameter-gradient buffer.
const PAIR_CHUNK_ROWS: usize = 4;

/// Dimensions of the pair kernel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PairDims {
    /// Batch rows.
    pub batch: usize,
    /// Agents per row.
    pub agents: usize,
    /// Ensemble members.
    pub ensemble: usize,
    /// Hidden width.
    pub hidden: usize,
}

fn row_params(params: &[f32], e: usize, h: usize) -> RowParams<'_> {
    let base = &params[e * 3 * h..(e + 1) * 3 * h];
    RowParams { bias: &base[..h], gamma: &base[h..2 * h], beta: &base[2 * h..] }
}

fn param_grads(buf: &mut [f32], e: usize, h: usize) -> ParamGrads<'_> {
    let base = &mut buf[e * 3 * h..(e + 1) * 3 * h];
    let (bias, rest) = base.split_at_mut(h);
    let (gamma, beta) = rest.split_at_mut(h);
    ParamGrads { bias, gamma, beta }
}

/// `u = self_i + other_j + bias` for one pair.
fn pair_input(u: &mut [f32], own: &[f32], other: &[f32], bias: &[f32]) {
    for (((u, a), c), b) in u.iter_mut().zip(own).zip(other).zip(bias) {
        *u = a + c + b;
    }
}

/// The self and neighbour halves of agent `i`'s product for member `e` in batch row `row`.
fn halves(row: &[f32], i: usize, e: usize, d: PairDims) -> (&[f32], &[f32]) {
    let at = (i * d.ensemble + e) * 2 * d.hidden;
    (&row[at..at + d.hidden], &row[at + d.hidden..at + 2 * d.hidden])
}

/// Graph-layer forward. `out` is `[ensemble, batch, agents, hidden]`.
pub fn pair_forward(p: &[f32], d: PairDims, params: &[f32], act: Act, out: &mut [f32]) {
    let (n, h) = (d.agents, d.hidden);
    let row_len = n * d.ensemble * 2 * h;
    let scale = 1.0 / n as f32;
    out.par_chunks_mut(n * h).enumerate().for_each(|(eb, dst)| {
        let (e, b) = (eb / d.batch, eb % d.batch);
        let row = &p[b * row_len..(b + 1) * row_len];
        let rp = row_params(params, e, h);
        let mut u = vec![0f32; h];
        for (i, acc) in dst.chunks_exact_mut(h).enumerate() {
            acc.fill(0.0);
            let (own, _) = halves(row, i, e, d);
            for j in 0..n {
                pair_input(&mut u, own, halves(row, j, e, d).1, rp.bias);
                forward_acc(&u, rp, act, scale, acc);
            }
        }
    });
}

/// Graph-layer backward: `grad` `[ensemble, batch, agents, hidden]` to `dp` (shaped like `p`)
/// and `dparams` (shaped like `params`, overwritten).
pub fn pair_backward(
    p: &[f32],
    d: PairDims,
    params: &[f32],
    act: Act,
    grad: &[f32],
    dp: &mut [f32],
    dparams: &mut [f32],
) {
    let (n, h, ens) = (d.agents, d.hidden, d.ensemble);
    let row_len = n * ens * 2 * h;
    let scale = 1.0 / n as f32;
    let partials: Vec<Vec<f32>> = dp
        .par_chunks_mut(PAIR_CHUNK_ROWS * row_len)
        .enumerate()
        .map(|(chunk, dst)| {
            let mut part = vec![0f32; params.len()];
            let (mut u, mut du, mut dout) = (vec![0f32; h], vec![0f32; h], vec![0f32; h]);
            dst.fill(0.0);
            for (k, drow) in dst.chunks_exact_mut(row_len).enumerate() {
                let b = chunk * PAIR_CHUNK_ROWS + k;
                let row = &p[b * row_len..(b + 1) * row_len];
                for e in 0..ens {
                    let rp = row_params(params, e, h);
                    for i in 0..n {
                        let g_at = ((e * d.batch + b) * n + i) * h;
                        for (o, g) in dout.iter_mut().zip(&grad[g_at..g_at + h]) {
                            *o = g * scale;
                        }
                        let own = halves(row, i, e, d).0;
                        for j in 0..n {
                            pair_input(&mut u, own, halves(row, j, e, d).1, rp.bias);
                            backward(
                                &u,
                                rp,
                                act,
                                &dout,
                                &mut du,
                                &mut param_grads(&mut part, e, h),
                            );
                            add_into(drow, (i * ens + e) * 2 * h, &du);
                            add_into(drow, (j * ens + e) * 2 * h + h, &du);
                        }
                    }
                }
            }
            part
        })
        .collect();
    sum_partials(&partials, dparams);
}

fn add_into(dst: &mut [f32], at: usize, src: &[f32]) {
    for (d, s) in dst[at..at + src.len()].iter_mut().zip(src) {
        *d += s;
    }
}

/// Sum per-chunk partial gradients in chunk order (deterministic).
fn sum_partials(partials: &[Vec<f32>], out: &mut [f32]) {
    out.fill(0.0);
    for part in partials {
        for (o, v) in out.iter_mut().zip(part) {
            *o += v;
        }
    }
}

/// Dimensions of the block kernel: `x [ensemble, rows, hidden]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BlockDims {
    /// Rows per ensemble member.
    pub rows: usize,
    /// Hidden width.
    pub hidden: usize,
}

/// Block forward on `x [ensemble, rows, hidden]`.
pub fn block_forward(x: &[f32], d: BlockDims, params: &[f32], act: Act, out: &mut [f32]) {
    let (rows, h) = (d.rows, d.hidden);
    out.par_chunks_mut(h).zip(x.par_chunks(h)).enumerate().for_each(|(r, (dst, src))| {
        let rp = row_params(params, r / rows, h);
        let u: Vec<f32> = src.iter().zip(rp.bias).map(|(x, b)| x + b).collect();
        dst.fill(0.0);
        forward_acc(&u, rp, act, 1.0, dst);
    });
}

/// Block backward; `dparams` is overwritten.
pub fn block_backward(
    x: &[f32],
    d: BlockDims,
    params: &[f32],
    act: Act,
    grad: &[f32],
    dx: &mut [f32],
    dparams: &mut [f32],
) {
    let (rows, h) = (d.rows, d.hidden);
    let partials: Vec<Vec<f32>> = dx
        .par_chunks_mut(BLOCK_CHUNK_ROWS * h)
        .enumerate()
        .map(|(chunk, dst)| {
            let mut part = vec![0f32; params.len()];
            let mut u = vec![0f32; h];
            for (k, du) in dst.chunks_exact_mut(h).enumerate() {
                let r = chunk * BLOCK_CHUNK_ROWS + k;
                let e = r / rows;
                let rp = row_params(params, e, h);
                for ((u, x), b) in u.iter_mut().zip(&x[r * h..(r + 1) * h]).zip(rp.bias) {
                    *u = x + b;
                }
                backward(
                    &u,
                    rp,
                    act,
                    &grad[r * h..(r + 1) * h],
                    du,
                    &mut param_grads(&mut part, e, h),
                );
            }
            part
        })
        .collect();
    sum_partials(&partials, dparams);
}

// ---- candle custom ops -------------------------------------------------------------------

/// Which kernel a custom op runs.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    Pair,
    Block,
}

/// The forward op (with backward through [`FusedBwd`]).
#[derive(Debug, Clone, Copy)]
struct Fused {
    kind: Kind,
    act: Act,
}

/// The backward op: returns `[dx.len() + dparams.len()]` packed, split by the caller.
#[derive(Debug, Clone, Copy)]
struct FusedBwd {
    kind: Kind,
    act: Act,
}

fn contiguous<'a>(s: &'a CpuStorage, l: &Layout, what: &str) -> candle_core::Result<&'a [f32]> {
    let data = s.as_slice::<f32>()?;
    match l.contiguous_offsets() {
        Some((a, b)) => Ok(&data[a..b]),
        None => candle_core::bail!("fused {what}: input must be contiguous"),
    }
}

fn pair_dims(shape: &Shape, params: &Shape) -> candle_core::Result<PairDims> {
    let (batch, agents, ensemble, w2) = shape.dims4()?;
    let (pe, three, h) = params.dims3()?;
    if w2 != 2 * h || pe != ensemble || three != 3 {
        candle_core::bail!("fused pair: input {shape:?} does not fit params {params:?}")
    }
    Ok(PairDims { batch, agents, ensemble, hidden: h })
}

fn block_dims(shape: &Shape, params: &Shape) -> candle_core::Result<(usize, usize, usize)> {
    let (e, rows, h) = shape.dims3()?;
    if params.dims3()? != (e, 3, h) {
        candle_core::bail!("fused block: input {shape:?} does not fit params {params:?}")
    }
    Ok((e, rows, h))
}

impl CustomOp2 for Fused {
    fn name(&self) -> &'static str {
        match self.kind {
            Kind::Pair => "graph-q-pair",
            Kind::Block => "graph-q-block",
        }
    }

    fn cpu_fwd(
        &self,
        s1: &CpuStorage,
        l1: &Layout,
        s2: &CpuStorage,
        l2: &Layout,
    ) -> candle_core::Result<(CpuStorage, Shape)> {
        let (x, params) = (contiguous(s1, l1, "x")?, contiguous(s2, l2, "params")?);
        match self.kind {
            Kind::Pair => {
                let d = pair_dims(l1.shape(), l2.shape())?;
                let mut out = vec![0f32; d.ensemble * d.batch * d.agents * d.hidden];
                pair_forward(x, d, params, self.act, &mut out);
                Ok((CpuStorage::F32(out), Shape::from((d.ensemble, d.batch, d.agents, d.hidden))))
            }
            Kind::Block => {
                let (_, rows, h) = block_dims(l1.shape(), l2.shape())?;
                let mut out = vec![0f32; x.len()];
                block_forward(x, BlockDims { rows, hidden: h }, params, self.act, &mut out);
                Ok((CpuStorage::F32(out), l1.shape().clone()))
            }
        }
    }

    fn bwd(
        &self,
        x: &Tensor,
        params: &Tensor,
        _res: &Tensor,
        grad: &Tensor,
    ) -> candle_core::Result<(Option<Tensor>, Option<Tensor>)> {
        let packed = x.apply_op3_no_bwd(
            params,
            &grad.contiguous()?,
            &FusedBwd { kind: self.kind, act: self.act },
        )?;
        let (nx, np) = (x.elem_count(), params.elem_count());
        let dx = packed.narrow(0, 0, nx)?.reshape(x.shape())?;
        let dp = packed.narrow(0, nx, np)?.reshape(params.shape())?;
        Ok((Some(dx), Some(dp)))
    }
}

impl CustomOp3 for FusedBwd {
    fn name(&self) -> &'static str {
        "graph-q-fused-backward"
    }

    fn cpu_fwd(
        &self,
        s1: &CpuStorage,
        l1: &Layout,
        s2: &CpuStorage,
        l2: &Layout,
        s3: &CpuStorage,
        l3: &Layout,
    ) -> candle_core::Result<(CpuStorage, Shape)> {
        let (x, params, grad) =
            (contiguous(s1, l1, "x")?, contiguous(s2, l2, "params")?, contiguous(s3, l3, "grad")?);
        let mut packed = vec![0f32; x.len() + params.len()];
        let (dx, dp) = packed.split_at_mut(x.len());
        match self.kind {
            Kind::Pair => {
                let d = pair_dims(l1.shape(), l2.shape())?;
                pair_backward(x, d, params, self.act, grad, dx, dp);
            }
            Kind::Block => {
                let (_, rows, h) = block_dims(l1.shape(), l2.shape())?;
                block_backward(x, BlockDims { rows, hidden: h }, params, self.act, grad, dx, dp);
            }
        }
        let len = packed.len();
        Ok((CpuStorage::F32(packed), Shape::from(len)))
    }
}

/// The graph layer through candle: `p [batch, agents, ensemble, 2*hidden]`, `params
/// [ensemble, 3, hidden]` -> `[ensemble, batch, agents, hidden]`.
pub fn pair(p: &Tensor, params: &Tensor, act: Act) -> candle_core::Result<Tensor> {
    p.contiguous()?.apply_op2(&params.contiguous()?, Fused { kind: Kind::Pair, act })
}

/// A block through candle: `x [ensemble, rows, hidden]` -> same shape.
pub fn block(x: &Tensor, params: &Tensor, act: Act) -> candle_core::Result<Tensor> {
    x.contiguous()?.apply_op2(&params.contiguous()?, Fused { kind: Kind::Block, act })
}
