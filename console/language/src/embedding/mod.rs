//! Sentences to vectors, through the encoder plugin (`bert` by default) and an on-disk cache
//! keyed by the encoder's content hash and the sentence, so each sentence is encoded once
//! across runs. [`Embedder`] is what training, evaluation, the probe and the console use.

mod cache;
mod error;
mod info;
mod paths;
pub mod store;

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use murmur_policy_api::host::{EncoderInstance, PluginLibrary};
use murmur_policy_api::PluginKind;

use murmur_policy_api::host::Registry;

pub use cache::EmbeddingCache;
pub use error::EmbedError;
pub use info::EncoderInfo;
pub use paths::{
    cache_root, default_embedding_cache, default_model_dir, resolve_model_dir, CACHE_ENV,
    DEFAULT_MODEL, EMBEDDINGS_DIR, MODEL_DIR_ENV, POOLS_DIR, TUNED_DIR,
};

/// The encoder plugin used unless told otherwise.
pub const DEFAULT_ENCODER_PLUGIN: &str = "bert";
/// Sentences per call into the plugin (bounds padding waste and peak memory).
const BATCH: usize = 64;

/// How to open a [`Embedder`]; `Default` = the default model, plugin and cache.
#[derive(Debug, Clone, Default)]
pub struct EmbedderOptions {
    /// Model directory (`None`: `$MURMUR_MODEL_DIR` or the one `scripts/setup` installs).
    pub model_dir: Option<PathBuf>,
    /// Encoder plugin name (`None`: `bert`).
    pub plugin: Option<String>,
    /// TOML passed to the encoder plugin (empty: its defaults).
    pub encoder_config: String,
    /// Embedding cache root (`None`: `$MURMUR_CACHE/embeddings`).
    pub cache_dir: Option<PathBuf>,
    /// Do not read or write the on-disk cache (benchmarks).
    pub no_cache: bool,
}

/// Cache hit and miss counts since the embedder was opened.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct CacheStats {
    /// Served from memory or disk.
    pub hits: usize,
    /// Encoded by the plugin.
    pub misses: usize,
}

/// A sentence encoder with a cache in front of it.
#[derive(Debug)]
pub struct Embedder {
    encoder: EncoderInstance,
    lib: Arc<PluginLibrary>,
    opts: EmbedderOptions,
    info: EncoderInfo,
    model_dir: PathBuf,
    cache: Option<EmbeddingCache>,
    memo: HashMap<String, Vec<f32>>,
    stats: CacheStats,
    warnings: Vec<String>,
}

/// `dir` as the UTF-8 string the plugin contract takes.
fn utf8(dir: &Path) -> Result<&str, EmbedError> {
    dir.to_str().ok_or_else(|| {
        EmbedError::Encode(format!("{}: the path is not valid UTF-8", dir.display()))
    })
}

impl Embedder {
    /// The `bert` encoder on `model_dir` (or the default model) with the default cache.
    pub fn open(registry: &Registry, model_dir: Option<&Path>) -> anyhow::Result<Self> {
        let opts =
            EmbedderOptions { model_dir: model_dir.map(Path::to_path_buf), ..Default::default() };
        Ok(Self::open_with(registry, &opts)?)
    }

    /// Open with every option spelled out.
    pub fn open_with(registry: &Registry, opts: &EmbedderOptions) -> Result<Self, EmbedError> {
        let model_dir = resolve_model_dir(opts.model_dir.as_deref())?;
        let plugin = opts.plugin.as_deref().unwrap_or(DEFAULT_ENCODER_PLUGIN);
        let lib = registry
            .load(PluginKind::Encoder, plugin)
            .map_err(|e| EmbedError::Plugin(e.to_string()))?;
        Self::open_lib(lib, model_dir, opts)
    }

    /// The same encoder plugin and model with another plugin config (e.g. with a fitted
    /// attention pool), and the same cache root.
    pub fn reopen(&self, encoder_config: &str) -> Result<Self, EmbedError> {
        self.reopen_on(&self.model_dir, encoder_config)
    }

    /// The same encoder plugin and cache root on another model directory (e.g. a
    /// fine-tuned one) with another plugin config.
    pub fn reopen_on(&self, model_dir: &Path, encoder_config: &str) -> Result<Self, EmbedError> {
        let opts =
            EmbedderOptions { encoder_config: encoder_config.to_string(), ..self.opts.clone() };
        Self::open_lib(self.lib.clone(), model_dir.to_path_buf(), &opts)
    }

    /// Learn the plugin's pooling on `texts` -> `targets` into `dir` (see
    /// [`EncoderInstance::fit_pool`]); returns its JSON report.
    pub fn fit_pool(
        &mut self,
        config: &str,
        texts: &[&str],
        targets: &[f32],
        dir: &Path,
    ) -> Result<String, EmbedError> {
        self.encoder
            .fit_pool(config, texts, targets, utf8(dir)?)
            .map_err(|e| EmbedError::Encode(e.to_string()))
    }

    /// Fine-tune the plugin's model on `texts` -> `targets` into model directory `dir` (see
    /// [`EncoderInstance::fit_model`]); returns its JSON report.
    pub fn fit_model(
        &mut self,
        config: &str,
        texts: &[&str],
        targets: &[f32],
        dir: &Path,
    ) -> Result<String, EmbedError> {
        self.encoder
            .fit_model(config, texts, targets, utf8(dir)?)
            .map_err(|e| EmbedError::Encode(e.to_string()))
    }

    /// Per text, the share of the pool's weight on tokens the pool never saw (see
    /// [`EncoderInstance::unseen_share`]); never cached (it is cheap beside a forward pass
    /// and needed only for flags).
    pub fn unseen_share(&mut self, texts: &[&str]) -> Result<Vec<f64>, EmbedError> {
        let shares =
            self.encoder.unseen_share(texts).map_err(|e| EmbedError::Encode(e.to_string()))?;
        Ok(shares.into_iter().map(f64::from).collect())
    }

    /// Per text, the words the encoder leaves out of it before reading it (see
    /// [`EncoderInstance::set_aside`]); never cached.
    pub fn set_aside(&mut self, texts: &[&str]) -> Result<Vec<Vec<String>>, EmbedError> {
        self.encoder.set_aside(texts).map_err(|e| EmbedError::Encode(e.to_string()))
    }

    /// Per text, the whole words the encoder reads it as (see
    /// [`EncoderInstance::read_words`]); never cached (it only tokenizes).
    pub fn read_words(&mut self, texts: &[&str]) -> Result<Vec<Vec<String>>, EmbedError> {
        self.encoder.read_words(texts).map_err(|e| EmbedError::Encode(e.to_string()))
    }

    /// Where fine-tuned model directories are kept: `tuned/` beside the embedding cache.
    pub fn tuned_cache(&self) -> PathBuf {
        self.fitted_cache(TUNED_DIR)
    }

    /// Where fitted pools are kept: `pools/` beside the embedding cache this embedder uses
    /// (so a test's private cache keeps its pools private too).
    pub fn pool_cache(&self) -> PathBuf {
        self.fitted_cache(POOLS_DIR)
    }

    /// `kind/` beside the embedding cache this embedder uses.
    fn fitted_cache(&self, kind: &str) -> PathBuf {
        self.opts.cache_dir.clone().unwrap_or_else(cache_root).join(kind)
    }

    fn open_lib(
        lib: Arc<PluginLibrary>,
        model_dir: PathBuf,
        opts: &EmbedderOptions,
    ) -> Result<Self, EmbedError> {
        let plugin = lib.info().name.clone();
        let dir_str = model_dir.to_str().ok_or_else(|| EmbedError::ModelDir {
            dir: model_dir.clone(),
            hint: "the path is not valid UTF-8".into(),
        })?;
        let encoder = EncoderInstance::create(&lib, dir_str, &opts.encoder_config)
            .map_err(|e| EmbedError::Encode(e.to_string()))?;
        let info = EncoderInfo::from_instance(&encoder, &plugin)?;
        let cache = (!opts.no_cache).then(|| {
            let root = opts.cache_dir.clone().unwrap_or_else(default_embedding_cache);
            EmbeddingCache::open(&root, &info.cache_key, info.dim, &info.json)
        });
        let mut me = Self {
            encoder,
            lib,
            opts: opts.clone(),
            info,
            model_dir,
            cache,
            memo: HashMap::new(),
            stats: CacheStats::default(),
            warnings: Vec::new(),
        };
        me.collect_warnings();
        Ok(me)
    }

    /// Vector width.
    pub fn dim(&self) -> usize {
        self.info.dim
    }

    /// The encoder's content hash (weights + config).
    pub fn model_id(&self) -> &str {
        &self.info.model_id
    }

    /// What the encoder said about itself.
    pub fn info(&self) -> &EncoderInfo {
        &self.info
    }

    /// The model directory in use.
    pub fn model_dir(&self) -> &Path {
        &self.model_dir
    }

    /// Hits and misses so far.
    pub fn stats(&self) -> CacheStats {
        self.stats
    }

    /// One vector per text, in order; cached ones are not re-encoded.
    pub fn embed(&mut self, texts: &[&str]) -> anyhow::Result<Vec<Vec<f32>>> {
        Ok(self.embed_checked(texts)?)
    }

    /// [`Embedder::embed`] with the library's own error type.
    pub fn embed_checked(&mut self, texts: &[&str]) -> Result<Vec<Vec<f32>>, EmbedError> {
        let mut missing: Vec<&str> = Vec::new();
        for t in texts {
            if self.memo.contains_key(*t) || missing.contains(t) {
                continue;
            }
            match self.cache.as_mut().and_then(|c| c.get(t)) {
                Some(v) => {
                    self.memo.insert((*t).to_string(), v);
                }
                None => missing.push(t),
            }
        }
        for chunk in missing.chunks(BATCH) {
            let vectors = self.encode_uncached(chunk)?;
            for (t, v) in chunk.iter().zip(vectors) {
                if let Some(c) = self.cache.as_mut() {
                    c.put(t, &v);
                }
                self.memo.insert((*t).to_string(), v);
            }
        }
        self.stats.misses += missing.len();
        self.stats.hits += texts.len() - missing.len();
        self.collect_warnings();
        texts
            .iter()
            .map(|t| {
                self.memo
                    .get(*t)
                    .cloned()
                    .ok_or_else(|| EmbedError::Encode(format!("no vector for `{t}`")))
            })
            .collect()
    }

    /// Encode with the plugin directly, bypassing every cache (for benchmarks).
    pub fn encode_uncached(&mut self, texts: &[&str]) -> Result<Vec<Vec<f32>>, EmbedError> {
        let flat = self.encoder.encode(texts).map_err(|e| EmbedError::Encode(e.to_string()))?;
        Ok(flat.chunks_exact(self.info.dim.max(1)).map(<[f32]>::to_vec).collect())
    }

    fn collect_warnings(&mut self) {
        if let Some(c) = self.cache.as_mut() {
            self.warnings.extend(c.take_warnings());
        }
    }

    /// Cache warnings (corrupt or unwritable files) since the last call; they never stop
    /// embedding. Commands print them; the TUI shows them.
    pub fn take_warnings(&mut self) -> Vec<String> {
        std::mem::take(&mut self.warnings)
    }
}
