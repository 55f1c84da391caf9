//! The `bert` sentence encoder: a BERT-family transformer (candle-transformers' `BertModel`)
//! with sentence-transformers' tokenization, pooling and normalisation, so vectors match that
//! library's `encode(..., normalize_embeddings=True)`.

use std::path::Path;

use candle_core::{DType, Device, Tensor};
use candle_nn::VarBuilder;
use candle_transformers::models::bert::BertModel;
use murmur_policy_api::{Encoder, PluginError};
use tokenizers::{Tokenizer, TruncationParams};

use crate::config::{EncoderConfig, LayerMix};
use crate::error::EncoderError;
use crate::files::{self, ModelFiles};
use crate::layered::LayeredBert;
use crate::model_id::{hex, model_id};
use crate::pooling::{l2_normalize, Pooling};
use crate::threads::OneThread;

const DEFAULT_BATCH: usize = 32;
/// Forward passes over at most this many tokens (padding included) keep their matmuls on one
/// thread: below it gemm's thread hand-offs cost more than they save (measured: one
/// sentence 9 ms single-threaded against 13 ms with two threads, release, 2 cores).
const SINGLE_THREAD_TOKENS: usize = 64;

/// The transformer: candle's `BertModel` for the last layer (the default, and fastest), or
/// the layered forward pass when chosen layers are pooled.
enum Backbone {
    Last(BertModel),
    Layers { model: LayeredBert, layers: Vec<usize>, mix: LayerMix },
}

/// A loaded model directory.
pub struct BertSentenceEncoder {
    model: Backbone,
    tokenizer: Tokenizer,
    device: Device,
    dim: usize,
    pooling: Pooling,
    normalize: bool,
    max_seq_length: usize,
    batch_size: usize,
    pad_id: u32,
    describe: String,
    one_thread: OneThread,
    always_one_thread: bool,
}

impl BertSentenceEncoder {
    /// Load `dir` with `config` (TOML, may be empty).
    pub fn load(dir: &Path, config: &str) -> Result<Self, EncoderError> {
        let cfg = EncoderConfig::parse(config)?;
        let files = ModelFiles::read(dir)?;
        let device = Device::Cpu;
        // Positions beyond the position table do not exist, whatever the settings say.
        let max_seq_length = cfg
            .max_seq_length
            .unwrap_or(files.max_seq_length)
            .min(files.bert.max_position_embeddings);
        let tokenizer = load_tokenizer(&dir.join(files::TOKENIZER), max_seq_length)?;
        let model = load_weights(&dir.join(files::WEIGHTS), &files, &device, &cfg)?;
        let pooling = cfg.pooling.unwrap_or(files.pooling);
        let normalize = cfg.normalize.unwrap_or(files.normalize);
        let id = model_id(dir, &files::identity_files(&files))?;
        let mut representation = serde_json::json!({ "pooling": pooling, "normalize": normalize, "max_seq_length": max_seq_length });
        let mut dim = files.bert.hidden_size;
        if let Backbone::Layers { layers, mix, .. } = &model {
            // Only when set, so the default key (and every cache built with it) stays valid.
            representation["layers"] = serde_json::json!(layers);
            representation["layer_mix"] = serde_json::json!(mix);
            if *mix == LayerMix::Concat {
                dim *= layers.len();
            }
        }
        let key = hex(&<sha2::Sha256 as sha2::Digest>::digest(format!("{id}:{representation}")));
        let describe = serde_json::json!({
            "model_id": id,
            "embedding_key": key,
            "dim": dim,
            "max_seq_length": max_seq_length,
            "pooling": pooling,
            "normalize": normalize,
            "model_dir": dir.display().to_string(),
            "model_type": "bert",
            "depth": files.bert.num_hidden_layers,
            "layers": representation.get("layers"),
            "layer_mix": representation.get("layer_mix"),
        })
        .to_string();
        Ok(Self {
            model,
            pad_id: files.bert.pad_token_id as u32,
            tokenizer,
            device,
            dim,
            pooling,
            normalize,
            max_seq_length,
            batch_size: cfg.batch_size.unwrap_or(DEFAULT_BATCH),
            describe,
            one_thread: OneThread::new().map_err(EncoderError::Config)?,
            always_one_thread: cfg.threads.unwrap_or(1) == 1,
        })
    }

    /// Token ids of each text, truncated to `max_seq_length` (including [CLS] and [SEP]).
    fn tokenize(&self, texts: &[&str]) -> Result<Vec<Vec<u32>>, EncoderError> {
        let encodings = self
            .tokenizer
            .encode_batch(texts.to_vec(), true)
            .map_err(|e| EncoderError::Tokenize(e.to_string()))?;
        Ok(encodings.into_iter().map(|e| e.get_ids().to_vec()).collect())
    }

    /// One forward pass over sequences padded to the longest: `[n, dim]` pooled vectors.
    fn forward(&self, ids: &[&Vec<u32>]) -> Result<Tensor, EncoderError> {
        let len = ids.iter().map(|v| v.len()).max().unwrap_or(0).max(1);
        let mut flat_ids = Vec::with_capacity(ids.len() * len);
        let mut flat_mask = Vec::with_capacity(ids.len() * len);
        for seq in ids {
            flat_ids.extend(seq.iter().copied().chain(std::iter::repeat(self.pad_id)).take(len));
            flat_mask.extend((0..len).map(|i| u32::from(i < seq.len())));
        }
        let input = Tensor::from_vec(flat_ids, (ids.len(), len), &self.device)?;
        let mask = Tensor::from_vec(flat_mask, (ids.len(), len), &self.device)?;
        let pooled = match &self.model {
            Backbone::Last(model) => {
                let types = input.zeros_like()?;
                self.pooling.apply(&model.forward(&input, &types, Some(&mask))?, &mask)?
            }
            Backbone::Layers { model, layers, mix } => {
                let upto = layers.iter().copied().max().unwrap_or(0);
                let states = model.states(&input, &mask, upto)?;
                self.mix_layers(&states, layers, *mix, &mask)?
            }
        };
        if self.normalize {
            l2_normalize(&pooled)
        } else {
            Ok(pooled)
        }
    }

    /// Pool each chosen layer, then combine. With normalisation on, each layer's vector is
    /// normalised first, so layers of different scale (the embedding layer's states are
    /// larger) weigh the same.
    fn mix_layers(
        &self,
        states: &[Tensor],
        layers: &[usize],
        mix: LayerMix,
        mask: &Tensor,
    ) -> Result<Tensor, EncoderError> {
        let pooled = layers
            .iter()
            .map(|&l| {
                let p = self.pooling.apply(&states[l], mask)?;
                if self.normalize && layers.len() > 1 {
                    l2_normalize(&p)
                } else {
                    Ok(p)
                }
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(match mix {
            LayerMix::Mean => (Tensor::stack(&pooled, 0)?.sum(0)? / pooled.len() as f64)?,
            LayerMix::Concat => Tensor::cat(&pooled, 1)?,
        })
    }

    /// The longest sequence this encoder keeps, in tokens.
    pub fn max_seq_length(&self) -> usize {
        self.max_seq_length
    }
}

fn load_tokenizer(path: &Path, max_len: usize) -> Result<Tokenizer, EncoderError> {
    let corrupt = |msg: String| EncoderError::Corrupt { path: path.to_path_buf(), msg };
    let mut tok = Tokenizer::from_file(path)
        .map_err(|e| corrupt(format!("not a tokenizers JSON file: {e}")))?;
    // tokenizer.json often carries its own fixed padding/truncation (MiniLM: 128); the
    // sentence-transformers behaviour is truncation at max_seq_length and no fixed padding.
    tok.with_padding(None);
    tok.with_truncation(Some(TruncationParams { max_length: max_len, ..Default::default() }))
        .map_err(|e| corrupt(format!("cannot truncate at {max_len} tokens: {e}")))?;
    Ok(tok)
}

fn load_weights(
    path: &Path,
    files: &ModelFiles,
    device: &Device,
    cfg: &EncoderConfig,
) -> Result<Backbone, EncoderError> {
    let corrupt = |msg: String| EncoderError::Corrupt { path: path.to_path_buf(), msg };
    let bytes = std::fs::read(path).map_err(|e| corrupt(format!("cannot read: {e}")))?;
    let vb = VarBuilder::from_buffered_safetensors(bytes, DType::F32, device)
        .map_err(|e| corrupt(format!("not a safetensors file: {e}")))?;
    let wrong = |e: candle_core::Error| {
        corrupt(format!("does not hold the BERT described by {}: {e}", files::CONFIG))
    };
    let Some(layers) = cfg.layers.clone() else {
        return Ok(Backbone::Last(BertModel::load(vb, &files.bert).map_err(wrong)?));
    };
    let depth = files.bert.num_hidden_layers;
    if let Some(bad) = layers.iter().find(|&&l| l > depth) {
        return Err(EncoderError::Config(format!(
            "layers: {bad} is past the model's {depth} layers (0 = embeddings, {depth} = last)"
        )));
    }
    let model = LayeredBert::load(vb, &files.bert).map_err(wrong)?;
    Ok(Backbone::Layers { model, layers, mix: cfg.layer_mix.unwrap_or_default() })
}

impl Encoder for BertSentenceEncoder {
    fn new(model_dir: &str, config: &str) -> Result<Self, PluginError> {
        Ok(Self::load(Path::new(model_dir), config)?)
    }

    fn dim(&self) -> usize {
        self.dim
    }

    fn describe(&self) -> String {
        self.describe.clone()
    }

    fn encode(&mut self, texts: &[&str], out: &mut [f32]) -> Result<(), PluginError> {
        Ok(self.encode_into(texts, out)?)
    }
}

impl BertSentenceEncoder {
    /// Encode into `out` (`texts.len() * dim`). Sentences are sorted by length and run in
    /// batches, so padding stays small; results go back in input order.
    pub fn encode_into(&self, texts: &[&str], out: &mut [f32]) -> Result<(), EncoderError> {
        if out.len() != texts.len() * self.dim {
            return Err(EncoderError::Config(format!(
                "output has {} floats, {} texts need {}",
                out.len(),
                texts.len(),
                texts.len() * self.dim
            )));
        }
        let ids = self.tokenize(texts)?;
        let mut order: Vec<usize> = (0..texts.len()).collect();
        order.sort_by_key(|&i| ids[i].len());
        for chunk in order.chunks(self.batch_size) {
            let batch: Vec<&Vec<u32>> = chunk.iter().map(|&i| &ids[i]).collect();
            let tokens = batch.len() * batch.iter().map(|v| v.len()).max().unwrap_or(0);
            let run = || self.forward(&batch).and_then(|t| Ok(t.to_vec2::<f32>()?));
            let rows = if self.always_one_thread || tokens <= SINGLE_THREAD_TOKENS {
                self.one_thread.run(run)
            } else {
                run()
            }?;
            for (&i, row) in chunk.iter().zip(rows) {
                out[i * self.dim..(i + 1) * self.dim].copy_from_slice(&row);
            }
        }
        Ok(())
    }
}
