//! The block function B on one row, fused: `LeakyReLU(LayerNorm(u + bias) * gamma + beta)`,
//! forward and backward. The backward recomputes the statistics from `u` instead of storing
//! normalised activations: for the pairwise layer that keeps memory at O(batch x agents x
//! hidden) rather than O(batch x agents^2 x hidden).

/// One block's parameters (each `hidden` long).
#[derive(Debug, Clone, Copy)]
pub struct RowParams<'a> {
    /// Bias added before the norm (the linear layer's bias).
    pub bias: &'a [f32],
    /// LayerNorm scale.
    pub gamma: &'a [f32],
    /// LayerNorm shift.
    pub beta: &'a [f32],
}

/// Constants of the activation and the norm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Act {
    /// LeakyReLU negative slope.
    pub slope: f32,
    /// LayerNorm epsilon.
    pub eps: f32,
}

/// Eight independent accumulators, so the sum vectorises without reassociation licence.
fn sum(x: &[f32]) -> f32 {
    let mut acc = [0f32; 8];
    let mut chunks = x.chunks_exact(8);
    for c in &mut chunks {
        for (a, v) in acc.iter_mut().zip(c) {
            *a += v;
        }
    }
    acc.iter().sum::<f32>() + chunks.remainder().iter().sum::<f32>()
}

fn sum_sq_dev(x: &[f32], mean: f32) -> f32 {
    let mut acc = [0f32; 8];
    let mut chunks = x.chunks_exact(8);
    for c in &mut chunks {
        for (a, v) in acc.iter_mut().zip(c) {
            let d = v - mean;
            *a += d * d;
        }
    }
    acc.iter().sum::<f32>()
        + chunks.remainder().iter().map(|v| (v - mean) * (v - mean)).sum::<f32>()
}

/// Mean and reciprocal standard deviation (two-pass: stable for large means).
pub fn stats(u: &[f32], eps: f32) -> (f32, f32) {
    let n = u.len() as f32;
    let mean = sum(u) / n;
    let var = sum_sq_dev(u, mean) / n;
    (mean, (var + eps).sqrt().recip())
}

/// `out += scale * B(u)` where `u` already includes the bias.
pub fn forward_acc(u: &[f32], p: RowParams<'_>, act: Act, scale: f32, out: &mut [f32]) {
    let (mean, rstd) = stats(u, act.eps);
    for (((o, &x), &g), &b) in out.iter_mut().zip(u).zip(p.gamma).zip(p.beta) {
        let y = (x - mean) * rstd * g + b;
        *o += scale * if y > 0.0 { y } else { y * act.slope };
    }
}

/// Gradient accumulators of one block's parameters.
#[derive(Debug)]
pub struct ParamGrads<'a> {
    /// d bias (equals the sum of `du`).
    pub bias: &'a mut [f32],
    /// d gamma.
    pub gamma: &'a mut [f32],
    /// d beta.
    pub beta: &'a mut [f32],
}

/// Given `dout = dL/dB(u)`, write `du = dL/du` and accumulate the parameter gradients.
pub fn backward(
    u: &[f32],
    p: RowParams<'_>,
    act: Act,
    dout: &[f32],
    du: &mut [f32],
    g: &mut ParamGrads<'_>,
) {
    let n = u.len() as f32;
    let (mean, rstd) = stats(u, act.eps);
    // First pass: d xhat into `du`, and the two row means the LayerNorm backward needs.
    let (mut s1, mut s2) = ([0f32; 8], [0f32; 8]);
    for (k, (((d, &x), &dy_out), (&gm, &bt))) in
        du.iter_mut().zip(u).zip(dout).zip(p.gamma.iter().zip(p.beta)).enumerate()
    {
        let xhat = (x - mean) * rstd;
        let y = xhat * gm + bt;
        let dy = if y > 0.0 { dy_out } else { dy_out * act.slope };
        g.gamma[k] += dy * xhat;
        g.beta[k] += dy;
        let dxhat = dy * gm;
        *d = dxhat;
        s1[k % 8] += dxhat;
        s2[k % 8] += dxhat * xhat;
    }
    let m1 = s1.iter().sum::<f32>() / n;
    let m2 = s2.iter().sum::<f32>() / n;
    for ((d, &x), db) in du.iter_mut().zip(u).zip(g.bias.iter_mut()) {
        let xhat = (x - mean) * rstd;
        *d = rstd * (*d - m1 - xhat * m2);
        *db += *d;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn loss(u: &[f32], p: RowParams<'_>, act: Act, w: &[f32]) -> f32 {
        let mut out = vec![0.0; u.len()];
        forward_acc(u, p, act, 1.0, &mut out);
        out.iter().zip(w).map(|(o, w)| o * w).sum()
    }

    /// Central differences in f64-ish precision: the analytic gradient must match.
    #[test]
    fn backward_matches_finite_differences() {
        let h = 12;
        let u: Vec<f32> =
            (0..h).map(|k| ((k * 7 % 5) as f32 - 2.0) * 0.7 + 0.1 * k as f32).collect();
        let gamma: Vec<f32> = (0..h).map(|k| 0.5 + 0.1 * k as f32).collect();
        let beta: Vec<f32> = (0..h).map(|k| 0.05 * k as f32 - 0.3).collect();
        let zeros = vec![0.0; h];
        let w: Vec<f32> = (0..h).map(|k| (k as f32 * 0.37).sin()).collect();
        let p = RowParams { bias: &zeros, gamma: &gamma, beta: &beta };
        let act = Act { slope: 0.1, eps: 1e-5 };
        let mut du = vec![0.0; h];
        let (mut gb, mut gg, mut gbt) = (vec![0.0; h], vec![0.0; h], vec![0.0; h]);
        backward(
            &u,
            p,
            act,
            &w,
            &mut du,
            &mut ParamGrads { bias: &mut gb, gamma: &mut gg, beta: &mut gbt },
        );
        let eps = 1e-2;
        for k in 0..h {
            let (mut up, mut dn) = (u.clone(), u.clone());
            up[k] += eps;
            dn[k] -= eps;
            let fd = (loss(&up, p, act, &w) - loss(&dn, p, act, &w)) / (2.0 * eps);
            assert!((fd - du[k]).abs() < 2e-3, "du[{k}]: fd {fd} vs {}", du[k]);
            let (mut gp, mut gn) = (gamma.clone(), gamma.clone());
            gp[k] += eps;
            gn[k] -= eps;
            let fd = (loss(&u, RowParams { gamma: &gp, ..p }, act, &w)
                - loss(&u, RowParams { gamma: &gn, ..p }, act, &w))
                / (2.0 * eps);
            assert!((fd - gg[k]).abs() < 2e-3, "dgamma[{k}]: fd {fd} vs {}", gg[k]);
        }
        assert!((gb.iter().sum::<f32>() - du.iter().sum::<f32>()).abs() < 1e-6);
    }
}
