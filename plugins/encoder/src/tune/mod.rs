//! Fine-tuning the encoder's top transformer blocks on the goal objective: the states below
//! the tuned blocks are computed once (those weights stay frozen), then shuffled
//! minibatches run the tuned blocks -> the encoder's own pooling -> a goal decoder, MSE on
//! the goals, AdamW on the blocks (a small rate) and on the decoder (its own rate). The
//! result is saved as a complete model directory ([`save`]) that the encoder loads like any
//! other, so every later vector (probe, policy, console) comes from the tuned weights.

mod file;

use std::collections::{BTreeMap, HashMap};

use crate::bert_config::BertConfig;
use candle_core::{Device, Tensor};
use candle_nn::{AdamW, Optimizer, ParamsAdamW, VarMap};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::error::EncoderError;
use crate::joint::{self, JointCurve};
use crate::layered::LayeredBert;
use crate::probe_net::net::Mlp;

pub use file::{save, TUNING};
pub use murmur_encoder_config::TuneConfig;

/// Rows per forward pass when computing the frozen states.
const FROZEN_BATCH: usize = 64;

/// What fine-tuning works on.
pub struct TuneInput<'a> {
    /// The model's weights by their file names (f32).
    pub tensors: &'a HashMap<String, Tensor>,
    /// Its architecture.
    pub bert: &'a BertConfig,
    /// Token ids `[n, len]` of the training sentences, padded.
    pub ids: Tensor,
    /// Which positions are tokens `[n, len]`.
    pub mask: Tensor,
    /// The layers the encoder pools, in its order (0 = embeddings, depth = last).
    pub layers: Vec<usize>,
}

/// Sentence vectors from (per-layer token states, mask), exactly as the encoder makes them.
pub type SentenceFn<'a> = dyn Fn(&[Tensor], &Tensor) -> Result<Tensor, EncoderError> + 'a;

/// What training reports.
#[derive(Debug, Serialize)]
pub struct TuneReport {
    /// Sentences trained on.
    pub rows: usize,
    /// Blocks trained (the top ones).
    pub tuned_blocks: Vec<usize>,
    /// The loss curve and final error.
    #[serde(flatten)]
    pub curve: JointCurve,
    /// Wall time, seconds.
    pub seconds: f64,
}

/// The states the tuned blocks never change, `[n, len, hidden]` by layer index: the input
/// of the first tuned block and every pooled layer below it.
fn frozen_states(
    model: &LayeredBert,
    input: &TuneInput<'_>,
    first: usize,
) -> Result<BTreeMap<usize, Tensor>, EncoderError> {
    let n = input.ids.dims2()?.0;
    let keep: Vec<usize> =
        input.layers.iter().copied().filter(|&l| l < first).chain([first]).collect();
    let mut parts: BTreeMap<usize, Vec<Tensor>> = BTreeMap::new();
    for start in (0..n).step_by(FROZEN_BATCH) {
        let rows = FROZEN_BATCH.min(n - start);
        let ids = input.ids.narrow(0, start, rows)?;
        let mask = input.mask.narrow(0, start, rows)?;
        let states = model.states(&ids, &mask, first, true)?;
        for &l in &keep {
            parts.entry(l).or_default().push(states[l].clone());
        }
    }
    parts.into_iter().map(|(l, v)| Ok((l, Tensor::cat(&v, 0)?))).collect()
}

/// Fine-tune on `input` -> `y` `[n, out]`; returns every weight of the model (the tuned
/// blocks replaced) under the file's names, and the report.
pub fn fit(
    cfg: &TuneConfig,
    input: &TuneInput<'_>,
    y: &Tensor,
    sentence: &SentenceFn<'_>,
    dev: &Device,
) -> Result<(HashMap<String, Tensor>, TuneReport), EncoderError> {
    let started = std::time::Instant::now();
    let depth = input.bert.num_hidden_layers;
    let top = input.layers.iter().copied().max().unwrap_or(depth);
    let first = depth.saturating_sub(cfg.top_layers);
    if top <= first {
        return Err(EncoderError::Config(format!(
            "fine-tuning: the encoder pools layers {:?}, all below the tuned blocks (layers {}..={depth}); \
             pool a tuned layer or raise top_layers",
            input.layers,
            first + 1
        )));
    }
    let varmap = VarMap::new();
    let model = LayeredBert::load_tunable(input.tensors, input.bert, first, &varmap, dev)?;
    let frozen = frozen_states(&model, input, first)?;
    let t = &cfg.train;
    let (n, out_dim) = y.dims2()?;
    // Each minibatch is cut to its own longest sentence: padding costs a full block pass.
    let lens: Vec<usize> =
        input.mask.sum(1)?.to_vec1::<u32>()?.into_iter().map(|l| l as usize).collect();
    let batch = |idx: &Tensor| -> Result<(Vec<Tensor>, Tensor), EncoderError> {
        let rows = idx.to_vec1::<u32>()?;
        let len = rows.iter().map(|&r| lens[r as usize]).max().unwrap_or(1).max(1);
        let cut = |t: &Tensor| -> Result<Tensor, EncoderError> {
            Ok(t.index_select(idx, 0)?.narrow(1, 0, len)?)
        };
        let mask = cut(&input.mask)?;
        let x = cut(&frozen[&first])?;
        let tuned = model.run_blocks(&x, &mask, first, top)?;
        let states = input
            .layers
            .iter()
            .map(|&l| match frozen.get(&l).filter(|_| l <= first) {
                Some(s) => cut(s),
                None => Ok(tuned[l - first - 1].clone()),
            })
            .collect::<Result<Vec<_>, EncoderError>>()?;
        Ok((states, mask))
    };
    let mut rng = ChaCha8Rng::seed_from_u64(t.seed);
    let probe_row = Tensor::new(&[0u32], dev)?;
    let (s0, m0) = batch(&probe_row)?;
    let width = sentence(&s0, &m0)?.dims2()?.1;
    let decoder = Mlp::init(t, width, out_dim, &mut rng, dev)?;
    let adamw = |vars, lr| {
        AdamW::new(vars, ParamsAdamW { lr, weight_decay: t.weight_decay, ..Default::default() })
    };
    let mut enc_opt = adamw(varmap.all_vars(), cfg.lr)?;
    let mut dec_opt = adamw(decoder.vars(), t.lr)?;
    let predict = |idx: &Tensor, _training: bool| {
        let (states, mask) = batch(idx)?;
        decoder.forward(&sentence(&states, &mask)?)
    };
    let mut update = |loss: &Tensor| -> Result<(), EncoderError> {
        let grads = loss.backward()?;
        enc_opt.step(&grads)?;
        Ok(dec_opt.step(&grads)?)
    };
    let what = ("fine-tuning", "lower lr or train.lr");
    let curve = joint::train(t, y, &mut rng, what, &predict, &mut update)?;
    let mut report =
        TuneReport { rows: n, tuned_blocks: (first..depth).collect(), curve, seconds: 0.0 };
    let mut tuned = input.tensors.clone();
    let vars = varmap.data().lock().map_err(|_| EncoderError::Config("varmap poisoned".into()))?;
    for (name, var) in vars.iter() {
        tuned.insert(name.clone(), var.as_tensor().detach());
    }
    report.seconds = started.elapsed().as_secs_f64();
    Ok((tuned, report))
}
