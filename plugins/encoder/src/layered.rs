//! A BERT forward pass that keeps the hidden state after every layer, for pooling chosen
//! layers. Written from the BERT architecture with candle_nn's ops; it is the default path,
//! and its pooled vectors equal sentence-transformers' to 2e-6 per element
//! (tests/reference.rs). Its GELU ([`crate::gelu`]) is vectorised where candle's calls a
//! scalar erf per activation, 0.6-0.8 ms of a one-sentence pass. Fine-tuning ([`LayeredBert::load_tunable`])
//! makes the top blocks' weights variables and runs them with a LayerNorm built from plain
//! ops, because candle's fused LayerNorm has no backward pass.

use std::collections::HashMap;

use crate::bert_config::{BertConfig, HiddenAct};
use candle_core::{DType, Device, Module, Tensor, Var, D};
use candle_nn::{embedding, layer_norm, linear, Embedding, LayerNorm, Linear, VarBuilder, VarMap};

/// The tensor-name prefix of a file's BERT weights (`bert.` in some exports, none in others).
pub fn prefix_of(tensors: &HashMap<String, Tensor>) -> &'static str {
    if tensors.contains_key("bert.embeddings.word_embeddings.weight") {
        "bert."
    } else {
        ""
    }
}

/// Name of block `i`'s tensors, below `prefix`.
fn block_prefix(prefix: &str, i: usize) -> String {
    format!("{prefix}encoder.layer.{i}.")
}

/// One transformer block's weights.
struct Block {
    query: Linear,
    key: Linear,
    value: Linear,
    attn_out: Linear,
    attn_norm: LayerNorm,
    up: Linear,
    down: Linear,
    out_norm: LayerNorm,
}

impl Block {
    fn load(vb: VarBuilder, c: &BertConfig) -> candle_core::Result<Self> {
        let (h, i) = (c.hidden_size, c.intermediate_size);
        let att = vb.pp("attention");
        Ok(Self {
            query: linear(h, h, att.pp("self").pp("query"))?,
            key: linear(h, h, att.pp("self").pp("key"))?,
            value: linear(h, h, att.pp("self").pp("value"))?,
            attn_out: linear(h, h, att.pp("output").pp("dense"))?,
            attn_norm: layer_norm(h, c.layer_norm_eps, att.pp("output").pp("LayerNorm"))?,
            up: linear(h, i, vb.pp("intermediate").pp("dense"))?,
            down: linear(i, h, vb.pp("output").pp("dense"))?,
            out_norm: layer_norm(h, c.layer_norm_eps, vb.pp("output").pp("LayerNorm"))?,
        })
    }
}

/// BERT weights with a forward pass that returns every layer's states.
pub struct LayeredBert {
    words: Embedding,
    positions: Embedding,
    token_types: Embedding,
    emb_norm: LayerNorm,
    blocks: Vec<Block>,
    heads: usize,
    act: HiddenAct,
    /// Blocks from this index on run with the differentiable LayerNorm (fine-tuning).
    tuned_from: usize,
}

impl LayeredBert {
    /// Load from a sentence-transformers safetensors file's tensors (with or without the
    /// `bert.` prefix).
    pub fn load(vb: VarBuilder, c: &BertConfig) -> candle_core::Result<Self> {
        let vb = if vb.contains_tensor("bert.embeddings.word_embeddings.weight") {
            vb.pp("bert")
        } else {
            vb
        };
        let e = vb.pp("embeddings");
        let blocks = (0..c.num_hidden_layers)
            .map(|i| Block::load(vb.pp("encoder").pp("layer").pp(i), c))
            .collect::<candle_core::Result<Vec<_>>>()?;
        Ok(Self {
            words: embedding(c.vocab_size, c.hidden_size, e.pp("word_embeddings"))?,
            positions: embedding(
                c.max_position_embeddings,
                c.hidden_size,
                e.pp("position_embeddings"),
            )?,
            token_types: embedding(
                c.type_vocab_size,
                c.hidden_size,
                e.pp("token_type_embeddings"),
            )?,
            emb_norm: layer_norm(c.hidden_size, c.layer_norm_eps, e.pp("LayerNorm"))?,
            blocks,
            heads: c.num_attention_heads,
            act: c.hidden_act,
            tuned_from: usize::MAX,
        })
    }

    /// Load from `tensors` (a weights file's) with blocks `first..` as variables in
    /// `varmap`, under the file's own names and initialised from it, for fine-tuning; the
    /// blocks below stay constant.
    pub fn load_tunable(
        tensors: &HashMap<String, Tensor>,
        c: &BertConfig,
        first: usize,
        varmap: &VarMap,
        dev: &Device,
    ) -> candle_core::Result<Self> {
        let prefix = prefix_of(tensors);
        {
            let mut vars = varmap
                .data()
                .lock()
                .map_err(|_| candle_core::Error::Msg("varmap poisoned".into()))?;
            for i in first..c.num_hidden_layers {
                let p = block_prefix(prefix, i);
                for (name, t) in tensors.iter().filter(|(n, _)| n.starts_with(&p)) {
                    vars.insert(name.clone(), Var::from_tensor(t)?);
                }
            }
        }
        let mut model = Self::load(VarBuilder::from_tensors(tensors.clone(), DType::F32, dev), c)?;
        let trainable = VarBuilder::from_varmap(varmap, DType::F32, dev);
        for i in first..c.num_hidden_layers {
            model.blocks[i] =
                Block::load(trainable.pp(block_prefix(prefix, i).trim_end_matches('.')), c)?;
        }
        model.tuned_from = first;
        Ok(model)
    }

    /// Outputs of blocks `from..upto` (0-based block indices) run on `x`, the state before
    /// block `from`, under `mask`.
    pub fn run_blocks(
        &self,
        x: &Tensor,
        mask: &Tensor,
        from: usize,
        upto: usize,
    ) -> candle_core::Result<Vec<Tensor>> {
        let bias = attention_bias(mask)?;
        let mut out: Vec<Tensor> = Vec::new();
        for (i, block) in self.blocks.iter().enumerate().take(upto).skip(from) {
            let h = out.last().unwrap_or(x);
            let next = self.block(block, h, &bias, i >= self.tuned_from)?;
            out.push(next);
        }
        Ok(out)
    }

    /// Number of encoder layers.
    pub fn depth(&self) -> usize {
        self.blocks.len()
    }

    /// States `[batch, seq, hidden]` for ids `[batch, seq]` (token type 0) under `mask`
    /// (1 = token): element 0 is the embedding output (after its LayerNorm), element i the
    /// output of layer i, up to layer `upto` (no work is done past it). Without `positions`
    /// element 0 leaves out the position embeddings (only for `upto = 0`: the layers need
    /// them).
    pub fn states(
        &self,
        ids: &Tensor,
        mask: &Tensor,
        upto: usize,
        positions: bool,
    ) -> candle_core::Result<Vec<Tensor>> {
        if !positions && upto > 0 {
            return Err(candle_core::Error::Msg(
                "states without positions exist for layer 0 only".into(),
            ));
        }
        let (_, len) = ids.dims2()?;
        let mut x = self.words.forward(ids)?.add(&self.token_types.forward(&ids.zeros_like()?)?)?;
        if positions {
            let pos = Tensor::arange(0u32, len as u32, ids.device())?;
            x = x.broadcast_add(&self.positions.forward(&pos)?)?;
        }
        let first = self.emb_norm.forward(&x)?;
        let rest = self.run_blocks(&first, mask, 0, upto)?;
        Ok(std::iter::once(first).chain(rest).collect())
    }

    fn block(
        &self,
        b: &Block,
        x: &Tensor,
        bias: &Tensor,
        differentiable: bool,
    ) -> candle_core::Result<Tensor> {
        let norm = |ln: &LayerNorm, t: &Tensor| {
            if differentiable {
                plain_layer_norm(ln, t)
            } else {
                ln.forward(t)
            }
        };
        let (n, len, hidden) = x.dims3()?;
        let hd = hidden / self.heads;
        let split = |t: Tensor| t.reshape((n, len, self.heads, hd))?.transpose(1, 2)?.contiguous();
        let q = split(b.query.forward(x)?)?;
        let k = split(b.key.forward(x)?)?;
        let v = split(b.value.forward(x)?)?;
        let scores = (q.matmul(&k.t()?)? / (hd as f64).sqrt())?.broadcast_add(bias)?;
        let ctx = candle_nn::ops::softmax(&scores, D::Minus1)?
            .matmul(&v)?
            .transpose(1, 2)?
            .contiguous()?
            .reshape((n, len, hidden))?;
        let a = norm(&b.attn_norm, &(b.attn_out.forward(&ctx)? + x)?)?;
        let up = b.up.forward(&a)?;
        let up = match self.act {
            // candle's op where a gradient is needed; else the vectorised one (crate::gelu).
            HiddenAct::Gelu if differentiable => up.gelu_erf()?,
            HiddenAct::Gelu => crate::gelu::gelu_erf(&up)?,
            HiddenAct::GeluApproximate => up.gelu()?,
            HiddenAct::Relu => up.relu()?,
        };
        norm(&b.out_norm, &(b.down.forward(&up)? + a)?)
    }
}

/// The additive attention mask `[b, 1, 1, s]`: padding gets the most negative score, so
/// softmax gives it no weight.
fn attention_bias(mask: &Tensor) -> candle_core::Result<Tensor> {
    let m = mask.to_dtype(DType::F32)?.unsqueeze(1)?.unsqueeze(1)?;
    (m.ones_like()? - m)? * f64::from(f32::MIN)
}

/// LayerNorm from plain tensor ops (which all have gradients), equal to candle's fused one.
fn plain_layer_norm(ln: &LayerNorm, x: &Tensor) -> candle_core::Result<Tensor> {
    let h = x.dim(D::Minus1)? as f64;
    let centred = x.broadcast_sub(&(x.sum_keepdim(D::Minus1)? / h)?)?;
    let var = (centred.sqr()?.sum_keepdim(D::Minus1)? / h)?;
    let normed = centred.broadcast_div(&(var + ln.eps())?.sqrt()?)?;
    let scaled = normed.broadcast_mul(ln.weight())?;
    match ln.bias() {
        Some(b) => scaled.broadcast_add(b),
        None => Ok(scaled),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_differentiable_layer_norm_equals_candles_fused_one() {
        let dev = Device::Cpu;
        let x = Tensor::randn(0f32, 2.0, (2, 5, 8), &dev).unwrap();
        let w = Tensor::randn(1f32, 0.1, 8, &dev).unwrap();
        let b = Tensor::randn(0f32, 0.1, 8, &dev).unwrap();
        let ln = LayerNorm::new(w, b, 1e-12);
        let d = (ln.forward(&x).unwrap() - plain_layer_norm(&ln, &x).unwrap()).unwrap();
        assert!(d.abs().unwrap().max_all().unwrap().to_scalar::<f32>().unwrap() < 1e-5);
        // And it has a gradient (the fused op has none).
        let v = Var::from_tensor(&x).unwrap();
        let g = plain_layer_norm(&ln, v.as_tensor()).unwrap().sqr().unwrap().sum_all().unwrap();
        assert!(g.backward().unwrap().get(v.as_tensor()).is_some());
    }
}
