//! Checkpoints: `OUT/checkpoints/step-NNNNNNNN/` holds the plugin's `model.safetensors` and
//! `model.json`, plus `train.json` (step, sampler state, config, dataset hash) and
//! `transition.json` (the learned transition model, so evaluation needs no dataset).
//! A checkpoint is assembled in a temp dir and renamed into place; `OUT/latest` names the
//! newest complete one and is replaced atomically, so a kill at any point leaves a usable run.

use std::path::{Path, PathBuf};

use anyhow::Context;
use murmur_policy_api::host::ModelInstance;
use serde::{Deserialize, Serialize};

use crate::evaluation::LinearDynamics;
use murmur_language::SentenceReader;
use murmur_language::TaskTransform;

/// The pipeline's part of a checkpoint.
pub const TRAIN_STATE_FILE: &str = "train.json";
/// The learned transition model.
pub const TRANSITION_FILE: &str = "transition.json";
/// The task-vector standardisation the model was trained with (apply it to every task vector
/// given to this checkpoint's model).
pub const TASK_TRANSFORM_FILE: &str = "tasks.json";
const LATEST: &str = "latest";

/// What `train.json` records.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainState {
    /// Updates done.
    pub step: u64,
    /// The batch sampler's ChaCha8 word position (decimal), to continue the same stream.
    pub rng_word_pos: String,
    /// Dataset the run trained on.
    pub dataset: PathBuf,
    /// Its SHA-256.
    pub dataset_hash: String,
    /// The sentence encoder's content hash.
    pub encoder_id: String,
    /// The resolved training config (TOML).
    pub config_toml: String,
    /// The model's resolved config as it described itself.
    pub model: serde_json::Value,
}

/// Save a checkpoint of `model` and `state` under `out`; returns its directory.
pub fn save_checkpoint(
    out: &Path,
    model: &ModelInstance,
    state: &TrainState,
    transition: &LinearDynamics,
    transform: &TaskTransform,
    tasks: &SentenceReader,
    keep: usize,
) -> anyhow::Result<PathBuf> {
    let root = out.join("checkpoints");
    std::fs::create_dir_all(&root).with_context(|| format!("creating {}", root.display()))?;
    let name = format!("step-{:08}", state.step);
    let tmp = root.join(format!(".partial-{name}"));
    remove_partials(out);
    std::fs::create_dir_all(&tmp).with_context(|| format!("creating {}", tmp.display()))?;
    let tmp_str = tmp.to_str().ok_or_else(|| anyhow::anyhow!("{} is not UTF-8", tmp.display()))?;
    model.save(tmp_str).with_context(|| format!("saving the model into {}", tmp.display()))?;
    murmur_language::files::replace_named(
        &tmp.join(TRAIN_STATE_FILE),
        &serde_json::to_vec_pretty(state)?,
    )?;
    murmur_language::files::replace_named(
        &tmp.join(TRANSITION_FILE),
        &serde_json::to_vec_pretty(transition)?,
    )?;
    murmur_language::files::replace_named(
        &tmp.join(TASK_TRANSFORM_FILE),
        &serde_json::to_vec(transform)?,
    )?;
    tasks.save(&tmp)?;
    let dir = root.join(&name);
    if dir.exists() {
        std::fs::remove_dir_all(&dir).with_context(|| format!("replacing {}", dir.display()))?;
    }
    std::fs::rename(&tmp, &dir)
        .with_context(|| format!("renaming {} into place", tmp.display()))?;
    murmur_language::files::replace_named(&out.join(LATEST), format!("{name}\n").as_bytes())?;
    prune(&root, keep);
    Ok(dir)
}

/// Delete what killed saves of run `out` left (`checkpoints/.partial-*`): only one save runs
/// at a time, so every one found when a run or a save starts is stale.
pub fn remove_partials(out: &Path) {
    let Ok(entries) = std::fs::read_dir(out.join("checkpoints")) else { return };
    for e in entries.filter_map(Result::ok) {
        if e.file_name().to_str().is_some_and(|n| n.starts_with(".partial-")) {
            let _ = std::fs::remove_dir_all(e.path());
        }
    }
}

/// Delete all but the newest `keep` checkpoints (best effort: a failure only leaves files).
fn prune(root: &Path, keep: usize) {
    let Ok(entries) = std::fs::read_dir(root) else { return };
    let mut dirs: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.file_name().and_then(|n| n.to_str()).is_some_and(|n| n.starts_with("step-")))
        .collect();
    dirs.sort();
    let excess = dirs.len().saturating_sub(keep);
    for d in dirs.into_iter().take(excess) {
        let _ = std::fs::remove_dir_all(d);
    }
}

/// The newest complete checkpoint of run `out`, if any.
pub fn latest_checkpoint(out: &Path) -> anyhow::Result<Option<PathBuf>> {
    let latest = out.join(LATEST);
    let name = match std::fs::read_to_string(&latest) {
        Ok(s) => s.trim().to_string(),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => anyhow::bail!("reading {}: {e}", latest.display()),
    };
    let dir = out.join("checkpoints").join(&name);
    if !dir.join(TRAIN_STATE_FILE).is_file() {
        anyhow::bail!(
            "{} names checkpoint {name}, but {} is missing",
            latest.display(),
            dir.display()
        );
    }
    Ok(Some(dir))
}

/// A checkpoint directory from what a user gave: a checkpoint itself or a run directory.
pub fn resolve_checkpoint(path: &Path) -> anyhow::Result<PathBuf> {
    if path.join(TRAIN_STATE_FILE).is_file() {
        return Ok(path.to_path_buf());
    }
    latest_checkpoint(path)?.ok_or_else(|| {
        anyhow::anyhow!(
            "{} is not a checkpoint (no {TRAIN_STATE_FILE}) nor a training run with one (no `latest`)",
            path.display()
        )
    })
}

impl TrainState {
    /// Read a checkpoint's `train.json`.
    pub fn load(dir: &Path) -> anyhow::Result<Self> {
        let path = dir.join(TRAIN_STATE_FILE);
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("reading {}", path.display()))?;
        serde_json::from_str(&text).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))
    }

    /// The config the checkpoint was trained with, checked as a fresh one is (a checkpoint
    /// whose `[eval] steps = 0` would report success for robots that never moved).
    pub fn config(&self) -> anyhow::Result<super::TrainConfig> {
        let cfg: super::TrainConfig = toml::from_str(&self.config_toml)
            .map_err(|e| anyhow::anyhow!("checkpoint config: {e}"))?;
        cfg.check().map_err(|e| anyhow::anyhow!("checkpoint config: {e}"))?;
        Ok(cfg)
    }

    /// The sampler position.
    pub fn word_pos(&self) -> anyhow::Result<u128> {
        self.rng_word_pos
            .parse()
            .map_err(|_| anyhow::anyhow!("bad rng_word_pos {:?}", self.rng_word_pos))
    }
}

/// Load a checkpoint's learned transition model.
pub fn load_transition(dir: &Path) -> anyhow::Result<LinearDynamics> {
    read_json(&dir.join(TRANSITION_FILE))
}

/// Load a checkpoint's task-vector standardisation.
pub fn load_task_transform(dir: &Path) -> anyhow::Result<TaskTransform> {
    read_json(&dir.join(TASK_TRANSFORM_FILE))
}

fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> anyhow::Result<T> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    serde_json::from_str(&text).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))
}
