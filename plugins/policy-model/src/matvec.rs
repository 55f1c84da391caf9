//! `y = x W^T` for a handful of rows (acting: one row per agent), streaming each weight row
//! once while the inputs sit in L1. At this size a general GEMM spends its time packing the
//! weights; this is bound by memory instead. AVX-512 / AVX2+FMA are picked at run time (the
//! crate is built for baseline x86-64).

/// Lanes per accumulator (one AVX-512 register).
const LANES: usize = 16;
/// Weight rows per register tile.
pub const OUT_TILE: usize = 4;
/// Input rows per register tile at most: 4 x 5 accumulators + 4 weight vectors fit in the
/// 32 vector registers.
const ROW_TILE: usize = 5;

/// Where the weight rows come from.
pub trait WeightRows {
    /// Row width.
    fn width(&self) -> usize;
    /// Number of rows.
    fn rows(&self) -> usize;
    /// `OUT_TILE` rows starting at `o` (clamped to the last row), as f32; `scratch`
    /// (`OUT_TILE * width`) is there for sources that must convert.
    fn tile<'a>(&'a self, o: usize, scratch: &'a mut [f32]) -> [&'a [f32]; OUT_TILE];
}

/// Row-major f32 weights `[rows, width]`.
#[derive(Debug, Clone, Copy)]
pub struct F32Rows<'a> {
    /// The values.
    pub w: &'a [f32],
    /// Row width.
    pub width: usize,
}

impl WeightRows for F32Rows<'_> {
    fn width(&self) -> usize {
        self.width
    }

    fn rows(&self) -> usize {
        self.w.len() / self.width
    }

    fn tile<'a>(&'a self, o: usize, _scratch: &'a mut [f32]) -> [&'a [f32]; OUT_TILE] {
        let last = self.rows() - 1;
        std::array::from_fn(|k| {
            let r = (o + k).min(last);
            &self.w[r * self.width..(r + 1) * self.width]
        })
    }
}

/// Dot products of `OUT_TILE` weight rows with `R` input rows in one pass.
/// `fused` picks `mul_add` (one instruction where the target has FMA) or multiply-then-add.
#[inline(always)]
fn tile<const R: usize>(x: &[&[f32]], w: [&[f32]; OUT_TILE], fused: bool) -> [[f32; OUT_TILE]; R] {
    let n = w[0].len() / LANES * LANES;
    let lanes = |s: &[f32], at: usize| -> [f32; LANES] {
        s[at..at + LANES].try_into().unwrap_or([0.0; LANES])
    };
    let mut acc = [[[0f32; LANES]; OUT_TILE]; R];
    for base in (0..n).step_by(LANES) {
        let wv: [[f32; LANES]; OUT_TILE] = std::array::from_fn(|k| lanes(w[k], base));
        for (r, acc_r) in acc.iter_mut().enumerate() {
            let v = lanes(x[r], base);
            for (a, wk) in acc_r.iter_mut().zip(&wv) {
                for l in 0..LANES {
                    a[l] = if fused { wk[l].mul_add(v[l], a[l]) } else { a[l] + wk[l] * v[l] };
                }
            }
        }
    }
    let mut out = [[0f32; OUT_TILE]; R];
    for (r, (o, a)) in out.iter_mut().zip(&acc).enumerate() {
        for k in 0..OUT_TILE {
            let tail: f32 = w[k][n..].iter().zip(&x[r][n..]).map(|(a, b)| a * b).sum();
            o[k] = a[k].iter().sum::<f32>() + tail;
        }
    }
    out
}

#[inline(always)]
fn product<W: WeightRows>(x: &[f32], w: &W, y: &mut [f32], fused: bool) {
    let (inp, out) = (w.width(), w.rows());
    let rows: Vec<&[f32]> = x.chunks_exact(inp).collect();
    let mut scratch = vec![0f32; OUT_TILE * inp];
    if inp < LANES {
        // Narrower than a register (the observation product): the tiles would be all set-up
        // and reduction, so plain dot products.
        for o in (0..out).step_by(OUT_TILE) {
            let wt = w.tile(o, &mut scratch);
            for (r, xr) in rows.iter().enumerate() {
                for (j, wr) in wt.iter().enumerate().take(out - o) {
                    y[r * out + o + j] = wr.iter().zip(*xr).map(|(a, b)| a * b).sum();
                }
            }
        }
        return;
    }
    for o in (0..out).step_by(OUT_TILE) {
        let wt = w.tile(o, &mut scratch);
        let mut r = 0;
        while r < rows.len() {
            let take = (rows.len() - r).min(ROW_TILE);
            let x = &rows[r..r + take];
            let mut put = |res: &[[f32; OUT_TILE]]| {
                for (k, v) in res.iter().enumerate() {
                    for (j, &val) in v.iter().enumerate().take(out - o) {
                        y[(r + k) * out + o + j] = val;
                    }
                }
            };
            match take {
                5 => put(&tile::<5>(x, wt, fused)),
                4 => put(&tile::<4>(x, wt, fused)),
                3 => put(&tile::<3>(x, wt, fused)),
                2 => put(&tile::<2>(x, wt, fused)),
                _ => put(&tile::<1>(x, wt, fused)),
            }
            r += take;
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,fma")]
fn product_avx512<W: WeightRows>(x: &[f32], w: &W, y: &mut [f32]) {
    product(x, w, y, true)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn product_avx2<W: WeightRows>(x: &[f32], w: &W, y: &mut [f32]) {
    product(x, w, y, true)
}

/// `y [rows, out] = x [rows, width] * w^T`.
pub fn matmul_wt<W: WeightRows>(x: &[f32], w: &W, y: &mut [f32]) {
    debug_assert_eq!(x.len() / w.width() * w.rows(), y.len());
    #[cfg(target_arch = "x86_64")]
    {
        if is_x86_feature_detected!("avx512f") && is_x86_feature_detected!("fma") {
            // SAFETY: the CPU supports the features the function was compiled for.
            return unsafe { product_avx512(x, w, y) };
        }
        if is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma") {
            // SAFETY: as above.
            return unsafe { product_avx2(x, w, y) };
        }
    }
    product(x, w, y, false)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn naive(x: &[f32], w: &[f32], inp: usize) -> Vec<f32> {
        let out = w.len() / inp;
        let rows = x.len() / inp;
        let mut y = vec![0.0; rows * out];
        for r in 0..rows {
            for o in 0..out {
                y[r * out + o] = (0..inp).map(|k| x[r * inp + k] * w[o * inp + k]).sum();
            }
        }
        y
    }

    #[test]
    fn matches_naive_product_for_every_tile_shape() {
        // 37 wide: register tiles plus a tail; 4 wide: the narrow path.
        for (inp, out) in [(37, 10), (4, 10)] {
            let w: Vec<f32> = (0..out * inp).map(|i| ((i * 5 % 11) as f32 - 5.0) * 0.1).collect();
            for rows in 1..=12 {
                let x: Vec<f32> =
                    (0..rows * inp).map(|i| ((i * 13 % 7) as f32 - 3.0) * 0.25).collect();
                let mut y = vec![0.0; rows * out];
                matmul_wt(&x, &F32Rows { w: &w, width: inp }, &mut y);
                for (a, b) in y.iter().zip(naive(&x, &w, inp)) {
                    assert!((a - b).abs() < 1e-4, "{inp} wide, {rows} rows: {a} vs {b}");
                }
            }
        }
    }
}
