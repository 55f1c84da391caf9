//! The library call behind "where does this sentence point?": sentence -> embedding (cached)
//! -> goal decoder ensemble -> goal estimate with its spread.

use std::path::{Path, PathBuf};

use murmur_policy_api::PluginKind;

use super::decoder::{GoalDecoder, GoalEstimate};
use super::ProbeError;
use crate::embedding::{cache_root, Embedder, EmbedderOptions, DEFAULT_ENCODER_PLUGIN};
use murmur_policy_api::host::Registry;

/// Where `murmur probe` saves the decoder for an encoder key, unless told otherwise:
/// `$MURMUR_CACHE/probes/<first 16 hex digits of the key>`.
pub fn default_probe_dir(embedding_key: &str) -> PathBuf {
    let short: String = embedding_key.chars().take(16).collect();
    cache_root().join("probes").join(short)
}

/// An embedder and the decoder trained on its vectors.
#[derive(Debug)]
pub struct SentenceLocator {
    embedder: Embedder,
    decoder: GoalDecoder,
    probe_dir: PathBuf,
}

impl SentenceLocator {
    /// The default (or `model_dir`) encoder with the probe saved for it (in `probe_dir`, or
    /// the default place).
    pub fn open(
        registry: &Registry,
        model_dir: Option<&Path>,
        probe_dir: Option<&Path>,
    ) -> Result<Self, ProbeError> {
        let opts =
            EmbedderOptions { model_dir: model_dir.map(Path::to_path_buf), ..Default::default() };
        let embedder = Embedder::open_with(registry, &opts)?;
        Self::with_embedder(registry, embedder, probe_dir)
    }

    /// Use an already open embedder.
    pub fn with_embedder(
        registry: &Registry,
        embedder: Embedder,
        probe_dir: Option<&Path>,
    ) -> Result<Self, ProbeError> {
        let key = embedder.info().cache_key.clone();
        let dir = probe_dir.map_or_else(|| default_probe_dir(&key), Path::to_path_buf);
        let lib = registry
            .load(PluginKind::Encoder, DEFAULT_ENCODER_PLUGIN)
            .map_err(|e| ProbeError::Plugin(e.to_string()))?;
        let decoder = GoalDecoder::load(&lib, &dir)?;
        if decoder.manifest().embedding_key != key {
            return Err(ProbeError::OtherEncoder {
                dir,
                trained: decoder.manifest().embedding_key.clone(),
                current: key,
            });
        }
        Ok(Self { embedder, decoder, probe_dir: dir })
    }

    /// Where the decoder was loaded from.
    pub fn probe_dir(&self) -> &Path {
        &self.probe_dir
    }

    /// The embedder (e.g. to embed tasks for the policy with the same cache).
    pub fn embedder(&mut self) -> &mut Embedder {
        &mut self.embedder
    }

    /// Where `sentence` points, and how much the ensemble agrees.
    pub fn locate(&mut self, sentence: &str) -> Result<GoalEstimate, ProbeError> {
        let mut v = self.locate_many(&[sentence])?;
        v.pop().ok_or_else(|| ProbeError::Invalid("no estimate".into()))
    }

    /// [`SentenceLocator::locate`] for several sentences at once.
    pub fn locate_many(&mut self, sentences: &[&str]) -> Result<Vec<GoalEstimate>, ProbeError> {
        let vectors = self.embedder.embed_checked(sentences)?;
        let flat: Vec<f32> = vectors.concat();
        self.decoder.estimate(&flat)
    }
}
