//! The learned attention pooling's fitted weights: trained by the encoder plugin on a set
//! of training sentences, kept in the cache under a key of everything that made them (the
//! base encoder, the settings, the sentences and goals), so a refit of the same stage or
//! fold reuses them, and copied beside a checkpoint with the rest of the stage.

use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};

use super::config::{AttentionSettings, EncoderSettings};
use super::RepresentationError;
use crate::embedding::TaskEmbedder;
use crate::tasks::Task;

/// Sub-directory of a stage directory holding its pool.
pub const POOL_DIR: &str = "pool";
/// The files a pool directory holds (written by the encoder plugin).
pub const POOL_FILES: [&str; 2] = ["pool.safetensors", "pool.json"];

/// The pool `attention` fits on `tasks` with `embedder` (opened without a pool), from the
/// cache when it was fitted before; returns its directory.
pub fn fit_pool(
    embedder: &mut TaskEmbedder,
    attention: &AttentionSettings,
    tasks: &[Task],
) -> Result<PathBuf, RepresentationError> {
    let config = attention.to_plugin_toml();
    let mut h = Sha256::new();
    h.update(embedder.info().cache_key.as_bytes());
    h.update(config.as_bytes());
    for t in tasks {
        h.update(format!("{}\t{:?}\n", t.command, t.goal).as_bytes());
    }
    let key: String = h.finalize().iter().take(16).map(|b| format!("{b:02x}")).collect();
    let dir = embedder.pool_cache().join(key);
    if POOL_FILES.iter().all(|f| dir.join(f).is_file()) {
        return Ok(dir);
    }
    let texts: Vec<&str> = tasks.iter().map(|t| t.command.as_str()).collect();
    let goals: Vec<f32> = tasks.iter().flat_map(|t| [t.goal[0] as f32, t.goal[1] as f32]).collect();
    // Fitted under a temporary name and renamed, so the cache never holds half a pool.
    let tmp = dir.with_extension(format!("tmp{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    embedder.fit_pool(&config, &texts, &goals, &tmp)?;
    if std::fs::rename(&tmp, &dir).is_err() {
        // Another process fitted the same pool meanwhile: theirs is as good.
        let _ = std::fs::remove_dir_all(&tmp);
        if !dir.join(POOL_FILES[1]).is_file() {
            return Err(file_err(&dir, "cannot move the fitted pool into the cache".into()));
        }
    }
    Ok(dir)
}

/// `embedder` (opened without a pool) reopened with the pool `settings.attention` fits on
/// `tasks`, and that pool's directory. A cached pool the encoder refuses (a damaged file)
/// is deleted and fitted again, once.
pub fn pooled_embedder(
    embedder: &mut TaskEmbedder,
    settings: &EncoderSettings,
    attention: &AttentionSettings,
    tasks: &[Task],
) -> Result<(TaskEmbedder, PathBuf), RepresentationError> {
    let dir = fit_pool(embedder, attention, tasks)?;
    match embedder.reopen(&settings.to_plugin_toml(Some(&dir))) {
        Ok(pooled) => Ok((pooled, dir)),
        Err(e) => {
            eprintln!(
                "murmur: the cached pool {} does not load ({e}); fitting it again",
                dir.display()
            );
            std::fs::remove_dir_all(&dir).map_err(|r| {
                file_err(&dir, format!("does not load ({e}) and cannot be removed: {r}"))
            })?;
            let dir = fit_pool(embedder, attention, tasks)?;
            Ok((embedder.reopen(&settings.to_plugin_toml(Some(&dir)))?, dir))
        }
    }
}

/// Copy the pool in `from` into `to` (created), each file atomically.
pub fn copy_pool(from: &Path, to: &Path) -> Result<(), RepresentationError> {
    if from == to {
        return Ok(());
    }
    std::fs::create_dir_all(to).map_err(|e| file_err(to, format!("cannot create: {e}")))?;
    for f in POOL_FILES {
        let bytes = std::fs::read(from.join(f))
            .map_err(|e| file_err(&from.join(f), format!("cannot read: {e}")))?;
        crate::files::replace(&to.join(f), &bytes)
            .map_err(|e| file_err(&to.join(f), format!("cannot write: {e}")))?;
    }
    Ok(())
}

/// The pool directory of a saved stage, which must hold both files.
pub fn saved_pool(stage_dir: &Path) -> Result<PathBuf, RepresentationError> {
    let dir = stage_dir.join(POOL_DIR);
    match POOL_FILES.iter().find(|f| !dir.join(f).is_file()) {
        None => Ok(dir),
        Some(f) => Err(file_err(
            &dir.join(f),
            "missing: the stage uses a learned attention pool and this is part of it; \
             restore it or fit the stage again"
                .into(),
        )),
    }
}

fn file_err(path: &Path, msg: String) -> RepresentationError {
    RepresentationError::File { path: path.to_path_buf(), msg }
}
