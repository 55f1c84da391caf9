//! The graph layer and blocks from stock candle ops: the path for devices without the fused
//! CPU kernels (CUDA), and an independent reference for the tests. It materialises the
//! `[E, batch, agents, agents, hidden]` pairs, so it is slower and hungrier than `fused`.

use candle_core::{Tensor, D};

use crate::ln_leaky::Act;

/// `LeakyReLU(LayerNorm(u) * gamma + beta)` over the last dimension; `gamma`/`beta` must
/// broadcast against `u`.
pub fn norm_leaky(
    u: &Tensor,
    gamma: &Tensor,
    beta: &Tensor,
    act: Act,
) -> candle_core::Result<Tensor> {
    let mean = u.mean_keepdim(D::Minus1)?;
    let centred = u.broadcast_sub(&mean)?;
    let var = centred.sqr()?.mean_keepdim(D::Minus1)?;
    let xhat = centred.broadcast_div(&(var + f64::from(act.eps))?.sqrt()?)?;
    let y = xhat.broadcast_mul(gamma)?.broadcast_add(beta)?;
    y.maximum(&(&y * f64::from(act.slope))?)
}

/// Split stacked params `[E, 3, H]` into `[E, H]` each: bias, gamma, beta.
fn split(params: &Tensor) -> candle_core::Result<[Tensor; 3]> {
    Ok([params.get_on_dim(1, 0)?, params.get_on_dim(1, 1)?, params.get_on_dim(1, 2)?])
}

/// As [`crate::fused::pair`]: `p [B, n, E, 2H]` -> `[E, B, n, H]`.
pub fn pair(p: &Tensor, params: &Tensor, act: Act) -> candle_core::Result<Tensor> {
    let (_, _, e, w2) = p.dims4()?;
    let h = w2 / 2;
    let [bias, gamma, beta] = split(params)?;
    let own = p.narrow(3, 0, h)?.permute((2, 0, 1, 3))?; // [E, B, n, H]
    let other = p.narrow(3, h, h)?.permute((2, 0, 1, 3))?;
    let u = own.unsqueeze(3)?.broadcast_add(&other.unsqueeze(2)?)?; // [E, B, i, j, H]
    let shape = |t: &Tensor| t.reshape((e, 1, 1, 1, h));
    let u = u.broadcast_add(&shape(&bias)?)?;
    norm_leaky(&u, &shape(&gamma)?, &shape(&beta)?, act)?.mean(3)
}

/// As [`crate::fused::block`]: `x [E, R, H]` -> same.
pub fn block(x: &Tensor, params: &Tensor, act: Act) -> candle_core::Result<Tensor> {
    let [bias, gamma, beta] = split(params)?;
    let u = x.broadcast_add(&bias.unsqueeze(1)?)?;
    norm_leaky(&u, &gamma.unsqueeze(1)?, &beta.unsqueeze(1)?, act)
}
