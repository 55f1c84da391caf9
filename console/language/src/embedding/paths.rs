//! Where murmur keeps what `scripts/setup` provisions and what it caches: `$MURMUR_CACHE`
//! (default `~/.cache/murmur`), the default model in `models/all-MiniLM-L6-v2` under it
//! (`$MURMUR_MODEL_DIR` overrides), and embeddings in `embeddings/`.

use std::path::{Path, PathBuf};

use super::EmbedError;

/// Overrides the cache root.
pub const CACHE_ENV: &str = "MURMUR_CACHE";
/// Overrides the default model directory.
pub const MODEL_DIR_ENV: &str = "MURMUR_MODEL_DIR";
/// The default model's directory name under `<cache>/models`.
pub const DEFAULT_MODEL: &str = "all-MiniLM-L6-v2";
/// The cache's entry kinds, each a directory under the cache root (`store` lists and prunes
/// them): sentence embeddings, fitted attention pools, fine-tuned models.
pub const EMBEDDINGS_DIR: &str = "embeddings";
/// See [`EMBEDDINGS_DIR`].
pub const POOLS_DIR: &str = "pools";
/// See [`EMBEDDINGS_DIR`].
pub const TUNED_DIR: &str = "tuned";

/// `$MURMUR_CACHE`, else `$HOME/.cache/murmur`, else `.murmur-cache` in the working dir.
pub fn cache_root() -> PathBuf {
    if let Some(c) = std::env::var_os(CACHE_ENV).filter(|c| !c.is_empty()) {
        return PathBuf::from(c);
    }
    match std::env::var_os("HOME").filter(|h| !h.is_empty()) {
        Some(home) => PathBuf::from(home).join(".cache/murmur"),
        None => PathBuf::from(".murmur-cache"),
    }
}

/// `$MURMUR_MODEL_DIR`, else `<cache>/models/all-MiniLM-L6-v2`.
pub fn default_model_dir() -> PathBuf {
    match std::env::var_os(MODEL_DIR_ENV).filter(|d| !d.is_empty()) {
        Some(d) => PathBuf::from(d),
        None => cache_root().join("models").join(DEFAULT_MODEL),
    }
}

/// The embedding cache's root (`<cache>/embeddings`).
pub fn default_embedding_cache() -> PathBuf {
    cache_root().join(EMBEDDINGS_DIR)
}

/// The model directory to use: `explicit` (from `--model` or config) or the default, which
/// must exist; a missing default says how to provision it.
pub fn resolve_model_dir(explicit: Option<&Path>) -> Result<PathBuf, EmbedError> {
    match explicit {
        Some(dir) if dir.is_dir() => Ok(dir.to_path_buf()),
        Some(dir) => Err(EmbedError::ModelDir {
            dir: dir.to_path_buf(),
            hint: "no such directory: pass a local sentence-transformers model directory".into(),
        }),
        None => {
            let dir = default_model_dir();
            if dir.is_dir() {
                Ok(dir)
            } else {
                Err(EmbedError::ModelDir {
                    dir,
                    hint: format!(
                        "the default sentence encoder is not installed: run `scripts/setup` \
                         (or set ${MODEL_DIR_ENV}, or pass --model DIR)"
                    ),
                })
            }
        }
    }
}
