//! A BERT forward pass that keeps the hidden state after every layer, for pooling chosen
//! layers (candle-transformers' `BertModel` returns only the last). Written from the BERT
//! architecture with candle_nn's ops; the last layer equals `BertModel`'s output to float
//! rounding (tests/layers.rs checks it). Used only when `layers` is set, so the default path
//! stays `BertModel`, bit-identical to before.

use candle_core::{DType, Module, Tensor, D};
use candle_nn::{embedding, layer_norm, linear, Embedding, LayerNorm, Linear, VarBuilder};
use candle_transformers::models::bert::{Config, HiddenAct};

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
    fn load(vb: VarBuilder, c: &Config) -> candle_core::Result<Self> {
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
}

impl LayeredBert {
    /// Load from a sentence-transformers safetensors file's tensors (with or without the
    /// `bert.` prefix).
    pub fn load(vb: VarBuilder, c: &Config) -> candle_core::Result<Self> {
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
        })
    }

    /// Number of encoder layers.
    pub fn depth(&self) -> usize {
        self.blocks.len()
    }

    /// States `[batch, seq, hidden]` for ids `[batch, seq]` (token type 0) under `mask`
    /// (1 = token): element 0 is the embedding output (after its LayerNorm), element i the
    /// output of layer i, up to layer `upto` (no work is done past it).
    pub fn states(
        &self,
        ids: &Tensor,
        mask: &Tensor,
        upto: usize,
    ) -> candle_core::Result<Vec<Tensor>> {
        let (_, len) = ids.dims2()?;
        let pos = Tensor::arange(0u32, len as u32, ids.device())?;
        let x = self
            .words
            .forward(ids)?
            .add(&self.token_types.forward(&ids.zeros_like()?)?)?
            .broadcast_add(&self.positions.forward(&pos)?)?;
        let mut out = vec![self.emb_norm.forward(&x)?];
        // Padding gets the most negative score, so softmax gives it no weight.
        let m = mask.to_dtype(DType::F32)?.unsqueeze(1)?.unsqueeze(1)?;
        let bias = ((m.ones_like()? - m)? * f64::from(f32::MIN))?;
        for block in self.blocks.iter().take(upto) {
            let h =
                out.last().map_or_else(|| Err(candle_core::Error::Msg("no state".into())), Ok)?;
            let next = self.block(block, h, &bias)?;
            out.push(next);
        }
        Ok(out)
    }

    fn block(&self, b: &Block, x: &Tensor, bias: &Tensor) -> candle_core::Result<Tensor> {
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
        let a = b.attn_norm.forward(&(b.attn_out.forward(&ctx)? + x)?)?;
        let up = b.up.forward(&a)?;
        let up = match self.act {
            HiddenAct::Gelu => up.gelu_erf()?,
            HiddenAct::GeluApproximate => up.gelu()?,
            HiddenAct::Relu => up.relu()?,
        };
        b.out_norm.forward(&(b.down.forward(&up)? + a)?)
    }
}
