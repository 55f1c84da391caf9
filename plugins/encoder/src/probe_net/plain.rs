//! The trained decoder as plain arrays, for decoding a few rows. A new sentence goes through
//! every ensemble member's ~50 candle ops, and each op's fixed cost (allocation, dispatch:
//! ~8 us) dwarfs its arithmetic (0.3 M multiply-adds per member at 768 inputs): measured,
//! 0.4 ms per member. Plain loops over the same weights, held as 16-bit floats (the step is
//! bound by reading them; [`super::dot_f16`]), give candle's outputs to 1e-3 (tested).

use candle_core::Tensor;
use half::f16;

use super::dot_f16::{kernel, Dot};
use crate::error::EncoderError;

/// `y = x W^T + b`, `W` row-major `[out, in]`, its weights rounded to f16.
struct Dense {
    w: Vec<f16>,
    b: Vec<f32>,
    inp: usize,
    dot: Dot,
}

impl Dense {
    /// `None` when a weight is beyond f16's range (65504), where rounding would make it
    /// infinite; an error only when the tensors cannot be read.
    fn of(w: &Tensor, b: &Tensor) -> Result<Option<Self>, EncoderError> {
        let inp = w.dims2()?.1;
        let w: Vec<f16> =
            w.flatten_all()?.to_vec1::<f32>()?.into_iter().map(f16::from_f32).collect();
        if w.iter().any(|v| v.is_infinite()) {
            return Ok(None);
        }
        Ok(Some(Self { w, b: b.to_vec1()?, inp, dot: kernel() }))
    }

    fn apply(&self, x: &[f32]) -> Vec<f32> {
        self.w.chunks_exact(self.inp).zip(&self.b).map(|(row, b)| (self.dot)(row, x) + b).collect()
    }
}

/// One Linear-LayerNorm-LeakyReLU block.
struct Block {
    dense: Dense,
    gamma: Vec<f32>,
    beta: Vec<f32>,
    eps: f32,
}

/// A block's tensors: weight `[out, in]`, bias, LayerNorm gamma and beta, and its epsilon.
pub(crate) type BlockParts = (Tensor, Tensor, Tensor, Tensor, f64);

/// The decoder's forward pass on plain arrays.
pub(crate) struct PlainMlp {
    blocks: Vec<Block>,
    head: Dense,
    slope: f32,
}

impl PlainMlp {
    /// From the candle decoder's parameters; `None` when a weight does not fit f16 (the
    /// decoder then stays with candle).
    pub(crate) fn of(
        blocks: &[BlockParts],
        head: (&Tensor, &Tensor),
        slope: f64,
    ) -> Result<Option<Self>, EncoderError> {
        let mut plain = Vec::with_capacity(blocks.len());
        for (w, b, g, be, eps) in blocks {
            let Some(dense) = Dense::of(w, b)? else { return Ok(None) };
            plain.push(Block { dense, gamma: g.to_vec1()?, beta: be.to_vec1()?, eps: *eps as f32 });
        }
        let Some(head) = Dense::of(head.0, head.1)? else { return Ok(None) };
        Ok(Some(Self { blocks: plain, head, slope: slope as f32 }))
    }

    /// Decode each row of `x` (`rows * in_dim`) into `rows * out_dim` values.
    pub(crate) fn forward(&self, x: &[f32], in_dim: usize) -> Vec<f32> {
        x.chunks_exact(in_dim.max(1)).flat_map(|row| self.row(row)).collect()
    }

    fn row(&self, x: &[f32]) -> Vec<f32> {
        let mut h = x.to_vec();
        for b in &self.blocks {
            let z = b.dense.apply(&h);
            let n = z.len() as f32;
            let mean = z.iter().sum::<f32>() / n;
            let var = z.iter().map(|v| (v - mean) * (v - mean)).sum::<f32>() / n;
            let inv = 1.0 / (var + b.eps).sqrt();
            h = z
                .iter()
                .zip(b.gamma.iter().zip(&b.beta))
                .map(|(v, (g, be))| {
                    let y = (v - mean) * inv * g + be;
                    if y >= 0.0 {
                        y
                    } else {
                        y * self.slope
                    }
                })
                .collect();
        }
        self.head.apply(&h)
    }
}
