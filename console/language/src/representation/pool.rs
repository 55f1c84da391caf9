//! The learned attention pooling's fitted weights: trained by the encoder plugin on a set
//! of training sentences, cached like every fitted part (`fitted`), and copied beside a
//! checkpoint with the rest of the stage.

use std::path::{Path, PathBuf};

use murmur_encoder_config::SenseConfig;

use super::config::{AttentionSettings, EncoderSettings};
use super::fitted::{file_err, CachedFit};
use super::RepresentationError;
use super::{abbreviations, second_reading};
use crate::catalogue::Task;
use crate::embedding::Embedder;

/// Sub-directory of a stage directory holding its pool.
pub const POOL_DIR: &str = "pool";
/// The files a pool directory holds (written by the encoder plugin).
pub const POOL_FILES: [&str; 2] = ["pool.safetensors", "pool.json"];

/// The pool `attention` fits on `tasks` with `embedder` (opened without a pool), from the
/// cache when it was fitted before; returns its directory.
pub fn fit_pool(
    embedder: &mut Embedder,
    attention: &AttentionSettings,
    tasks: &[Task],
) -> Result<PathBuf, RepresentationError> {
    let config = attention.to_plugin_toml(None);
    pool_fit(&config, embedder).dir(embedder, tasks)
}

/// `embedder` (opened without a pool) reopened with the pool `settings.attention` fits on
/// `tasks`, and that pool's directory; with `sense`, the sense table is fitted with it.
pub fn pooled_embedder(
    embedder: &mut Embedder,
    settings: &EncoderSettings,
    attention: &AttentionSettings,
    tasks: &[Task],
    sense: Option<SenseConfig>,
) -> Result<(Embedder, PathBuf), RepresentationError> {
    let config = attention.to_plugin_toml(sense);
    // Learned from the same sentences as the pool, so it is kept in the pool's directory
    // (whose cache key already names them) and travels with it.
    let table = |dir: &Path| {
        if attention.initials {
            abbreviations::write_beside_pool(dir, tasks)
        } else {
            Ok(())
        }
    };
    pool_fit(&config, embedder).open_prepared(embedder, tasks, table, |e, dir| {
        e.reopen(&settings.to_plugin_toml(Some(dir)))
    })
}

fn pool_fit<'a>(config: &'a str, embedder: &Embedder) -> CachedFit<'a> {
    CachedFit {
        root: embedder.pool_cache(),
        config,
        done_file: POOL_FILES[1],
        what: "attention pool",
        fit: Embedder::fit_pool,
    }
}

/// Tables kept beside a pool when it has them: the initials the host learns, the sense
/// table the plugin fits with it.
const TABLES: [&str; 2] = [abbreviations::FILE, second_reading::FILE];

/// Copy the pool in `from` into `to` (created), each file atomically, with the tables it
/// has.
pub fn copy_pool(from: &Path, to: &Path) -> Result<(), RepresentationError> {
    if from == to {
        return Ok(());
    }
    std::fs::create_dir_all(to).map_err(|e| file_err(to, format!("cannot create: {e}")))?;
    let (present, absent): (Vec<&str>, Vec<&str>) =
        TABLES.into_iter().partition(|f| from.join(f).is_file());
    for f in absent {
        // A stage saved over another must not keep the other's table.
        let stale = to.join(f);
        if stale.is_file() {
            std::fs::remove_file(&stale)
                .map_err(|e| file_err(&stale, format!("cannot remove: {e}")))?;
        }
    }
    for f in POOL_FILES.into_iter().chain(present) {
        let bytes = std::fs::read(from.join(f))
            .map_err(|e| file_err(&from.join(f), format!("cannot read: {e}")))?;
        crate::files::replace(&to.join(f), &bytes)
            .map_err(|e| file_err(&to.join(f), format!("cannot write: {e}")))?;
    }
    Ok(())
}

/// The pool directory of a saved stage, which must hold both files (and the sense table,
/// with `sense`).
pub fn saved_pool(stage_dir: &Path, sense: bool) -> Result<PathBuf, RepresentationError> {
    let dir = stage_dir.join(POOL_DIR);
    let needed = POOL_FILES.iter().chain(sense.then_some(&second_reading::FILE));
    match needed.into_iter().find(|f| !dir.join(f).is_file()) {
        None => Ok(dir),
        Some(f) => Err(file_err(
            &dir.join(f),
            "missing: the stage uses a learned attention pool and this is part of it; \
             restore it or fit the stage again"
                .into(),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pool_is_copied_with_its_table_of_initials_and_a_stale_table_is_removed() {
        let tmp = tempfile::tempdir().unwrap();
        let (from, to) = (tmp.path().join("from"), tmp.path().join("to"));
        std::fs::create_dir_all(&from).unwrap();
        for f in POOL_FILES {
            std::fs::write(from.join(f), f).unwrap();
        }
        // Saved over a stage whose pool had a table: the old table must not stay.
        std::fs::create_dir_all(&to).unwrap();
        std::fs::write(to.join(abbreviations::FILE), "old").unwrap();
        copy_pool(&from, &to).unwrap();
        assert!(!to.join(abbreviations::FILE).exists(), "a stale table stays beside the pool");
        assert_eq!(std::fs::read_to_string(to.join(POOL_FILES[1])).unwrap(), POOL_FILES[1]);
        std::fs::write(from.join(abbreviations::FILE), "table").unwrap();
        std::fs::write(from.join(second_reading::FILE), "senses").unwrap();
        copy_pool(&from, &to).unwrap();
        assert_eq!(std::fs::read_to_string(to.join(abbreviations::FILE)).unwrap(), "table");
        assert_eq!(std::fs::read_to_string(to.join(second_reading::FILE)).unwrap(), "senses");
        // A stage without the sense table saved over one with it.
        std::fs::remove_file(from.join(second_reading::FILE)).unwrap();
        copy_pool(&from, &to).unwrap();
        assert!(
            !to.join(second_reading::FILE).exists(),
            "a stale sense table stays beside the pool"
        );
        let stage = tmp.path();
        std::fs::rename(&to, stage.join(POOL_DIR)).unwrap();
        assert!(saved_pool(stage, false).is_ok());
        let e = saved_pool(stage, true).unwrap_err().to_string();
        assert!(e.contains(second_reading::FILE), "{e}");
    }
}
