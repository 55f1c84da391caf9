//! The fitted representation stage: post-processing (and, for `output = "goal"`, the goal
//! decoder ensemble) fitted on the training catalogue, saved and loaded as a directory, and
//! applied to encoder vectors before the policy sees them.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use murmur_policy_api::host::PluginLibrary;
use serde::{Deserialize, Serialize};

use super::augment::{augment, Vocabulary};
use super::benchmark::words_read;
use super::config::{Output, RepresentationConfig};
use super::flags::calibrate_stage;
use super::pool::{copy_pool, pooled_embedder, saved_pool, POOL_DIR};
use super::post::Affine;
use super::RepresentationError;
use crate::catalogue::{Catalogue, Task};
use crate::embedding::Embedder;
use crate::place_words::PlaceWords;
use crate::probe::{Calibration, GoalData, GoalDecoder, Manifest};

/// File holding the fitted parameters in a stage directory.
pub const STAGE_FILE: &str = "representation.json";
/// Sub-directory with the goal decoder (`output = "goal"` only).
pub const DECODER_DIR: &str = "decoder";

/// What `representation.json` holds.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Saved {
    format: u32,
    key: String,
    embedding_key: String,
    catalogue: String,
    config: RepresentationConfig,
    post: Affine,
    /// The flag threshold chosen when fitting (`[flags]`); absent in stages fitted without.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    flags: Option<Calibration>,
}

/// A fitted stage.
#[derive(Debug)]
pub struct Representation {
    saved: Saved,
    decoder: Option<GoalDecoder>,
    /// The fitted attention pool's directory (`encoder.attention` only).
    pool: Option<PathBuf>,
}

/// Training rows (already embedded) for [`Representation::fit_vectors`].
#[derive(Debug, Clone, Copy)]
pub struct FitInput<'a> {
    /// The encoder's embedding key (what made the vectors).
    pub embedding_key: &'a str,
    /// Catalogue source, for the key.
    pub catalogue: &'a str,
    /// Vectors and goals (training tasks plus any augmentation).
    pub data: GoalData<'a>,
}

impl Representation {
    /// Embed the training catalogue (plus the configured augmentation, built from the
    /// training split's own templates and locations) with `embedder` and fit on it.
    /// `embedder` must have been opened with `config.embedder_options(.., None)`; with
    /// `encoder.attention` it is replaced by one with the pool fitted here.
    pub fn fit(
        config: &RepresentationConfig,
        cat: &Catalogue,
        embedder: &mut Embedder,
        lib: &Arc<PluginLibrary>,
    ) -> Result<Self, RepresentationError> {
        config.check()?;
        if config.encoder.tune.is_some() {
            // A tuned model is a whole model directory (90 MB for MiniLM); carrying one beside
            // every checkpoint is not built, and it did not win validation (docs/research/language.md).
            return Err(RepresentationError::Config(
                "encoder.tune is a variant `murmur probe --variants` scores; the stage cannot carry \
                 a fine-tuned model yet: drop [tasks.representation.encoder.tune]"
                    .into(),
            ));
        }
        // Before the pool is fitted: each calibration fold fits its own from the plain encoder.
        let flags = match &config.flags {
            None => None,
            Some(f) => Some(calibrate_stage(config, f, cat, embedder, lib)?),
        };
        let mut tasks: Vec<Task> = cat.train().to_vec();
        let vocab = Vocabulary::of_train(cat);
        tasks.extend(augment(cat, &vocab, &config.augment.kinds, config.augment.fraction));
        let pool = match &config.encoder.attention {
            None => None,
            Some(a) => {
                let sense = config.sense.as_ref().map(|s| s.pool_sense(cat));
                let (pooled, dir) = pooled_embedder(embedder, &config.encoder, a, &tasks, sense)?;
                *embedder = pooled;
                Some(dir)
            }
        };
        let texts: Vec<&str> = tasks.iter().map(|t| t.command.as_str()).collect();
        let x = embedder.embed_checked(&texts)?.concat();
        let goals: Vec<[f64; 2]> = tasks.iter().map(|t| t.goal).collect();
        let key = embedder.info().cache_key.clone();
        let input = FitInput {
            embedding_key: &key,
            catalogue: cat.source(),
            data: GoalData { dim: embedder.dim(), x: &x, goals: &goals },
        };
        let mut rep = Self::fit_vectors(config, input, lib)?;
        rep.pool = pool;
        // A calibration that uses place words learns them from every training sentence.
        let site: Vec<[f64; 2]> = cat.test().iter().map(|t| t.goal).collect();
        let learned = words_read(embedder, &tasks).map(|w| PlaceWords::learn(&w, &goals, &site));
        rep.saved.flags = flags.map(|c| Calibration { places: c.places.and(learned), ..c });
        Ok(rep)
    }

    /// Fit on rows already embedded (e.g. a validation fold's own training rows). The flag
    /// calibration needs the catalogue, so only [`Representation::fit`] makes one.
    pub fn fit_vectors(
        config: &RepresentationConfig,
        input: FitInput<'_>,
        lib: &Arc<PluginLibrary>,
    ) -> Result<Self, RepresentationError> {
        config.check()?;
        let d = input.data;
        let post = Affine::fit(&config.post, d.x, d.dim, d.goals)?;
        let saved = Saved {
            format: 1,
            key: config.key(input.embedding_key, input.catalogue),
            embedding_key: input.embedding_key.to_string(),
            catalogue: input.catalogue.to_string(),
            config: config.clone(),
            post,
            flags: None,
        };
        let decoder = match config.output {
            Output::Vector => None,
            Output::Goal => {
                let mapped = saved.post.apply(d.x)?;
                let settings = config.decoder.probe_settings();
                let seeds: Vec<u64> = (0..config.decoder.seeds as u64).collect();
                let manifest = Manifest {
                    format: 1,
                    embedding_key: saved.key.clone(),
                    model_id: String::new(),
                    dim: d.dim,
                    seeds: seeds.clone(),
                    lr: settings.lr,
                    epochs: settings.epochs,
                    trained_on: input.catalogue.to_string(),
                    train_tasks: d.goals.len(),
                };
                let data = GoalData { dim: d.dim, x: &mapped, goals: d.goals };
                Some(GoalDecoder::fit(lib, &settings, &seeds, data, None, manifest)?.0)
            }
        };
        Ok(Self { saved, decoder, pool: None })
    }

    /// Width of the input vectors (the encoder's).
    pub fn input_dim(&self) -> usize {
        self.saved.post.dim
    }

    /// Width of the output vectors: the encoder's, or 3 for `output = "goal"`.
    pub fn dim(&self) -> usize {
        match self.saved.config.output {
            Output::Vector => self.saved.post.dim,
            Output::Goal => 3,
        }
    }

    /// The key of this fitted stage (settings + encoder key + catalogue).
    pub fn key(&self) -> &str {
        &self.saved.key
    }

    /// The encoder key the stage expects its input from.
    pub fn embedding_key(&self) -> &str {
        &self.saved.embedding_key
    }

    /// Whether it hands the policy a decoded goal (`output = "goal"`) rather than a vector.
    pub fn decodes(&self) -> bool {
        self.saved.config.output == Output::Goal
    }

    /// The flag threshold chosen when it was fitted, and what it did on the folds (`None`:
    /// fitted without `[flags]`).
    pub fn calibration(&self) -> Option<&Calibration> {
        self.saved.flags.as_ref()
    }

    /// The settings it was fitted with.
    pub fn config(&self) -> &RepresentationConfig {
        &self.saved.config
    }

    /// Map `x` (`[n, input_dim]`) to `[n, dim]`.
    pub fn apply(&mut self, x: &[f32]) -> Result<Vec<f32>, RepresentationError> {
        let d = self.input_dim();
        if !x.len().is_multiple_of(d) {
            return Err(RepresentationError::Dim { expected: d, got: x.len() });
        }
        let mapped = self.saved.post.apply(x)?;
        match &mut self.decoder {
            None => Ok(mapped),
            Some(dec) => Ok(dec
                .estimate(&mapped)?
                .into_iter()
                .flat_map(|e| [e.goal[0] as f32, e.goal[1] as f32, e.spread_m as f32])
                .collect()),
        }
    }

    /// Save into `dir` (created): `representation.json` written atomically, and the decoder
    /// (if any) in `decoder/`.
    pub fn save(&self, dir: &Path) -> Result<(), RepresentationError> {
        let path = dir.join(STAGE_FILE);
        let io = |e: std::io::Error| RepresentationError::File {
            path: path.clone(),
            msg: e.to_string(),
        };
        std::fs::create_dir_all(dir).map_err(io)?;
        if let Some(pool) = &self.pool {
            copy_pool(pool, &dir.join(POOL_DIR))?;
        }
        if let Some(dec) = &self.decoder {
            dec.save(&dir.join(DECODER_DIR))?;
        }
        let json = serde_json::to_vec(&self.saved)
            .map_err(|e| RepresentationError::Config(e.to_string()))?;
        crate::files::replace(&path, &json).map_err(io)
    }

    /// Load what [`Representation::save`] wrote.
    pub fn load(dir: &Path, lib: &Arc<PluginLibrary>) -> Result<Self, RepresentationError> {
        let path = dir.join(STAGE_FILE);
        let bad = |msg: String| RepresentationError::File { path: path.clone(), msg };
        let text = std::fs::read_to_string(&path).map_err(|e| {
            bad(format!("cannot read ({e}): fit the representation first (it saves this file)"))
        })?;
        let saved: Saved = serde_json::from_str(&text).map_err(|e| {
            bad(format!("not a saved representation ({e}): delete it and fit again"))
        })?;
        if saved.format != 1 {
            return Err(bad(format!("format {} is not 1", saved.format)));
        }
        saved.post.check().map_err(bad)?;
        if let Some(c) = &saved.flags {
            if !(c.threshold_m.is_finite() && c.threshold_m >= 0.0) {
                return Err(bad(format!(
                    "its flag threshold {} m is not a distance: fit the stage again",
                    c.threshold_m
                )));
            }
            if c.unseen_share.is_some_and(|u| !(0.0..=1.0).contains(&u))
                || (c.unseen_share.is_some() && !saved.config.reports_unseen())
            {
                return Err(bad(format!(
                    "its unseen-share limit {:?} is not a share of a pool that keeps its vocabulary: fit the stage again",
                    c.unseen_share
                )));
            }
        }
        saved.config.check()?;
        let decoder = match saved.config.output {
            Output::Vector => None,
            Output::Goal => {
                let dec = GoalDecoder::load(lib, &dir.join(DECODER_DIR))?;
                if dec.manifest().dim != saved.post.dim || dec.manifest().embedding_key != saved.key
                {
                    return Err(bad(format!(
                        "its decoder in {DECODER_DIR}/ was fitted for another stage (width {}, key {:.12})",
                        dec.manifest().dim,
                        dec.manifest().embedding_key
                    )));
                }
                Some(dec)
            }
        };
        let pool = match saved.config.encoder.attention {
            None => None,
            Some(_) => Some(saved_pool(dir, saved.config.sense.is_some())?),
        };
        Ok(Self { saved, decoder, pool })
    }

    /// The fitted attention pool's directory, if the stage has one (the embedder that
    /// feeds this stage must be opened with it).
    pub fn pool(&self) -> Option<&Path> {
        self.pool.as_deref()
    }
}
