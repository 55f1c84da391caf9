//! `y = x W^T` with the weights held as bf16: acting is bound by streaming the block weights,
//! and bf16 halves the bytes. Both operands are rounded to bf16 (round to nearest even) and
//! products are accumulated in f32. With AVX-512 BF16 the kernel feeds the packed values
//! straight to `vdpbf16ps` (32 multiply-adds per instruction, nothing widened in memory);
//! elsewhere the same rounded values go through the f32 kernel, widened tile by tile.

use crate::matvec::{matmul_wt, WeightRows, OUT_TILE};

/// bf16 values per 512-bit register.
const CHUNK: usize = 32;

/// `v` rounded to the nearest bf16 (ties to even); NaN stays NaN.
pub fn to_bf16(v: f32) -> u16 {
    let b = v.to_bits();
    if v.is_nan() {
        return ((b >> 16) as u16) | 0x40;
    }
    // Below NaN the sum cannot overflow u32: the largest non-NaN pattern is -inf, 0xff80_0000.
    ((b + 0x7fff + ((b >> 16) & 1)) >> 16) as u16
}

/// The f32 a bf16 stands for (exact).
pub fn from_bf16(h: u16) -> f32 {
    f32::from_bits(u32::from(h) << 16)
}

/// Weights `[rows, width]` as bf16, packed for one sequential stream per register tile:
/// tiles of `OUT_TILE` rows (the last padded with zero rows), each stored chunk by chunk
/// (`[chunk][row in tile][32 values]`); the width is zero-padded to a multiple of 32.
#[derive(Debug, Clone)]
pub struct Bf16Rows {
    packed: Vec<u16>,
    rows: usize,
    width: usize,
    padded: usize,
}

impl Bf16Rows {
    /// Round and pack row-major f32 weights.
    pub fn pack(w: &[f32], width: usize) -> Self {
        let rows = w.len() / width;
        let padded = width.div_ceil(CHUNK) * CHUNK;
        let tiles = rows.div_ceil(OUT_TILE);
        let mut packed = vec![0u16; tiles * OUT_TILE * padded];
        for (r, row) in w.chunks_exact(width).enumerate() {
            for (c, &v) in row.iter().enumerate() {
                packed[Self::index(padded, r, c)] = to_bf16(v);
            }
        }
        Self { packed, rows, width, padded }
    }

    fn index(padded: usize, r: usize, c: usize) -> usize {
        let (tile, k) = (r / OUT_TILE, r % OUT_TILE);
        tile * OUT_TILE * padded + (c / CHUNK) * OUT_TILE * CHUNK + k * CHUNK + c % CHUNK
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        self.packed.len() * 2
    }
}

impl WeightRows for Bf16Rows {
    fn width(&self) -> usize {
        self.width
    }

    fn rows(&self) -> usize {
        self.rows
    }

    /// Callers step `o` by `OUT_TILE`, so a tile is one packed tile; padding rows are zeros.
    fn tile<'a>(&'a self, o: usize, scratch: &'a mut [f32]) -> [&'a [f32]; OUT_TILE] {
        let w = self.width;
        for (k, dst) in scratch.chunks_exact_mut(w).take(OUT_TILE).enumerate() {
            for (c, d) in dst.iter_mut().enumerate() {
                *d = from_bf16(self.packed[Self::index(self.padded, o + k, c)]);
            }
        }
        let s: &'a [f32] = scratch;
        std::array::from_fn(|k| &s[k * w..(k + 1) * w])
    }
}

/// Whether this CPU runs the `vdpbf16ps` kernel.
pub fn native() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        is_x86_feature_detected!("avx512f") && is_x86_feature_detected!("avx512bf16")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// `y [rows, out] = bf16(x) [rows, width] * w^T`, accumulated in f32.
pub fn matmul_wt_bf16(x: &[f32], w: &Bf16Rows, y: &mut [f32]) {
    product(x, w, y, native());
}

/// As `matmul_wt_bf16`; `native = false` forces the portable path (tests compare the two).
fn product(x: &[f32], w: &Bf16Rows, y: &mut [f32], native: bool) {
    debug_assert_eq!(x.len() / w.width * w.rows, y.len());
    #[cfg(target_arch = "x86_64")]
    if native {
        let mut xb = vec![0u16; x.len() / w.width * w.padded];
        for (dst, src) in xb.chunks_exact_mut(w.padded).zip(x.chunks_exact(w.width)) {
            for (d, &s) in dst.iter_mut().zip(src) {
                *d = to_bf16(s);
            }
        }
        // SAFETY: `native` is only true when the CPU has AVX-512F and AVX-512 BF16, the
        // features `avx512::product` is compiled for.
        unsafe { avx512::product(&xb, w, y) };
        return;
    }
    let _ = native;
    let xr: Vec<f32> = x.iter().map(|&v| from_bf16(to_bf16(v))).collect();
    matmul_wt(&xr, w, y);
}

#[cfg(target_arch = "x86_64")]
mod avx512 {
    use std::arch::x86_64::{
        __m512bh, __m512i, _mm512_dpbf16_ps, _mm512_loadu_si512, _mm512_reduce_add_ps,
        _mm512_setzero_ps,
    };

    use super::{Bf16Rows, CHUNK, OUT_TILE};

    /// Input rows per register tile: 4 x 5 accumulators + 4 weight registers + 1 input.
    const ROW_TILE: usize = 5;

    /// 32 bf16 values at `p`.
    ///
    /// # Safety
    /// `p..p + 32` must be readable.
    #[inline]
    #[target_feature(enable = "avx512f")]
    unsafe fn load(p: *const u16) -> __m512bh {
        // SAFETY: the caller guarantees 64 readable bytes; the load is unaligned, and
        // __m512i and __m512bh are both 64 plain bytes.
        unsafe { std::mem::transmute::<__m512i, __m512bh>(_mm512_loadu_si512(p.cast())) }
    }

    /// Dot products of one packed weight tile with `R` bf16 input rows (no closures: the
    /// loop body must stay in this function's target features).
    #[inline]
    #[target_feature(enable = "avx512f,avx512bf16")]
    fn tile<const R: usize>(x: [&[u16]; R], wt: &[u16]) -> [[f32; OUT_TILE]; R] {
        let chunks = wt.len() / (OUT_TILE * CHUNK);
        assert!(x.iter().all(|r| r.len() >= chunks * CHUNK), "input rows shorter than the weights");
        let mut acc = [[_mm512_setzero_ps(); OUT_TILE]; R];
        for c in 0..chunks {
            let at = wt[c * OUT_TILE * CHUNK..(c + 1) * OUT_TILE * CHUNK].as_ptr();
            // SAFETY: the slice just taken holds OUT_TILE (= 4) runs of CHUNK values.
            let wv: [__m512bh; OUT_TILE] = unsafe {
                [load(at), load(at.add(CHUNK)), load(at.add(2 * CHUNK)), load(at.add(3 * CHUNK))]
            };
            for r in 0..R {
                // SAFETY: rows hold at least chunks * CHUNK values (asserted above).
                let v = unsafe { load(x[r].as_ptr().add(c * CHUNK)) };
                for k in 0..OUT_TILE {
                    acc[r][k] = _mm512_dpbf16_ps(acc[r][k], wv[k], v);
                }
            }
        }
        let mut out = [[0f32; OUT_TILE]; R];
        for r in 0..R {
            for k in 0..OUT_TILE {
                out[r][k] = _mm512_reduce_add_ps(acc[r][k]);
            }
        }
        out
    }

    /// `y = x w^T`, `x` already bf16 with rows `w.padded` wide.
    #[target_feature(enable = "avx512f,avx512bf16")]
    pub(super) fn product(x: &[u16], w: &Bf16Rows, y: &mut [f32]) {
        let out = w.rows;
        let rows: Vec<&[u16]> = x.chunks_exact(w.padded).collect();
        let tile_len = OUT_TILE * w.padded;
        for (t, wt) in w.packed.chunks_exact(tile_len).enumerate() {
            let o = t * OUT_TILE;
            let mut r = 0;
            while r < rows.len() {
                let take = (rows.len() - r).min(ROW_TILE);
                let mut put = |res: &[[f32; OUT_TILE]]| {
                    for (i, v) in res.iter().enumerate() {
                        let dst = &mut y[(r + i) * out + o..(r + i + 1) * out];
                        for (d, &val) in dst.iter_mut().zip(v) {
                            *d = val;
                        }
                    }
                };
                let xs = &rows[r..r + take];
                match take {
                    5 => put(&tile::<5>([xs[0], xs[1], xs[2], xs[3], xs[4]], wt)),
                    4 => put(&tile::<4>([xs[0], xs[1], xs[2], xs[3]], wt)),
                    3 => put(&tile::<3>([xs[0], xs[1], xs[2]], wt)),
                    2 => put(&tile::<2>([xs[0], xs[1]], wt)),
                    _ => put(&tile::<1>([xs[0]], wt)),
                }
                r += take;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rounded(v: &[f32]) -> Vec<f32> {
        v.iter().map(|&x| from_bf16(to_bf16(x))).collect()
    }

    fn naive(x: &[f32], w: &[f32], inp: usize) -> Vec<f32> {
        let (out, rows) = (w.len() / inp, x.len() / inp);
        let mut y = vec![0.0; rows * out];
        for r in 0..rows {
            for o in 0..out {
                y[r * out + o] = (0..inp)
                    .map(|k| f64::from(x[r * inp + k]) * f64::from(w[o * inp + k]))
                    .sum::<f64>() as f32;
            }
        }
        y
    }

    #[test]
    fn rounding_is_to_nearest_even() {
        assert_eq!(to_bf16(1.0), 0x3f80);
        // 1 + 2^-8 is halfway between 1 and 1 + 2^-7: ties go to the even mantissa (1.0).
        assert_eq!(to_bf16(1.0 + 1.0 / 256.0), 0x3f80);
        assert_eq!(to_bf16(1.0 + 3.0 / 256.0), 0x3f82);
        assert_eq!(to_bf16(-2.5), 0xc020);
        assert!(from_bf16(to_bf16(f32::NAN)).is_nan());
        assert_eq!(from_bf16(to_bf16(f32::INFINITY)), f32::INFINITY);
        assert_eq!(from_bf16(to_bf16(f32::MAX)), f32::INFINITY);
        for v in [0.1f32, -3.7, 1e-3, 123.456] {
            assert!(((from_bf16(to_bf16(v)) - v) / v).abs() <= 1.0 / 256.0, "{v}");
        }
    }

    /// Both paths equal the exact product of the rounded operands (up to f32 summation),
    /// for widths and row counts that exercise the padding and every tile shape.
    #[test]
    fn both_paths_match_the_product_of_rounded_values() {
        for (inp, out) in [(37, 10), (64, 7), (96, 13)] {
            let w: Vec<f32> = (0..out * inp).map(|i| ((i * 5 % 11) as f32 - 5.0) * 0.137).collect();
            let w_packed = Bf16Rows::pack(&w, inp);
            for rows in 1..=12 {
                let x: Vec<f32> =
                    (0..rows * inp).map(|i| ((i * 13 % 7) as f32 - 3.0) * 0.2531).collect();
                let want = naive(&rounded(&x), &rounded(&w), inp);
                let mut paths = vec![false];
                if native() {
                    paths.push(true);
                }
                for fast in paths {
                    let mut y = vec![f32::NAN; rows * out];
                    product(&x, &w_packed, &mut y, fast);
                    for (a, b) in y.iter().zip(&want) {
                        assert!(
                            (a - b).abs() < 1e-4,
                            "{inp}x{out}, {rows} rows, native {fast}: {a} vs {b}"
                        );
                    }
                }
            }
        }
    }
}
