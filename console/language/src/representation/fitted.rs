//! Parts the encoder plugin fits on training sentences (an attention pool, a fine-tuned
//! model) kept in the cache under a key of everything that made them (the base encoder,
//! the settings, the sentences and goals), so a refit of the same stage or fold reuses them.
//! Each is fitted under a temporary name and renamed, so the cache never holds half of one;
//! one the encoder refuses to open (a damaged file) is deleted and fitted again, once. A hit
//! marks the part used, so `murmur cache prune` removes the longest unused first.

use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};

use super::RepresentationError;
use crate::catalogue::Task;
use crate::embedding::store::{mark_used, remove_dir};
use crate::embedding::{EmbedError, Embedder};

/// A plugin fitting call: (embedder, config, texts, goals, output dir) -> report.
pub(super) type FitCall =
    fn(&mut Embedder, &str, &[&str], &[f32], &Path) -> Result<String, EmbedError>;

/// What to fit and where it is cached.
pub(super) struct CachedFit<'a> {
    /// Cache directory for this kind of part.
    pub root: PathBuf,
    /// The plugin's TOML for the fit.
    pub config: &'a str,
    /// A file the finished part holds (its presence means complete).
    pub done_file: &'a str,
    /// What the part is, for messages.
    pub what: &'a str,
    /// The plugin entry that fits it.
    pub fit: FitCall,
}

impl CachedFit<'_> {
    /// The part fitted on `tasks` with `embedder`, from the cache when it was fitted before;
    /// returns its directory.
    pub fn dir(
        &self,
        embedder: &mut Embedder,
        tasks: &[Task],
    ) -> Result<PathBuf, RepresentationError> {
        let mut h = Sha256::new();
        h.update(embedder.info().cache_key.as_bytes());
        h.update(self.config.as_bytes());
        for t in tasks {
            h.update(format!("{}\t{:?}\n", t.command, t.goal).as_bytes());
        }
        let key: String = h.finalize().iter().take(16).map(|b| format!("{b:02x}")).collect();
        let dir = self.root.join(key);
        if dir.join(self.done_file).is_file() {
            mark_used(&dir);
            return Ok(dir);
        }
        let texts: Vec<&str> = tasks.iter().map(|t| t.command.as_str()).collect();
        let goals: Vec<f32> =
            tasks.iter().flat_map(|t| [t.goal[0] as f32, t.goal[1] as f32]).collect();
        // A hidden name of its own, so cache listings skip a fit under way.
        let tmp = crate::files::temp_beside(&dir);
        (self.fit)(embedder, self.config, &texts, &goals, &tmp)?;
        if std::fs::rename(&tmp, &dir).is_err() {
            // Another process fitted the same part meanwhile: theirs is as good.
            let _ = std::fs::remove_dir_all(&tmp);
            if !dir.join(self.done_file).is_file() {
                let msg = format!("cannot move the fitted {} into the cache", self.what);
                return Err(file_err(&dir, msg));
            }
        }
        Ok(dir)
    }

    /// `open` on the part fitted on `tasks`, and its directory; a cached part that does not
    /// open is deleted and fitted again, once.
    pub fn open(
        &self,
        embedder: &mut Embedder,
        tasks: &[Task],
        open: impl Fn(&Embedder, &Path) -> Result<Embedder, EmbedError>,
    ) -> Result<(Embedder, PathBuf), RepresentationError> {
        self.open_prepared(embedder, tasks, |_| Ok(()), open)
    }

    /// [`Self::open`], with `prepare` run on the part's directory before each `open` (for a
    /// file the host keeps beside the part). Its error is returned as it is: a file that
    /// cannot be written is not a damaged part, so it must not cost the part a refit.
    pub fn open_prepared(
        &self,
        embedder: &mut Embedder,
        tasks: &[Task],
        prepare: impl Fn(&Path) -> Result<(), RepresentationError>,
        open: impl Fn(&Embedder, &Path) -> Result<Embedder, EmbedError>,
    ) -> Result<(Embedder, PathBuf), RepresentationError> {
        let dir = self.dir(embedder, tasks)?;
        prepare(&dir)?;
        match open(embedder, &dir) {
            Ok(opened) => Ok((opened, dir)),
            Err(e) => {
                eprintln!(
                    "murmur: the cached {} {} does not load ({e}); fitting it again",
                    self.what,
                    dir.display()
                );
                remove_dir(&dir).map_err(|r| {
                    file_err(&dir, format!("does not load ({e}) and cannot be removed: {r}"))
                })?;
                let dir = self.dir(embedder, tasks)?;
                prepare(&dir)?;
                Ok((open(embedder, &dir)?, dir))
            }
        }
    }
}

/// A file error naming `path`.
pub(super) fn file_err(path: &Path, msg: String) -> RepresentationError {
    RepresentationError::File { path: path.to_path_buf(), msg }
}
