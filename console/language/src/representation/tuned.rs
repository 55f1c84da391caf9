//! The encoder fine-tuned on the goal objective: the plugin trains its top blocks on a set
//! of training sentences and writes a complete model directory, cached like every fitted
//! part (`fitted`); the stage's vectors then come from an encoder opened on it.

use std::path::PathBuf;

use super::config::{EncoderSettings, TuneSettings};
use super::fitted::CachedFit;
use super::RepresentationError;
use crate::catalogue::Task;
use crate::embedding::Embedder;

/// The file a finished tuned model directory holds last (written by the encoder plugin).
const TUNED_DONE: &str = "tuning.json";

/// An encoder on the model `tune` fine-tunes from `embedder`'s (opened without a pool) on
/// `tasks`, with `settings`' layers and pooling, and that model's directory.
pub fn tuned_embedder(
    embedder: &mut Embedder,
    settings: &EncoderSettings,
    tune: &TuneSettings,
    tasks: &[Task],
) -> Result<(Embedder, PathBuf), RepresentationError> {
    let config = tune.to_plugin_toml();
    let fit = CachedFit {
        root: embedder.tuned_cache(),
        config: &config,
        done_file: TUNED_DONE,
        what: "fine-tuned model",
        fit: Embedder::fit_model,
    };
    fit.open(embedder, tasks, |e, dir| e.reopen_on(dir, &settings.to_plugin_toml(None)))
}
