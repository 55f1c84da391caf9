//! The representation stage's configuration: which encoder settings make the vectors, which
//! augmentation the fitted parts see, which post-processing is fitted, and what the stage
//! outputs. TOML, every key optional (the default is the plain encoder vector).

use std::path::{Path, PathBuf};

use murmur_encoder_config::{
    to_toml, EncoderConfig, LayerMix, PoolConfig, Pooling, ProbeConfig, SenseConfig, TuneConfig,
};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::augment::Augment;
use super::post::PostConfig;
use super::second_reading::SenseSettings;
use super::RepresentationError;
use crate::embedding::{EmbedError, Embedder, EmbedderOptions};
use crate::probe::{ProbeSettings, DEFAULT_EPOCHS, DEFAULT_LR, DEFAULT_SEEDS};

/// The encoder plugin settings that change the vectors (passed to the `bert` plugin).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EncoderSettings {
    /// `mean`, `cls`, `max` or `mean_sqrt_len` (default: the model's own, MiniLM: mean).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pooling: Option<Pooling>,
    /// Layers to pool: 0 = the input token embeddings, N = after encoder layer N (default:
    /// the last).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub layers: Option<Vec<usize>>,
    /// `mean` or `concat` for several layers.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub layer_mix: Option<LayerMix>,
    /// `false`: layer 0 without the position embeddings, so a word's token state is the same
    /// wherever it stands (only with `layers = [0]`; default: BERT's own, with positions).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub positions: Option<bool>,
    /// Learn an attention pooling over these layers' token states (jointly with a goal
    /// decoder, on the training catalogue and its augmentation) instead of `pooling`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub attention: Option<AttentionSettings>,
    /// Fine-tune the encoder's top blocks on the goal objective first (through these
    /// layers' pooling); an attention pool is then fitted on the tuned encoder.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tune: Option<TuneSettings>,
}

/// Fine-tuning the encoder's top transformer blocks jointly with a goal decoder.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TuneSettings {
    /// Blocks trained, counted from the top.
    #[serde(default = "tune_top_layers")]
    pub top_layers: usize,
    /// AdamW learning rate of the encoder's weights.
    #[serde(default = "tune_lr")]
    pub lr: f64,
    /// AdamW learning rate of the decoder trained with them.
    #[serde(default = "attention_lr")]
    pub decoder_lr: f64,
    /// Passes over the training sentences.
    #[serde(default = "tune_epochs")]
    pub epochs: usize,
    /// Seeds the decoder's initial weights and the shuffling.
    #[serde(default)]
    pub seed: u64,
}

fn tune_top_layers() -> usize {
    1
}
fn tune_lr() -> f64 {
    3e-5
}
fn tune_epochs() -> usize {
    5
}

impl TuneSettings {
    /// The plugin's `fit_model` TOML.
    pub fn to_plugin_toml(&self) -> String {
        let train = ProbeConfig {
            lr: self.decoder_lr,
            epochs: self.epochs,
            seed: self.seed,
            ..Default::default()
        };
        to_toml(&TuneConfig { top_layers: self.top_layers, lr: self.lr, train })
    }

    fn check(&self) -> Result<(), RepresentationError> {
        let positive = |x: f64| x.is_finite() && x > 0.0;
        if self.top_layers == 0
            || self.epochs == 0
            || !positive(self.lr)
            || !positive(self.decoder_lr)
        {
            return Err(RepresentationError::Config(
                "encoder.tune: top_layers and epochs must be at least 1, lr and decoder_lr positive"
                    .into(),
            ));
        }
        Ok(())
    }
}

/// The learned attention pooling: the token-scoring network and its joint training.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AttentionSettings {
    /// Hidden width of the token-scoring network.
    #[serde(default = "attention_hidden")]
    pub hidden: usize,
    /// AdamW learning rate of the joint training.
    #[serde(default = "attention_lr")]
    pub lr: f64,
    /// Passes over the training sentences.
    #[serde(default = "attention_epochs")]
    pub epochs: usize,
    /// Seeds the initial weights and the shuffling.
    #[serde(default)]
    pub seed: u64,
    /// Share of plain mean pooling kept in every token weight (0 = pure attention, the
    /// default; 1 = mean pooling).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub mean_share: f64,
    /// Pooled layers (from `encoder.layers`) left to plain mean pooling; the others get
    /// the learned weights (default: none left out).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub plain_layers: Vec<usize>,
    /// Share of each training sentence's tokens hidden at every update (word dropout,
    /// 0..=0.9; default 0).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub token_dropout: f64,
    /// Gate each token by its own sigmoid and sum the gated states, unnormalised, instead
    /// of a softmax-weighted mean (default false): with a linear decoder (`blocks = 0`
    /// here and in `[decoder]`) every word casts its own vote, so votes of words never
    /// seen together still add up.
    #[serde(default, skip_serializing_if = "is_false")]
    pub gate: bool,
    /// Weight, 0..=1, of a token in none of the sentences the pool is fitted on: 1 reads
    /// it like the others (the default), 0 leaves it out of the sentence vector, so a new
    /// sentence is read by the words the catalogue taught; between 0 and 1 (with `gate`)
    /// its gate is scaled.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub unseen_weight: f64,
    /// `true` (with `unseen_weight` below 1): a word in none of the fitted sentences is read
    /// through the fitted words by its spelling: a closed compound of two as both
    /// ("northeast" as "north" "east"), else a word beginning with one (at least 3 letters
    /// and half the word) as it, so "northern" counts as "north" (default false).
    /// It changes how sentences are read, not how the pool is fitted, so the same fitted
    /// pool serves both settings.
    #[serde(default, skip_serializing_if = "is_false")]
    pub stems: bool,
    /// `true` (with `unseen_weight` below 1): a word the tokenizer splits into pieces (not a
    /// word it knows) that is one edit from exactly one fitted word of at least 4 letters is
    /// read as that word, so "rigth" counts as "right" (default false); with `stems` too,
    /// also a word the stems read ("norhteast" as "northeast"). Like `stems`, it changes
    /// how sentences are read, not the pool's fit.
    #[serde(default, skip_serializing_if = "is_false")]
    pub typos: bool,
    /// `true` (with `unseen_weight` below 1): a single letter no fitted sentence has is read
    /// as the word the fitted sentences abbreviate with it, learned from same-goal pairs
    /// such as "NE corner" and "north east corner" (`initials`), so "N wall" counts as
    /// "north wall" (default false). Like `stems`, it changes how sentences are read, not
    /// the pool's fit: the table is written beside the pool.
    #[serde(default, skip_serializing_if = "is_false")]
    pub initials: bool,
    /// `true` (with `unseen_weight` below 1): a word piece ("##r") counts as seen only inside
    /// a word whose first token the pool saw, so a piece a fitted compound taught ("left
    /// ##lowe ##r") casts no vote inside a word no fitted sentence has ("ctr" as "ct ##r";
    /// `whole_words`; default false). It changes how sentences are read, not the pool's fit.
    #[serde(default, skip_serializing_if = "is_false")]
    pub whole_words: bool,
    /// Blocks of the decoder trained jointly with the pool (default: the probe's 3;
    /// 0 = a linear readout).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub blocks: Option<usize>,
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

fn is_one(x: &f64) -> bool {
    *x == 1.0
}

fn is_false(x: &bool) -> bool {
    !*x
}

fn attention_hidden() -> usize {
    128
}
fn attention_lr() -> f64 {
    1e-3
}
fn attention_epochs() -> usize {
    40
}

impl AttentionSettings {
    /// The plugin's `fit_pool` TOML, with the sense table `sense` fitted beside the pool.
    pub fn to_plugin_toml(&self, sense: Option<SenseConfig>) -> String {
        let train = ProbeConfig {
            lr: self.lr,
            epochs: self.epochs,
            seed: self.seed,
            blocks: self.blocks.unwrap_or(ProbeConfig::default().blocks),
            ..Default::default()
        };
        let pool = PoolConfig {
            hidden: self.hidden,
            mean_share: self.mean_share,
            plain_layers: self.plain_layers.clone(),
            token_dropout: self.token_dropout,
            gate: self.gate,
            unseen_weight: self.unseen_weight,
            sense,
            train,
        };
        pool.fit_toml()
    }

    /// Check ranges, and that `plain_layers` names layers of `layers` (the encoder's) and
    /// leaves the pool at least one.
    fn check(&self, layers: Option<&[usize]>) -> Result<(), RepresentationError> {
        if !self.plain_layers.is_empty() {
            let pooled = layers.unwrap_or_default();
            if self.plain_layers.iter().any(|l| !pooled.contains(l))
                || pooled.iter().all(|l| self.plain_layers.contains(l))
            {
                return Err(RepresentationError::Config(format!(
                    "encoder.attention.plain_layers = {:?} must name some, not all, of \
                     encoder.layers ({pooled:?})",
                    self.plain_layers
                )));
            }
        }
        if !(0.0..=0.9).contains(&self.token_dropout) {
            return Err(RepresentationError::Config(format!(
                "encoder.attention.token_dropout must be within 0..=0.9, got {}",
                self.token_dropout
            )));
        }
        if self.hidden == 0 || self.epochs == 0 || !(self.lr.is_finite() && self.lr > 0.0) {
            return Err(RepresentationError::Config(
                "encoder.attention: hidden and epochs must be at least 1 and lr positive".into(),
            ));
        }
        if !(0.0..=1.0).contains(&self.mean_share) {
            return Err(RepresentationError::Config(format!(
                "encoder.attention.mean_share must be within 0..=1, got {}",
                self.mean_share
            )));
        }
        if self.gate && self.mean_share > 0.0 {
            return Err(RepresentationError::Config(
                "encoder.attention: gate = true has no softmax for mean_share to mix into; \
                 set one of them"
                    .into(),
            ));
        }
        let readings = [
            ("stems", self.stems),
            ("typos", self.typos),
            ("initials", self.initials),
            ("whole_words", self.whole_words),
        ];
        for (key, on) in readings {
            if on && self.unseen_weight >= 1.0 {
                return Err(RepresentationError::Config(format!(
                    "encoder.attention.{key} = true reads unseen words through the pool's \
                     vocabulary, which only a pool with unseen_weight below 1 keeps; set \
                     unseen_weight (0 leaves the words it cannot read out)"
                )));
            }
        }
        let w = self.unseen_weight;
        if !(0.0..=1.0).contains(&w) || (!self.gate && w > 0.0 && w < 1.0) {
            return Err(RepresentationError::Config(format!(
                "encoder.attention.unseen_weight = {w} must be within 0..=1, and strictly \
                 between only with gate = true (it scales a gate); 0 leaves unseen words out"
            )));
        }
        Ok(())
    }
}

impl EncoderSettings {
    /// The plugin's TOML, with the fitted attention pool in `pool` when there is one.
    pub fn to_plugin_toml(&self, pool: Option<&Path>) -> String {
        self.plugin_toml(pool, None)
    }

    /// [`Self::to_plugin_toml`] for the encoder that re-reads flagged sentences with the
    /// pool's sense table (`[sense]`).
    pub fn to_reader_toml(&self, pool: &Path) -> String {
        self.plugin_toml(Some(pool), Some(true))
    }

    fn plugin_toml(&self, pool: Option<&Path>, sense: Option<bool>) -> String {
        let s = EncoderConfig {
            pooling: self.pooling,
            layers: self.layers.clone(),
            layer_mix: self.layer_mix,
            positions: self.positions,
            attention_pool: pool.map(|p| p.display().to_string()),
            // Both read through the fitted pool's vocabulary, so only once there is one.
            stems: self.reads(pool, |a| a.stems),
            typos: self.reads(pool, |a| a.typos),
            initials: self.reads(pool, |a| a.initials),
            whole_words: self.reads(pool, |a| a.whole_words),
            sense,
            ..Default::default()
        };
        to_toml(&s)
    }

    /// `Some(true)` when `pool` is fitted and the attention settings turn `on` a reading.
    fn reads(&self, pool: Option<&Path>, on: impl Fn(&AttentionSettings) -> bool) -> Option<bool> {
        (pool.is_some() && self.attention.as_ref().is_some_and(on)).then_some(true)
    }
}

/// Which augmented sentences the fitted parts (post-processing, decoder) also see.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AugmentConfig {
    /// Kinds: `location`, `prefixed_location`, `drop_word`, `swap_words`, `recombine`,
    /// `spellings`.
    #[serde(default)]
    pub kinds: Vec<Augment>,
    /// Keep this fraction of the generated sentences (by a hash of the text), 0..=1.
    #[serde(default = "one")]
    pub fraction: f64,
}

impl Default for AugmentConfig {
    fn default() -> Self {
        Self { kinds: Vec::new(), fraction: 1.0 }
    }
}

fn one() -> f64 {
    1.0
}

/// What the stage hands to the policy.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Output {
    /// The (post-processed) sentence vector.
    #[default]
    Vector,
    /// The goal decoder ensemble's estimate: `[north_m, east_m, spread_m]`.
    Goal,
}

/// The goal decoder trained when `output = "goal"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DecoderConfig {
    /// AdamW learning rate.
    #[serde(default = "default_lr")]
    pub lr: f64,
    /// Epochs.
    #[serde(default = "default_epochs")]
    pub epochs: usize,
    /// Ensemble members (seeds 0..N).
    #[serde(default = "default_seeds")]
    pub seeds: usize,
    /// Hidden blocks (default: the probe's 3; 0 = a linear readout, for a gated pool's
    /// summed votes). Also the shape `murmur probe --variants` validates with.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub blocks: Option<usize>,
    /// Clamp each member's goal to the box of its training goals (default false): never
    /// farther from a goal inside that box (docs/research/language.md).
    #[serde(default, skip_serializing_if = "is_false")]
    pub bounded: bool,
}

impl Default for DecoderConfig {
    fn default() -> Self {
        Self {
            lr: DEFAULT_LR,
            epochs: DEFAULT_EPOCHS,
            seeds: DEFAULT_SEEDS,
            blocks: None,
            bounded: false,
        }
    }
}

impl DecoderConfig {
    /// The probe settings its ensemble members are trained with.
    pub fn probe_settings(&self) -> ProbeSettings {
        ProbeSettings {
            lr: self.lr,
            epochs: self.epochs,
            blocks: self.blocks,
            bounded: self.bounded,
            ..Default::default()
        }
    }
}

fn default_lr() -> f64 {
    DEFAULT_LR
}
fn default_epochs() -> usize {
    DEFAULT_EPOCHS
}
fn default_seeds() -> usize {
    DEFAULT_SEEDS
}

/// The whole stage's settings.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RepresentationConfig {
    /// Encoder plugin settings.
    #[serde(default)]
    pub encoder: EncoderSettings,
    /// Training-catalogue augmentation for the fitted parts.
    #[serde(default)]
    pub augment: AugmentConfig,
    /// Post-processing fitted on the training vectors.
    #[serde(default)]
    pub post: PostConfig,
    /// `vector` (default) or `goal`.
    #[serde(default)]
    pub output: Output,
    /// The goal decoder (used when `output = "goal"`).
    #[serde(default)]
    pub decoder: DecoderConfig,
    /// Calibrate the confidence flag when the stage is fitted (`output = "goal"` only).
    /// Unset, it is not serialised: stages fitted before it existed keep their keys.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub flags: Option<FlagsConfig>,
    /// Re-read flagged sentences without the location words used in a sense the catalogue
    /// never shows (`representation::sense`). Unset, it is not serialised, like `flags`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sense: Option<SenseSettings>,
}

/// How the stage chooses its own flag threshold: validation folds of the training catalogue
/// (the templates merged into `folds` folds, and the location phrases), each decoded by an
/// ensemble like the stage's (its decoder settings and seeds) fitted without the fold; the
/// threshold is the spread that best separates decodes more than 0.5 m off from the rest
/// (docs/language.md, "Confidence: when the console asks").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FlagsConfig {
    /// Folds per family (templates, location phrases), at least 2.
    #[serde(default = "three")]
    pub folds: usize,
}

fn three() -> usize {
    3
}

impl FlagsConfig {
    fn check(&self, output: Output, seeds: usize) -> Result<(), RepresentationError> {
        let bad = |m: &str| Err(RepresentationError::Config(format!("flags: {m}")));
        if output != Output::Goal {
            return bad("only a stage with output = \"goal\" has a spread to flag; drop [flags]");
        }
        if seeds < 2 {
            return bad("the flag is the decoders' spread: set decoder.seeds to 2 or more");
        }
        if self.folds < 2 {
            return bad("folds must be at least 2 (each fold trains on the others)");
        }
        Ok(())
    }
}

impl RepresentationConfig {
    /// Whether its pool keeps the vocabulary it was fitted on (`unseen_weight` below 1), so
    /// the encoder reports each sentence's unseen share and flags can use it.
    pub fn reports_unseen(&self) -> bool {
        self.encoder.attention.as_ref().is_some_and(|a| a.unseen_weight < 1.0)
    }

    /// Each text's unseen share through `embedder` (opened with this stage's pool) when the
    /// pool [reports one](Self::reports_unseen); `None` otherwise.
    pub fn unseen_shares(
        &self,
        embedder: &mut Embedder,
        texts: &[&str],
    ) -> Result<Option<Vec<f64>>, EmbedError> {
        if !self.reports_unseen() {
            return Ok(None);
        }
        embedder.unseen_share(texts).map(Some)
    }

    /// Parse TOML (empty = defaults) and check ranges.
    pub fn parse(text: &str) -> Result<Self, RepresentationError> {
        let c: Self =
            toml::from_str(text).map_err(|e| RepresentationError::Config(e.to_string()))?;
        c.check()?;
        Ok(c)
    }

    /// Check ranges.
    pub fn check(&self) -> Result<(), RepresentationError> {
        self.post.check()?;
        if self.encoder.positions == Some(false) && self.encoder.layers.as_deref() != Some(&[0]) {
            return Err(RepresentationError::Config(
                "encoder.positions = false needs encoder.layers = [0] (the encoder layers need positions)"
                    .into(),
            ));
        }
        if let Some(a) = &self.encoder.attention {
            a.check(self.encoder.layers.as_deref())?;
        }
        if let Some(t) = &self.encoder.tune {
            t.check()?;
        }
        if !(self.augment.fraction > 0.0 && self.augment.fraction <= 1.0) {
            return Err(RepresentationError::Config(format!(
                "augment.fraction = {} must be in (0, 1]",
                self.augment.fraction
            )));
        }
        if self.decoder.seeds == 0
            || self.decoder.epochs == 0
            || self.decoder.lr.is_nan()
            || self.decoder.lr <= 0.0
        {
            return Err(RepresentationError::Config(
                "decoder: seeds and epochs must be at least 1 and lr positive".into(),
            ));
        }
        if let Some(f) = &self.flags {
            f.check(self.output, self.decoder.seeds)?;
        }
        if let Some(s) = &self.sense {
            s.check(self.encoder.attention.is_some(), self.flags.is_some())?;
        }
        Ok(())
    }

    /// How to open the embedder this stage reads: before a pool is fitted (or without
    /// attention) `pool` is `None`; with it, the fitted pool's directory.
    pub fn embedder_options(
        &self,
        model_dir: Option<PathBuf>,
        pool: Option<&Path>,
    ) -> EmbedderOptions {
        EmbedderOptions {
            model_dir,
            encoder_config: self.encoder.to_plugin_toml(pool),
            ..Default::default()
        }
    }

    /// A hash of the settings (with the encoder's embedding key and the catalogue it is
    /// fitted on): what a probe dir or policy checkpoint can be keyed by.
    pub fn key(&self, embedding_key: &str, catalogue: &str) -> String {
        let json = serde_json::to_string(self).unwrap_or_default();
        let h = Sha256::digest(format!("{embedding_key}\n{catalogue}\n{json}"));
        h.iter().map(|b| format!("{b:02x}")).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_every_key_and_refuses_unknown_ones() {
        let c = RepresentationConfig::parse(
            "output = \"goal\"\n[encoder]\nlayers = [0]\n[augment]\nkinds = [\"location\", \"drop_word\"]\nfraction = 0.5\n\
             [post]\ncenter = true\nwhiten = true\nshrinkage = 0.2\nremove_within_goal = 4\n[decoder]\nlr = 1e-3\nepochs = 9\nseeds = 2\n",
        )
        .unwrap();
        assert_eq!(c.output, Output::Goal);
        assert_eq!(c.encoder.to_plugin_toml(None).trim(), "layers = [0]");
        assert_eq!(c.augment.kinds, vec![Augment::Location, Augment::DropWord]);
        assert_eq!(c.post.remove_within_goal, 4);
        assert_eq!(c.decoder.seeds, 2);
        assert_eq!(RepresentationConfig::parse("").unwrap(), RepresentationConfig::default());
        for bad in [
            "colour = 1",
            "[post]\nwhitening = true",
            "[augment]\nkinds = [\"shout\"]",
            "[augment]\nfraction = 0",
            "[post]\nshrinkage = -1",
            "[encoder.attention]\nepochs = 0",
            "[encoder.attention]\nheads = 2",
            "[encoder.attention]\nmean_share = 1.5",
            "[encoder.attention]\ntoken_dropout = 0.95",
            "[encoder.attention]\ngate = true\nmean_share = 0.5",
            "[encoder.attention]\nunseen_weight = 1.5",
            "[encoder.attention]\nunseen_weight = 0.5",
            "[encoder.attention]\nstems = true",
            "[encoder.attention]\nunseen_weight = 1\nstems = true",
            "[encoder.attention]\ntypos = true",
            "[encoder.attention]\ninitials = true",
            "[encoder.attention]\nwhole_words = true",
            "[encoder.attention]\nplain_layers = [0]",
            "[encoder]\nlayers = [0, 6]\n[encoder.attention]\nplain_layers = [3]",
            "[encoder]\nlayers = [0, 6]\n[encoder.attention]\nplain_layers = [6, 0]",
            "[flags]\nfolds = 3",
            "output = \"goal\"\n[flags]\nfolds = 1",
            "[encoder]\npositions = false",
            "[encoder]\nlayers = [0, 6]\npositions = false",
            "output = \"goal\"\n[flags]\nfold = 3",
            "output = \"goal\"\n[decoder]\nseeds = 1\n[flags]\n",
        ] {
            let e = RepresentationConfig::parse(bad).unwrap_err().to_string();
            assert!(e.starts_with("representation:"), "{bad}: {e}");
        }
    }

    #[test]
    fn attention_stays_on_this_side_and_the_pool_goes_to_the_plugin() {
        let c = RepresentationConfig::parse(
            "[encoder]\nlayers = [0, 6]\nlayer_mix = \"concat\"\n[encoder.attention]\nepochs = 5\n",
        )
        .unwrap();
        let a = c.encoder.attention.as_ref().unwrap();
        assert_eq!((a.hidden, a.epochs, a.seed), (128, 5, 0));
        let plain = c.encoder.to_plugin_toml(None);
        assert!(!plain.contains("attention"), "{plain}");
        let pooled = c.encoder.to_plugin_toml(Some(Path::new("/x/pool")));
        assert!(pooled.contains("attention_pool = \"/x/pool\""), "{pooled}");
        // What the plugin reads from the message (its own parser and checks).
        let sent = |c: &RepresentationConfig| {
            let a = c.encoder.attention.as_ref().unwrap();
            PoolConfig::parse(&a.to_plugin_toml(None)).unwrap()
        };
        let p = sent(&c);
        assert_eq!((p.hidden, p.train.epochs, p.train.lr, p.train.seed), (128, 5, 1e-3, 0));
        assert_eq!((p.mean_share, p.gate, p.unseen_weight, p.sense), (0.0, false, 1.0, None));
        assert_eq!(p.train.blocks, ProbeConfig::default().blocks);
        let shared =
            RepresentationConfig::parse("[encoder.attention]\nmean_share = 0.5\n").unwrap();
        assert_eq!(sent(&shared).mean_share, 0.5);
        let split = RepresentationConfig::parse(
            "[encoder]\nlayers = [0, 6]\n[encoder.attention]\nplain_layers = [0]\ntoken_dropout = 0.2\n",
        )
        .unwrap();
        let p = sent(&split);
        assert_eq!((p.plain_layers, p.token_dropout), (vec![0], 0.2));
        let half = RepresentationConfig::parse(
            "[encoder.attention]\ngate = true\nunseen_weight = 0.5\nblocks = 0\n",
        )
        .unwrap();
        let p = sent(&half);
        assert_eq!((p.gate, p.unseen_weight, p.train.blocks), (true, 0.5, 0));
        // The sense table travels with the pool's fit.
        let sense = SenseConfig { layer: 3, words: vec!["north".into()] };
        let a = half.encoder.attention.as_ref().unwrap();
        let p = PoolConfig::parse(&a.to_plugin_toml(Some(sense.clone()))).unwrap();
        assert_eq!(p.sense, Some(sense));
    }

    #[test]
    fn the_encoder_message_names_only_what_is_set() {
        // Byte for byte: the message is hashed into the fitted parts' cache keys.
        let c = RepresentationConfig::parse(
            "[encoder]\npooling = \"max\"\nlayers = [0, 6]\nlayer_mix = \"concat\"\n",
        )
        .unwrap();
        let text = c.encoder.to_plugin_toml(None);
        assert_eq!(text, "pooling = \"max\"\nlayers = [0, 6]\nlayer_mix = \"concat\"\n");
        let e = EncoderConfig::parse(&text).unwrap();
        assert_eq!((e.pooling, e.layer_mix), (Some(Pooling::Max), Some(LayerMix::Concat)));
        assert_eq!(RepresentationConfig::default().encoder.to_plugin_toml(None), "");
        let e = RepresentationConfig::parse("[encoder]\npooling = \"median\"\n").unwrap_err();
        assert!(e.to_string().contains("unknown variant `median`"), "{e}");
    }

    #[test]
    fn readings_go_to_the_encoder_with_the_fitted_pool_and_not_into_the_pools_fit() {
        let c = RepresentationConfig::parse(
            "[encoder]\nlayers = [0]\n[encoder.attention]\nunseen_weight = 0\nstems = true\ntypos = true\ninitials = true\nwhole_words = true\n",
        )
        .unwrap();
        let a = c.encoder.attention.as_ref().unwrap();
        assert!(a.stems && a.typos && a.initials && a.whole_words);
        // The same pool is fitted with or without stems: its fit (and cache key) omit them.
        let without = RepresentationConfig::parse(
            "[encoder]\nlayers = [0]\n[encoder.attention]\nunseen_weight = 0\n",
        )
        .unwrap();
        assert_eq!(
            a.to_plugin_toml(None),
            without.encoder.attention.as_ref().unwrap().to_plugin_toml(None)
        );
        // Before the pool is fitted there is no vocabulary to read stems by.
        let plain = c.encoder.to_plugin_toml(None);
        assert!(!plain.contains("stems") && !plain.contains("initials"), "{plain}");
        let pooled = c.encoder.to_plugin_toml(Some(Path::new("/x/pool")));
        assert!(
            pooled.contains("stems = true\ntypos = true\ninitials = true\nwhole_words = true"),
            "{pooled}"
        );
        assert!(!plain.contains("whole_words"), "{plain}");
        let bare = without.encoder.to_plugin_toml(Some(Path::new("/x/pool")));
        assert!(!bare.contains("stems") && !bare.contains("initials"), "{bare}");
        assert!(!bare.contains("whole_words"), "{bare}");
        assert_ne!(c.key("e", "c"), without.key("e", "c"), "another stage: another key");
    }

    #[test]
    fn tuning_settings_go_to_the_plugin_and_are_checked() {
        let c =
            RepresentationConfig::parse("[encoder.tune]\ntop_layers = 2\nepochs = 3\n").unwrap();
        let t = c.encoder.tune.as_ref().unwrap();
        assert_eq!((t.top_layers, t.epochs, t.lr, t.decoder_lr), (2, 3, 3e-5, 1e-3));
        let p = TuneConfig::parse(&t.to_plugin_toml()).unwrap();
        assert_eq!((p.top_layers, p.lr, p.train.lr, p.train.epochs), (2, 3e-5, 1e-3, 3));
        assert!(!c.encoder.to_plugin_toml(None).contains("tune"));
        for bad in [
            "[encoder.tune]\ntop_layers = 0",
            "[encoder.tune]\nlr = 0",
            "[encoder.tune]\nblocks = 1",
        ] {
            assert!(RepresentationConfig::parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn flags_default_to_three_folds_and_are_keyed_only_when_set() {
        let c = RepresentationConfig::parse("output = \"goal\"\n[flags]\n").unwrap();
        assert_eq!(c.flags, Some(FlagsConfig { folds: 3 }));
        let plain = RepresentationConfig::parse("output = \"goal\"\n").unwrap();
        assert_ne!(c.key("k", "builtin"), plain.key("k", "builtin"));
        let json = serde_json::to_string(&plain).unwrap();
        assert!(!json.contains("flags"), "{json}");
        let e = RepresentationConfig::parse("[flags]\n").unwrap_err().to_string();
        assert!(e.contains("output = \"goal\""), "{e}");
    }

    #[test]
    fn key_changes_with_every_setting() {
        let a = RepresentationConfig::default();
        let mut b = a.clone();
        b.post.center = true;
        assert_ne!(a.key("k", "builtin"), b.key("k", "builtin"));
        assert_ne!(a.key("k", "builtin"), a.key("other", "builtin"));
        assert_eq!(a.key("k", "builtin"), a.clone().key("k", "builtin"));
    }

    #[test]
    fn a_bounded_decoder_is_sent_to_the_plugin_and_keyed_only_when_set() {
        let c = RepresentationConfig::parse("[decoder]\nblocks = 0\nbounded = true\n").unwrap();
        let sent = |c: &RepresentationConfig| {
            ProbeConfig::parse(&c.decoder.probe_settings().to_toml(0)).unwrap()
        };
        assert_eq!((sent(&c).blocks, sent(&c).bounded), (0, true));
        let plain = RepresentationConfig::parse("[decoder]\nblocks = 0\n").unwrap();
        assert_eq!((sent(&plain).blocks, sent(&plain).bounded), (0, false));
        assert_ne!(c.key("k", "builtin"), plain.key("k", "builtin"));
        // Unset, it is not serialised: stages fitted before the key existed keep their keys.
        let json = serde_json::to_string(&plain).unwrap();
        assert!(!json.contains("bounded"), "{json}");
        assert!(RepresentationConfig::parse("[decoder]\nbounded = 1\n").is_err());
    }
}
