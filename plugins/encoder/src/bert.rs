//! The `bert` sentence encoder: a BERT-family transformer (the layered pass of
//! [`crate::layered`], on the hyperparameters of [`crate::bert_config`]) with
//! sentence-transformers' tokenization, pooling and normalisation, so vectors match that
//! library's `encode(..., normalize_embeddings=True)`.

use std::collections::HashMap;
use std::path::Path;

use candle_core::{DType, Device, Tensor};
use candle_nn::VarBuilder;
use murmur_policy_api::{Encoder, PluginError};
use tokenizers::{Tokenizer, TruncationParams};

use crate::attention::{self, AttentionPool, PoolConfig, PoolFeatures, TokenStates};
use crate::config::{EncoderConfig, LayerMix};
use crate::error::EncoderError;
use crate::files::{self, ModelFiles};
use crate::initials::Initials;
use crate::layered::LayeredBert;
use crate::model_id::{hex, model_id};
use crate::pooling::{l2_normalize, PoolTokens, Pooling};
use crate::sense::{self, Sense, SenseConfig};
use crate::stems::Stems;
use crate::threads::OneThread;
use crate::tune::{self, TuneConfig, TuneInput};
use crate::typos::Typos;

const DEFAULT_BATCH: usize = 32;
/// Forward passes over at most this many tokens (padding included) keep their matmuls on one
/// thread: below it gemm's thread hand-offs cost more than they save (measured: one
/// sentence 9 ms single-threaded against 13 ms with two threads, release, 2 cores).
const SINGLE_THREAD_TOKENS: usize = 64;
/// Batches of at most this many sentences pool on plain arrays ([`attention::plain`]); larger
/// ones (the catalogue, training) keep candle's batched ops.
const PLAIN_POOL_ROWS: usize = 8;

/// The transformer and the layers it pools.
struct Backbone {
    model: LayeredBert,
    /// Pooled layers, in the configured order (the last alone by default).
    layers: Vec<usize>,
    /// How several pooled layers combine.
    mix: LayerMix,
    /// Whether layer 0 adds the position embeddings.
    positions: bool,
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
    /// The learned pooling in use (`attention_pool`), instead of `pooling`.
    attention: Option<AttentionPool>,
    /// With `stems = true`: unseen tokens read by their stems in the pool's vocabulary.
    stems: Option<Stems>,
    /// With `typos = true`: split words one edit from a fitted word read as it.
    typos: Option<Typos>,
    /// With `initials = true`: single letters read as the words the catalogue abbreviates.
    initials: Option<Initials>,
    /// With `sense = true`: the table of location words' fitted senses, and which token ids
    /// continue a word.
    sense: Option<(Sense, Vec<bool>)>,
    /// The unseen shares of the last `encode` call's sentences, where its pass made them:
    /// a console asks for a new sentence's share right after encoding it, and the same
    /// scores give both.
    last_shares: std::sync::Mutex<HashMap<String, f32>>,
    /// What a pool fitted on this encoder is trained on.
    features: PoolFeatures,
    /// The model directory's files (fine-tuning copies them).
    files: ModelFiles,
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
        let features = PoolFeatures {
            model_id: id.clone(),
            layers: cfg.layers.clone().unwrap_or_default(),
            layer_mix: cfg.layer_mix.unwrap_or_default(),
            normalize,
            positions: model.positions,
        };
        let mut representation = serde_json::json!({ "pooling": pooling, "normalize": normalize, "max_seq_length": max_seq_length });
        let mut dim = files.bert.hidden_size;
        if cfg.layers.is_some() {
            // Only when set, so the default key (and every cache built with it) stays valid.
            representation["layers"] = serde_json::json!(model.layers);
            representation["layer_mix"] = serde_json::json!(model.mix);
            if model.mix == LayerMix::Concat {
                dim *= model.layers.len();
            }
        }
        if !model.positions {
            // Only when off: the default key stays the one every cache was built with.
            representation["positions"] = serde_json::json!(false);
        }
        let attention = match &cfg.attention_pool {
            None => None,
            Some(pool_dir) => {
                let (pool, hash) = attention::load(Path::new(pool_dir), &features, &device)?;
                // Only when set, like `layers`: the pool's weights make other vectors.
                representation["attention_pool"] = serde_json::json!(hash);
                Some(pool)
            }
        };
        // Stems and slips read unseen words through the words the pool was fitted on.
        let vocabulary = |key: &str| {
            attention.as_ref().and_then(AttentionPool::vocabulary).ok_or_else(|| {
                EncoderError::Config(format!(
                    "{key} = true needs a pool that keeps its vocabulary: fit it with \
                     unseen_weight below 1"
                ))
            })
        };
        let (want_stems, want_typos) = (cfg.stems == Some(true), cfg.typos == Some(true));
        let want_initials = cfg.initials == Some(true);
        let want_sense = cfg.sense == Some(true) && cfg.attention_pool.is_some();
        let want_whole = cfg.whole_words == Some(true);
        // Read once for every reading that needs it.
        let words = (want_stems || want_typos || want_initials || want_sense || want_whole)
            .then(|| tokenizer.get_vocab(true));
        let stems = match &words {
            Some(w) if want_stems => Some(Stems::new(w, vocabulary("stems")?)),
            _ => None,
        };
        let typos = match &words {
            Some(w) if want_typos => {
                // A slip may also be of a word the stems read ("norhteast").
                let also = stems.as_ref().map(Stems::read_ids).unwrap_or_default();
                Some(Typos::new(w, vocabulary("typos")?, &also))
            }
            _ => None,
        };
        let initials = match (&words, &cfg.attention_pool) {
            (Some(w), Some(dir)) if want_initials => {
                Some(Initials::load(Path::new(dir), w, vocabulary("initials")?)?)
            }
            _ => None,
        };
        if want_whole {
            vocabulary("whole_words")?;
        }
        // Which token ids continue a word, for both readings that need it.
        let word_pieces = words.as_ref().filter(|_| want_whole || want_sense).map(pieces);
        let attention = match (&word_pieces, attention) {
            (Some(p), Some(pool)) if want_whole => {
                representation["whole_words"] = serde_json::json!(WHOLE_WORDS_RULE);
                Some(pool.with_whole_words(p.clone()))
            }
            (_, pool) => pool,
        };
        // Only when on, like `positions`: other readings make other vectors.
        if let Some(s) = &stems {
            representation["stems"] = serde_json::json!(s.digest());
        }
        if typos.is_some() {
            representation["typos"] = serde_json::json!(crate::typos::RULE);
        }
        if let Some(i) = &initials {
            representation["initials"] = serde_json::json!(i.digest());
        }
        let sense = match (&words, &cfg.attention_pool, word_pieces) {
            (Some(vocab), Some(pool_dir), Some(p)) if want_sense => {
                let table = Sense::load(Path::new(pool_dir), vocab, &id)?;
                check_sense_layer(table.layer(), files.bert.num_hidden_layers)?;
                representation["sense"] = serde_json::json!(table.digest());
                Some((table, p))
            }
            _ => None,
        };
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
            "attention_pool": representation.get("attention_pool"),
            "stems": stems.as_ref().map(Stems::len),
            "typos": representation.get("typos"),
            "initials": initials.as_ref().map(Initials::len),
            "sense": representation.get("sense"),
            "whole_words": representation.get("whole_words"),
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
            attention,
            stems,
            typos,
            initials,
            sense,
            last_shares: std::sync::Mutex::default(),
            features,
            files,
        })
    }

    /// Token ids of each text, truncated to `max_seq_length` (including [CLS] and [SEP]).
    fn tokenize(&self, texts: &[&str]) -> Result<Vec<Vec<u32>>, EncoderError> {
        let mut ids = self.raw_ids(texts)?;
        // Before any other reading: a word used in another sense is not read at all.
        if let Some((table, pieces)) = &self.sense {
            ids = self.without_other_senses(ids, table, pieces)?;
        }
        // Slips first: they read whole split words, stems then read single tokens.
        if let Some(typos) = &self.typos {
            ids = ids.iter().map(|seq| typos.apply(seq)).collect();
        }
        if let Some(initials) = &self.initials {
            ids = ids.iter().map(|seq| initials.apply(seq)).collect();
        }
        if let Some(stems) = &self.stems {
            ids = ids.iter().map(|seq| stems.apply(seq)).collect();
            // A compound adds a token: stay within the sequence length, keeping [SEP] last.
            for seq in ids.iter_mut().filter(|s| s.len() > self.max_seq_length) {
                let last = seq.pop();
                seq.truncate(self.max_seq_length.saturating_sub(1));
                seq.extend(last);
            }
        }
        Ok(ids)
    }

    /// The tokenizer's own ids of each text, truncated to `max_seq_length`.
    fn raw_ids(&self, texts: &[&str]) -> Result<Vec<Vec<u32>>, EncoderError> {
        let encodings = self
            .tokenizer
            .encode_batch(texts.to_vec(), true)
            .map_err(|e| EncoderError::Tokenize(e.to_string()))?;
        Ok(encodings.into_iter().map(|e| e.get_ids().to_vec()).collect())
    }

    /// `ids` with the location words `table` finds used in another sense left out.
    fn without_other_senses(
        &self,
        ids: Vec<Vec<u32>>,
        table: &Sense,
        pieces: &[bool],
    ) -> Result<Vec<Vec<u32>>, EncoderError> {
        let drifted = self.drifted(&ids, table, pieces)?;
        Ok(ids.iter().zip(&drifted).map(|(seq, d)| Sense::keep(seq, d)).collect())
    }

    /// For each of `ids`, the positions of the location words `table` finds used in another
    /// sense; only sequences holding a word it checks go through the layers.
    fn drifted(
        &self,
        ids: &[Vec<u32>],
        table: &Sense,
        pieces: &[bool],
    ) -> Result<Vec<Vec<usize>>, EncoderError> {
        let checked: Vec<usize> =
            (0..ids.len()).filter(|&i| table.concerns(&ids[i], pieces)).collect();
        let seqs: Vec<Vec<u32>> = checked.iter().map(|&i| ids[i].clone()).collect();
        let states = self.context_states(&seqs, table.layer())?;
        let mut out = vec![Vec::new(); ids.len()];
        for (&i, st) in checked.iter().zip(&states) {
            out[i] = table.drifted(&ids[i], st, pieces);
        }
        Ok(out)
    }

    /// [`Encoder::set_aside`]: the words of each text the sense check leaves out (none
    /// without `sense = true`).
    pub fn set_aside_words(&self, texts: &[&str]) -> Result<Vec<Vec<String>>, EncoderError> {
        let Some((table, pieces)) = &self.sense else {
            return Ok(vec![Vec::new(); texts.len()]);
        };
        let ids = self.raw_ids(texts)?;
        let drifted = self.drifted(&ids, table, pieces)?;
        let word = |id: u32| {
            self.tokenizer.id_to_token(id).ok_or_else(|| {
                EncoderError::Tokenize(format!("token id {id} is not in the vocabulary"))
            })
        };
        ids.iter().zip(&drifted).map(|(seq, d)| d.iter().map(|&i| word(seq[i])).collect()).collect()
    }

    /// [`Encoder::read_words`]: the whole words of each text after every reading
    /// [`Self::tokenize`] applies.
    pub fn words_read(&self, texts: &[&str]) -> Result<Vec<Vec<String>>, EncoderError> {
        let ids = self.tokenize(texts)?;
        let word = |id: &u32| self.tokenizer.id_to_token(*id).filter(|t| crate::stems::is_word(t));
        Ok(ids.iter().map(|seq| seq.iter().filter_map(word).collect()).collect())
    }

    /// Each sequence's token states after encoder layer `layer` (with positions), one row
    /// per token, in batches.
    fn context_states(
        &self,
        ids: &[Vec<u32>],
        layer: usize,
    ) -> Result<Vec<Vec<Vec<f32>>>, EncoderError> {
        let mut out = Vec::with_capacity(ids.len());
        for chunk in ids.chunks(self.batch_size) {
            let batch: Vec<&Vec<u32>> = chunk.iter().collect();
            let len = batch.iter().map(|v| v.len()).max().unwrap_or(0).max(1);
            let (input, mask) = self.padded(&batch, len)?;
            let rows = self.one_thread.run(|| -> Result<_, EncoderError> {
                let mut states = self.model.model.states(&input, &mask, layer, true)?;
                let last = states.pop().ok_or_else(|| {
                    EncoderError::Config(format!("no states after layer {layer}"))
                })?;
                Ok(last.to_vec3::<f32>()?)
            })?;
            for (seq, mut r) in chunk.iter().zip(rows) {
                r.truncate(seq.len());
                out.push(r);
            }
        }
        Ok(out)
    }

    /// Learn `cfg`'s sense table from `texts` (the pool's fitted sentences) into `dir`.
    fn fit_sense(
        &self,
        cfg: &SenseConfig,
        texts: &[&str],
        dir: &Path,
    ) -> Result<sense::SenseReport, EncoderError> {
        let ids = self.raw_ids(texts)?;
        let states = self.context_states(&ids, cfg.layer)?;
        let vocabulary = self.tokenizer.get_vocab(true);
        let input = sense::FitInput {
            ids: &ids,
            texts,
            states: &states,
            pieces: &pieces(&vocabulary),
            vocabulary: &vocabulary,
            model_id: &self.features.model_id,
        };
        sense::fit_and_save(cfg, &input, dir)
    }

    /// Ids and mask `[n, len]` of sequences padded to `len`.
    fn padded(&self, ids: &[&Vec<u32>], len: usize) -> Result<(Tensor, Tensor), EncoderError> {
        let mut flat_ids = Vec::with_capacity(ids.len() * len);
        let mut flat_mask = Vec::with_capacity(ids.len() * len);
        for seq in ids {
            flat_ids.extend(seq.iter().copied().chain(std::iter::repeat(self.pad_id)).take(len));
            flat_mask.extend((0..len).map(|i| u32::from(i < seq.len())));
        }
        let input = Tensor::from_vec(flat_ids, (ids.len(), len), &self.device)?;
        let mask = Tensor::from_vec(flat_mask, (ids.len(), len), &self.device)?;
        Ok((input, mask))
    }

    /// The pooled layers' token states `[n, len, hidden]`, in the configured order.
    fn layer_states(&self, input: &Tensor, mask: &Tensor) -> Result<Vec<Tensor>, EncoderError> {
        let Backbone { model, layers, positions, .. } = &self.model;
        let upto = layers.iter().copied().max().unwrap_or(0);
        let states = model.states(input, mask, upto, *positions)?;
        Ok(layers.iter().map(|&l| states[l].clone()).collect())
    }

    /// Numbers of the pooled layers, in the configured order (the last alone by default).
    fn pooled_layers(&self) -> &[usize] {
        &self.model.layers
    }

    /// One forward pass over sequences padded to the longest: `[n, dim]` sentence vectors,
    /// and on the few-sentence path through a pool that keeps its vocabulary each one's
    /// unseen share, from the same scores.
    fn forward(&self, ids: &[&Vec<u32>]) -> Result<(Tensor, Option<Vec<f32>>), EncoderError> {
        let len = ids.iter().map(|v| v.len()).max().unwrap_or(0).max(1);
        let (input, mask) = self.padded(ids, len)?;
        let states = self.layer_states(&input, &mask)?;
        // The layers attend over every token; only the pooling weighs unseen ones apart.
        let Some(pool) = &self.attention else {
            return Ok((self.sentence(&states, &mask, None, None)?, None));
        };
        let kept = pool.keep_seen(ids, &mask)?;
        let scale = pool.unseen_scale(ids, len);
        if ids.len() > PLAIN_POOL_ROWS {
            return Ok((self.sentence(&states, &kept, Some(pool), scale.as_deref())?, None));
        }
        let scores = plain_scores(pool, &states)?;
        let shares = shares_of(pool, &scores, &mask, ids)?;
        let v = self.sentence_plain(&states, &kept, pool, &scores, scale.as_deref())?;
        Ok((v, shares))
    }

    /// The shares the last `encode` made for every one of `texts`, if it made them all.
    fn remembered_shares(&self, texts: &[&str]) -> Option<Vec<f32>> {
        let last = self.last_shares.lock().ok()?;
        texts.iter().map(|t| last.get(*t).copied()).collect()
    }

    /// [`Encoder::unseen_share`] of `texts` into `out`, from the pool's weights with every
    /// token counted fully (the vectors themselves weigh unseen tokens by `unseen_weight`).
    pub fn unseen_share_into(&self, texts: &[&str], out: &mut [f32]) -> Result<(), EncoderError> {
        let no = |why: &str| EncoderError::Config(format!("no unseen share: {why}"));
        let pool = self.attention.as_ref().ok_or_else(|| {
            no("this encoder has no learned pool (set attention_pool to a fitted pool's directory)")
        })?;
        pool.vocabulary().ok_or_else(|| {
            no("its pool keeps no vocabulary, as with unseen_weight = 1; fit one with \
                unseen_weight below 1")
        })?;
        if out.len() != texts.len() {
            return Err(no(&format!("{} outputs for {} texts", out.len(), texts.len())));
        }
        if let Some(shares) = self.remembered_shares(texts) {
            out.copy_from_slice(&shares);
            return Ok(());
        }
        let ids = self.tokenize(texts)?;
        for (chunk, o) in ids.chunks(self.batch_size).zip(out.chunks_mut(self.batch_size)) {
            let batch: Vec<&Vec<u32>> = chunk.iter().collect();
            let len = batch.iter().map(|v| v.len()).max().unwrap_or(0).max(1);
            let (input, mask) = self.padded(&batch, len)?;
            let shares = self.one_thread.run(|| -> Result<Vec<f32>, EncoderError> {
                let states = self.layer_states(&input, &mask)?;
                let shares = shares_of(pool, &plain_scores(pool, &states)?, &mask, &batch)?;
                shares.ok_or_else(|| no("its pool keeps no vocabulary"))
            })?;
            o.copy_from_slice(&shares);
        }
        Ok(())
    }

    /// Whether sentence vectors are L2-normalised: as the model says, except through a gated
    /// pool, whose sum is the vote itself (normalising it would undo the adding up).
    fn normalizes(&self, pool: Option<&AttentionPool>) -> bool {
        self.normalize && !pool.is_some_and(AttentionPool::gates)
    }

    /// [`Self::sentence`] with a pool, for a few sentences: the scorer by candle, the rest
    /// on plain arrays (`attention::plain`: its ~25 small ops cost more in candle's fixed
    /// overhead than in arithmetic). The same vectors, to float rounding (tested).
    fn sentence_plain(
        &self,
        states: &[Tensor],
        mask: &Tensor,
        pool: &AttentionPool,
        scores: &[f32],
        scale: Option<&[f32]>,
    ) -> Result<Tensor, EncoderError> {
        use attention::plain;
        let (b, s) = mask.dims2()?;
        let keep: Vec<u32> = mask.flatten_all()?.to_vec1()?;
        let mut weights = pool.plain_weights(scores, &keep, s);
        for (w, f) in weights.iter_mut().zip(scale.unwrap_or_default()) {
            *w *= f;
        }
        let normalize = self.normalizes(Some(pool));
        let layers = states
            .iter()
            .zip(self.pooled_layers().iter().copied())
            .map(|(st, layer)| {
                let h = st.dim(2)?;
                let mut v: Vec<f32> = if pool.weighs(layer) {
                    plain::weighted_sum(&st.flatten_all()?.to_vec1()?, &weights, s)
                } else {
                    self.pooling.apply(st, mask)?.flatten_all()?.to_vec1()?
                };
                if normalize && states.len() > 1 {
                    plain::normalize_rows(&mut v, h);
                }
                Ok(v)
            })
            .collect::<Result<Vec<_>, EncoderError>>()?;
        let mut mixed = match (self.model.mix, layers.len()) {
            (_, 1) => layers.concat(),
            (LayerMix::Concat, _) => plain::concat_rows(&layers, b),
            _ => plain::mean_rows(&layers),
        };
        let width = mixed.len() / b.max(1);
        if normalize {
            plain::normalize_rows(&mut mixed, width);
        }
        Ok(Tensor::from_vec(mixed, (b, width), &self.device)?)
    }

    /// Sentence vectors from the pooled layers' states: each layer pooled (by `attention`
    /// when given, its token weights scored on all layers' states together and multiplied
    /// by `scale` `[b * s]` when given, else by the model's pooling), then combined and
    /// normalised. Shared by encoding and by the pool's training, so a trained pool sees
    /// exactly what it was trained on.
    fn sentence(
        &self,
        states: &[Tensor],
        mask: &Tensor,
        attention: Option<&AttentionPool>,
        scale: Option<&[f32]>,
    ) -> Result<Tensor, EncoderError> {
        let weights = attention.map(|p| p.weights(&Tensor::cat(states, 2)?, mask)).transpose()?;
        let weights = match (weights, scale) {
            (Some(w), Some(f)) => Some(w.mul(&Tensor::from_slice(f, w.dims2()?, w.device())?)?),
            (w, _) => w,
        };
        let normalize = self.normalizes(attention);
        let pooled = states
            .iter()
            .zip(self.pooled_layers().iter().copied())
            .map(|(s, layer)| {
                let p = match (&weights, attention) {
                    (Some(w), Some(pool)) if pool.weighs(layer) => attention::weighted_sum(s, w)?,
                    _ => self.pooling.apply(s, mask)?,
                };
                // With normalisation on, each layer's vector is normalised first, so layers
                // of different scale (the embedding layer's states are larger) weigh the same.
                if normalize && states.len() > 1 {
                    l2_normalize(&p)
                } else {
                    Ok(p)
                }
            })
            .collect::<Result<Vec<_>, _>>()?;
        let mixed = match (self.model.mix, pooled.as_slice()) {
            (_, [one]) => one.clone(),
            (LayerMix::Concat, _) => Tensor::cat(&pooled, 1)?,
            _ => (Tensor::stack(&pooled, 0)?.sum(0)? / pooled.len() as f64)?,
        };
        if normalize {
            l2_normalize(&mixed)
        } else {
            Ok(mixed)
        }
    }

    /// Token states of `texts` (all padded to the longest), for training a pool.
    fn token_states(&self, ids: &[Vec<u32>]) -> Result<TokenStates, EncoderError> {
        let len = ids.iter().map(Vec::len).max().unwrap_or(0).max(1);
        let refs: Vec<&Vec<u32>> = ids.iter().collect();
        let mut per_layer: Vec<Vec<Tensor>> = Vec::new();
        let mut masks = Vec::new();
        for chunk in refs.chunks(self.batch_size) {
            let (input, mask) = self.padded(chunk, len)?;
            let states = self.one_thread.run(|| self.layer_states(&input, &mask))?;
            per_layer.resize_with(states.len(), Vec::new);
            for (all, s) in per_layer.iter_mut().zip(states) {
                all.push(s);
            }
            masks.push(mask);
        }
        let layers = per_layer.iter().map(|l| Tensor::cat(l, 0)).collect::<Result<Vec<_>, _>>()?;
        Ok(TokenStates { layers, mask: Tensor::cat(&masks, 0)? })
    }

    /// Train an attention pool on `texts` -> `targets` and save it into `dir`.
    pub fn fit_attention(
        &self,
        config: &str,
        texts: &[&str],
        targets: &[f32],
        dir: &Path,
    ) -> Result<String, EncoderError> {
        let cfg = PoolConfig::parse(config)?;
        check_plain_layers(&cfg.plain_layers, self.pooled_layers())?;
        if let Some(s) = &cfg.sense {
            check_sense_layer(s.layer, self.files.bert.num_hidden_layers)?;
        }
        let width = targets.len() / texts.len().max(1);
        let y = Tensor::from_slice(targets, (texts.len(), width), &self.device)?;
        let ids = self.tokenize(texts)?;
        let states = self.token_states(&ids)?;
        let sentence =
            |s: &[Tensor], m: &Tensor, p: &AttentionPool| self.sentence(s, m, Some(p), None);
        let (pool, report) = crate::threads::limited(cfg.train.threads, || {
            attention::fit(&cfg, &states, &y, &sentence, &self.device)
        })?;
        let pool = if cfg.unseen_weight < 1.0 { pool.with_vocabulary(&ids) } else { pool };
        // Before the pool's description, whose presence marks the directory complete.
        let sense = cfg.sense.as_ref().map(|s| self.fit_sense(s, texts, dir)).transpose()?;
        let mut json =
            serde_json::to_value(&report).map_err(|e| EncoderError::Config(e.to_string()))?;
        attention::save(&pool, &cfg, &self.features, json.clone(), dir)?;
        if let Some(s) = sense {
            json["sense"] = serde_json::json!(s);
        }
        Ok(json.to_string())
    }

    /// Fine-tune the top blocks on `texts` -> `targets` through this encoder's pooling and
    /// save the tuned model directory into `dir`.
    pub fn fit_tuned(
        &self,
        config: &str,
        texts: &[&str],
        targets: &[f32],
        dir: &Path,
    ) -> Result<String, EncoderError> {
        if self.attention.is_some() {
            return Err(EncoderError::Config(
                "fine-tune an encoder opened without attention_pool: a pool scores the tuned \
                 encoder's token states, so it is fitted afterwards"
                    .into(),
            ));
        }
        let cfg = TuneConfig::parse(config)?;
        let width = targets.len() / texts.len().max(1);
        let y = Tensor::from_slice(targets, (texts.len(), width), &self.device)?;
        let ids = self.tokenize(texts)?;
        let len = ids.iter().map(Vec::len).max().unwrap_or(0).max(1);
        let (ids, mask) = self.padded(&ids.iter().collect::<Vec<_>>(), len)?;
        let weights = self.files.dir.join(files::WEIGHTS);
        let tensors = candle_core::safetensors::load(&weights, &self.device)
            .map_err(|e| EncoderError::Corrupt { path: weights.clone(), msg: e.to_string() })?
            .into_iter()
            .map(|(k, t)| Ok((k, t.to_dtype(DType::F32)?)))
            .collect::<Result<_, EncoderError>>()?;
        let input = TuneInput {
            tensors: &tensors,
            bert: &self.files.bert,
            ids,
            mask,
            layers: self.pooled_layers().to_vec(),
        };
        let sentence = |s: &[Tensor], m: &Tensor| self.sentence(s, m, None, None);
        let (tuned, report) = crate::threads::limited(cfg.train.threads, || {
            tune::fit(&cfg, &input, &y, &sentence, &self.device)
        })?;
        let json =
            serde_json::to_value(&report).map_err(|e| EncoderError::Config(e.to_string()))?;
        tune::save(&self.files, &self.features.model_id, &tuned, &cfg, json.clone(), dir)?;
        Ok(json.to_string())
    }

    /// The longest sequence this encoder keeps, in tokens.
    pub fn max_seq_length(&self) -> usize {
        self.max_seq_length
    }
}

/// A pool's `plain_layers` must name pooled layers and leave it at least one to weigh.
fn check_plain_layers(plain: &[usize], pooled: &[usize]) -> Result<(), EncoderError> {
    if let Some(l) = plain.iter().find(|l| !pooled.contains(l)) {
        return Err(EncoderError::Config(format!(
            "attention pool: plain_layers names layer {l}, which the encoder does not pool \
             (it pools {pooled:?}): name layers from the encoder's `layers`"
        )));
    }
    if pooled.iter().all(|l| plain.contains(l)) {
        return Err(EncoderError::Config(format!(
            "attention pool: plain_layers {plain:?} leaves the pool no layer to weigh: drop \
             the attention pool, or keep a layer out of plain_layers"
        )));
    }
    Ok(())
}

/// A sense table compares the states after an encoder layer this model has.
fn check_sense_layer(layer: usize, depth: usize) -> Result<(), EncoderError> {
    if layer == 0 || layer > depth {
        return Err(EncoderError::Config(format!(
            "sense: layer {layer} is not one of the model's encoder layers 1..={depth}"
        )));
    }
    Ok(())
}

/// The `whole_words` rule's version, in the embedding key.
const WHOLE_WORDS_RULE: u32 = 1;

/// `pieces[id]`: token `id` continues a word (WordPiece's "##" tokens).
fn pieces(vocabulary: &HashMap<String, u32>) -> Vec<bool> {
    let mut out = vec![false; vocabulary.values().max().map_or(0, |m| *m as usize + 1)];
    for (tok, &id) in vocabulary {
        out[id as usize] = tok.starts_with("##");
    }
    out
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
    let depth = files.bert.num_hidden_layers;
    let layers = cfg.layers.clone().unwrap_or_else(|| vec![depth]);
    if let Some(bad) = layers.iter().find(|&&l| l > depth) {
        return Err(EncoderError::Config(format!(
            "layers: {bad} is past the model's {depth} layers (0 = embeddings, {depth} = last)"
        )));
    }
    let model = LayeredBert::load(vb, &files.bert).map_err(wrong)?;
    Ok(Backbone {
        model,
        layers,
        mix: cfg.layer_mix.unwrap_or_default(),
        positions: cfg.positions.unwrap_or(true),
    })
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

    fn fit_pool(
        &mut self,
        config: &str,
        texts: &[&str],
        targets: &[f32],
        dir: &str,
    ) -> Result<String, PluginError> {
        Ok(self.fit_attention(config, texts, targets, Path::new(dir))?)
    }

    fn fit_model(
        &mut self,
        config: &str,
        texts: &[&str],
        targets: &[f32],
        dir: &str,
    ) -> Result<String, PluginError> {
        Ok(self.fit_tuned(config, texts, targets, Path::new(dir))?)
    }

    fn unseen_share(&mut self, texts: &[&str], out: &mut [f32]) -> Result<(), PluginError> {
        Ok(self.unseen_share_into(texts, out)?)
    }

    fn set_aside(&mut self, texts: &[&str]) -> Result<Vec<Vec<String>>, PluginError> {
        Ok(self.set_aside_words(texts)?)
    }

    fn read_words(&mut self, texts: &[&str]) -> Result<Vec<Vec<String>>, PluginError> {
        Ok(self.words_read(texts)?)
    }
}

/// The pool's token scores `[b * len]` over the pooled layers' states.
fn plain_scores(pool: &AttentionPool, states: &[Tensor]) -> Result<Vec<f32>, EncoderError> {
    Ok(pool.scores(&Tensor::cat(states, 2)?)?.flatten_all()?.to_vec1()?)
}

/// Each sentence's unseen share: the pool's weights from `scores` with every token of `mask`
/// counted fully, and the part of them on tokens it counts as unseen; `None` when the pool
/// keeps no vocabulary.
fn shares_of(
    pool: &AttentionPool,
    scores: &[f32],
    mask: &Tensor,
    ids: &[&Vec<u32>],
) -> Result<Option<Vec<f32>>, EncoderError> {
    let len = mask.dims2()?.1;
    let Some(seen) = pool.seen_mask(ids, len) else { return Ok(None) };
    let keep: Vec<u32> = mask.flatten_all()?.to_vec1()?;
    let weights = pool.plain_weights(scores, &keep, len);
    Ok(Some(attention::plain::unseen_shares(&weights, &seen, len)))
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
        let mut shares = HashMap::new();
        for chunk in order.chunks(self.batch_size) {
            let batch: Vec<&Vec<u32>> = chunk.iter().map(|&i| &ids[i]).collect();
            let tokens = batch.len() * batch.iter().map(|v| v.len()).max().unwrap_or(0);
            let run = || {
                let (t, shares) = self.forward(&batch)?;
                Ok::<_, EncoderError>((t.to_vec2::<f32>()?, shares))
            };
            let (rows, made) = if self.always_one_thread || tokens <= SINGLE_THREAD_TOKENS {
                self.one_thread.run(run)
            } else {
                run()
            }?;
            for (&i, row) in chunk.iter().zip(rows) {
                out[i * self.dim..(i + 1) * self.dim].copy_from_slice(&row);
            }
            for (&i, share) in chunk.iter().zip(made.unwrap_or_default()) {
                shares.insert(texts[i].to_string(), share);
            }
        }
        if let Ok(mut last) = self.last_shares.lock() {
            *last = shares;
        }
        Ok(())
    }
}
