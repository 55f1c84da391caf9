//! `y = x W^T` for a handful of rows (acting: one row per agent), streaming each weight row
//! once while the inputs sit in L1. At this size a general GEMM spends its time packing the
//! weights; this is memory-bound instead. AVX-512 / AVX2+FMA are picked at run time (the
//! crate is built for baseline x86-64).

/// Lanes per accumulator (one AVX-512 register).
const LANES: usize = 16;
/// Input rows sharing one pass over a weight row pair (register tile: 2 x R accumulators).
const TILE_ROWS: usize = 4;

/// Dot products of two weight rows with `R` input rows, streaming the weights once: loads
/// per multiply-add stay low enough for the FMA units, not the load ports, to set the pace.
/// `fused` picks `mul_add` (one instruction where the target has FMA) or multiply-then-add.
#[inline(always)]
fn tile<const R: usize>(x: [&[f32]; R], w0: &[f32], w1: &[f32], fused: bool) -> [[f32; 2]; R] {
    let n = w0.len() / LANES * LANES;
    let lanes = |s: &[f32], at: usize| -> [f32; LANES] {
        s[at..at + LANES].try_into().unwrap_or([0.0; LANES])
    };
    let mut acc = [[[0f32; LANES]; 2]; R];
    for base in (0..n).step_by(LANES) {
        let (a, b) = (lanes(w0, base), lanes(w1, base));
        for r in 0..R {
            let v = lanes(x[r], base);
            let [acc0, acc1] = &mut acc[r];
            for k in 0..LANES {
                if fused {
                    acc0[k] = a[k].mul_add(v[k], acc0[k]);
                    acc1[k] = b[k].mul_add(v[k], acc1[k]);
                } else {
                    acc0[k] += a[k] * v[k];
                    acc1[k] += b[k] * v[k];
                }
            }
        }
    }
    acc.map(|[a0, a1]| [a0.iter().sum::<f32>(), a1.iter().sum::<f32>()])
}

#[inline(always)]
fn rows_times_wt(x: &[f32], w: &[f32], inp: usize, y: &mut [f32], fused: bool) {
    let out = w.len() / inp;
    let rows: Vec<&[f32]> = x.chunks_exact(inp).collect();
    let n = inp / LANES * LANES;
    let mut o = 0;
    while o < out {
        // The last row pair may be a single row: pair it with itself and keep one result.
        let o1 = (o + 1).min(out - 1);
        let (w0, w1) = (&w[o * inp..(o + 1) * inp], &w[o1 * inp..(o1 + 1) * inp]);
        let mut r = 0;
        while r < rows.len() {
            let left = rows.len() - r;
            let mut put = |k: usize, v: [f32; 2]| {
                let xr = rows[r + k];
                let tail =
                    |wr: &[f32]| -> f32 { wr[n..].iter().zip(&xr[n..]).map(|(a, b)| a * b).sum() };
                y[(r + k) * out + o] = v[0] + tail(w0);
                if o1 != o {
                    y[(r + k) * out + o1] = v[1] + tail(w1);
                }
            };
            if left >= TILE_ROWS {
                let res = tile::<TILE_ROWS>(
                    [rows[r], rows[r + 1], rows[r + 2], rows[r + 3]],
                    w0,
                    w1,
                    fused,
                );
                res.into_iter().enumerate().for_each(|(k, v)| put(k, v));
                r += TILE_ROWS;
            } else {
                let res = tile::<1>([rows[r]], w0, w1, fused);
                put(0, res[0]);
                r += 1;
            }
        }
        o += 2;
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,fma")]
fn rows_times_wt_avx512(x: &[f32], w: &[f32], inp: usize, y: &mut [f32]) {
    rows_times_wt(x, w, inp, y, true)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn rows_times_wt_avx2(x: &[f32], w: &[f32], inp: usize, y: &mut [f32]) {
    rows_times_wt(x, w, inp, y, true)
}

/// `y [rows, out] = x [rows, inp] * w^T` with `w [out, inp]` row-major.
pub fn matmul_wt(x: &[f32], w: &[f32], inp: usize, y: &mut [f32]) {
    debug_assert_eq!(x.len() / inp * (w.len() / inp), y.len());
    #[cfg(target_arch = "x86_64")]
    {
        if is_x86_feature_detected!("avx512f") && is_x86_feature_detected!("fma") {
            // SAFETY: the CPU supports the features the function was compiled for.
            return unsafe { rows_times_wt_avx512(x, w, inp, y) };
        }
        if is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma") {
            // SAFETY: as above.
            return unsafe { rows_times_wt_avx2(x, w, inp, y) };
        }
    }
    rows_times_wt(x, w, inp, y, false)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_naive_product() {
        let (rows, inp, out) = (3, 37, 5);
        let x: Vec<f32> = (0..rows * inp).map(|i| ((i * 13 % 7) as f32 - 3.0) * 0.25).collect();
        let w: Vec<f32> = (0..out * inp).map(|i| ((i * 5 % 11) as f32 - 5.0) * 0.1).collect();
        let mut y = vec![0.0; rows * out];
        matmul_wt(&x, &w, inp, &mut y);
        for r in 0..rows {
            for o in 0..out {
                let want: f32 = (0..inp).map(|k| x[r * inp + k] * w[o * inp + k]).sum();
                assert!(
                    (y[r * out + o] - want).abs() < 1e-4,
                    "({r},{o}): {} vs {want}",
                    y[r * out + o]
                );
            }
        }
    }
}
