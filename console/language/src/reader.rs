//! Sentences to policy task vectors ([`SentenceReader`]): the sentence encoder, then the
//! representation stage when the config has one, and with the stage's `[sense]` a second
//! reading of the sentences its flags doubt, without the location words used in a sense the
//! catalogue never shows (`representation::sense`). Training, evaluation and the console
//! share it, so a sentence means the same vector everywhere.

use std::path::Path;

use anyhow::Context;
use murmur_policy_api::PluginKind;

use crate::catalogue::{Catalogue, Task};
use crate::embedding::{Embedder, DEFAULT_ENCODER_PLUGIN};
use crate::probe::Calibration;
use crate::representation::{flagged_rows, splice, Representation, STAGE_FILE};
use crate::tasks_config::{table, TasksConfig};
use crate::TaskTable;
use murmur_policy_api::host::Registry;

/// Sentences to policy task vectors, the same way everywhere.
#[derive(Debug)]
pub struct SentenceReader {
    embedder: Embedder,
    stage: Option<Representation>,
    /// With `[sense]`: the encoder that re-reads the sentences the stage's flags doubt,
    /// without the location words used in a sense the catalogue never shows.
    reader: Option<Embedder>,
}

/// How [`SentenceReader::read`] read some sentences.
#[derive(Debug)]
pub struct Reading {
    /// The policy's task vectors (the stage's output, unstandardised) and the goals.
    pub table: TaskTable,
    /// The sentences.
    pub commands: Vec<String>,
    /// Each sentence's unseen share, when the stage's pool reports one.
    pub shares: Option<Vec<f64>>,
    /// The words each was read again without (`[sense]`): flagged as first read, it holds
    /// location words used in a sense the catalogue never shows, and its row and share are
    /// the second reading's. Empty: read once.
    pub set_aside: Vec<Vec<String>>,
}

/// Flagged rows the reader leaves words out of: their indices, the words, the stage's
/// outputs for them and their unseen shares as re-read.
struct Reread {
    rows: Vec<usize>,
    words: Vec<Vec<String>>,
    outputs: Vec<f32>,
    shares: Option<Vec<f64>>,
}

/// Sub-directory of a checkpoint holding the fitted representation stage.
pub const REPRESENTATION_DIR: &str = "representation";

impl SentenceReader {
    /// Open the encoder `cfg` names. With a representation stage: load it from `saved` (a
    /// checkpoint's `representation/`) when that exists, else fit it on `cat`'s training split.
    pub fn open(
        registry: &Registry,
        cfg: &TasksConfig,
        cat: &Catalogue,
        saved: Option<&Path>,
    ) -> anyhow::Result<Self> {
        let Some(rep) = &cfg.representation else {
            let embedder = Embedder::open(registry, cfg.model_dir.as_deref())?;
            return Ok(Self { embedder, stage: None, reader: None });
        };
        let lib = registry.load(PluginKind::Encoder, DEFAULT_ENCODER_PLUGIN)?;
        let (embedder, stage) = match saved.filter(|d| d.join(STAGE_FILE).is_file()) {
            Some(dir) => {
                let stage = Representation::load(dir, &lib)?;
                if stage.config() != rep {
                    anyhow::bail!(
                        "{} was fitted with other [tasks.representation] settings than the config's",
                        dir.display()
                    );
                }
                let opts = rep.embedder_options(cfg.model_dir.clone(), stage.pool());
                let embedder = Embedder::open_with(registry, &opts)?;
                if embedder.info().cache_key != stage.embedding_key() {
                    anyhow::bail!(
                        "{} was fitted on vectors of another encoder (key {:.12}, this one gives {:.12}): \
                         use the model it was fitted with, or train again",
                        dir.display(),
                        stage.embedding_key(),
                        embedder.info().cache_key
                    );
                }
                (embedder, stage)
            }
            None => {
                let mut embedder = Embedder::open_with(
                    registry,
                    &rep.embedder_options(cfg.model_dir.clone(), None),
                )?;
                // Minutes at most, but silent work that long looks like a hang.
                eprintln!(
                    "murmur: fitting the task representation on {} training tasks (output {:?}, {} decoder members{}{}) ...",
                    cat.train().len(),
                    rep.output,
                    rep.decoder.seeds,
                    if rep.encoder.attention.is_some() { ", attention pool" } else { "" },
                    rep.flags.as_ref().map_or(String::new(), |f| format!(
                        ", flag threshold on {} + {} folds",
                        f.folds, f.folds
                    ))
                );
                let t0 = std::time::Instant::now();
                let stage = Representation::fit(rep, cat, &mut embedder, &lib)
                    .context("fitting the task representation on the training tasks")?;
                eprintln!(
                    "murmur: task representation fitted in {:.0} s{}",
                    t0.elapsed().as_secs_f64(),
                    stage.calibration().map_or(String::new(), describe_calibration)
                );
                (embedder, stage)
            }
        };
        let reader = match (&rep.sense, stage.pool()) {
            (Some(_), Some(pool)) => Some(
                embedder
                    .reopen(&rep.encoder.to_reader_toml(pool))
                    .context("opening the encoder that re-reads doubted sentences ([sense])")?,
            ),
            _ => None,
        };
        Ok(Self { embedder, stage: Some(stage), reader })
    }

    /// The encoder's content hash.
    pub fn model_id(&self) -> &str {
        self.embedder.model_id()
    }

    /// The fitted stage, if any (saved beside checkpoints).
    pub fn stage(&self) -> Option<&Representation> {
        self.stage.as_ref()
    }

    /// Read `tasks`: the stage's rows, each sentence's unseen share, and (with `[sense]`)
    /// the flagged sentences read again.
    pub fn read(&mut self, tasks: &[Task]) -> anyhow::Result<Reading> {
        let (table, commands) = table(&mut self.embedder, tasks)?;
        let Some(dim) = self.stage.as_ref().map(Representation::dim) else {
            let set_aside = vec![Vec::new(); commands.len()];
            return Ok(Reading { table, commands, shares: None, set_aside });
        };
        let texts: Vec<&str> = commands.iter().map(String::as_str).collect();
        let mut shares = self.unseen_shares(&texts)?;
        let mut x = self.apply_stage(table.vectors)?;
        let mut set_aside = vec![Vec::new(); texts.len()];
        let doubted = self.doubted(&x, shares.as_deref());
        if let Some(r) = self.reread(&texts, &doubted)? {
            splice(&mut x, dim, &r.rows, &r.outputs);
            for (k, (&i, words)) in r.rows.iter().zip(r.words).enumerate() {
                set_aside[i] = words;
                if let (Some(all), Some(again)) = (&mut shares, &r.shares) {
                    all[i] = again[k];
                }
            }
        }
        let vectors: Vec<Vec<f32>> = x.chunks(dim).map(<[f32]>::to_vec).collect();
        let table = TaskTable::new(&vectors, table.goals)?;
        Ok(Reading { table, commands, shares, set_aside })
    }

    /// Encode `tasks` into a table (and their sentences), as [`Self::read`] does.
    pub fn table(&mut self, tasks: &[Task]) -> anyhow::Result<(TaskTable, Vec<String>)> {
        let r = self.read(tasks)?;
        Ok((r.table, r.commands))
    }

    /// Each sentence's unseen share as first read, when the stage's pool keeps its
    /// vocabulary ([`crate::representation::RepresentationConfig::reports_unseen`]); `None`
    /// otherwise.
    pub fn unseen_shares(&mut self, commands: &[&str]) -> anyhow::Result<Option<Vec<f64>>> {
        let Some(stage) = &self.stage else { return Ok(None) };
        stage.config().unseen_shares(&mut self.embedder, commands).context("the unseen share")
    }

    /// The rows of the stage's `outputs` its flags doubt, when it re-reads them (`[sense]`
    /// and a calibration); none otherwise.
    fn doubted(&self, outputs: &[f32], shares: Option<&[f64]>) -> Vec<usize> {
        let calibration: Option<&Calibration> = self.stage.as_ref().and_then(|s| s.calibration());
        match (&self.reader, calibration) {
            (Some(_), Some(c)) => flagged_rows(outputs, shares, c),
            _ => Vec::new(),
        }
    }

    /// The second reading (never cached) of the rows of `outputs` (the stage's, with
    /// `shares`) that it doubts: how many were read differently, or `None` when it doubts
    /// none (`murmur bench representation` times it).
    pub fn reread_doubted(
        &mut self,
        texts: &[&str],
        outputs: &[f32],
        shares: Option<&[f64]>,
    ) -> anyhow::Result<Option<usize>> {
        let doubted = self.doubted(outputs, shares);
        if doubted.is_empty() {
            return Ok(None);
        }
        Ok(Some(self.reread(texts, &doubted)?.map_or(0, |r| r.rows.len())))
    }

    /// The `doubted` rows the reader leaves words out of, read again through the stage.
    fn reread(&mut self, texts: &[&str], doubted: &[usize]) -> anyhow::Result<Option<Reread>> {
        let (Some(stage), Some(reader)) = (&mut self.stage, &mut self.reader) else {
            return Ok(None);
        };
        if doubted.is_empty() {
            return Ok(None);
        }
        // The plugin says what it leaves out, so a sentence that loses no word keeps its first
        // reading exactly, and only those that lose one are encoded again.
        let asked: Vec<&str> = doubted.iter().map(|&i| texts[i]).collect();
        let aside = reader.set_aside(&asked).context("the words set aside ([sense])")?;
        let (rows, words): (Vec<usize>, Vec<Vec<String>>) =
            doubted.iter().copied().zip(aside).filter(|(_, w)| !w.is_empty()).unzip();
        if rows.is_empty() {
            return Ok(None);
        }
        let changed: Vec<&str> = rows.iter().map(|&i| texts[i]).collect();
        let vectors = reader.encode_uncached(&changed)?.concat();
        let outputs = stage.apply(&vectors).context("the task representation, re-read")?;
        let shares = stage.config().unseen_shares(reader, &changed).context("the unseen share")?;
        Ok(Some(Reread { rows, words, outputs, shares }))
    }

    /// Whether its stage's pool reports each sentence's unseen share.
    pub fn reports_unseen(&self) -> bool {
        self.stage.as_ref().is_some_and(|s| s.config().reports_unseen())
    }

    /// Encoder vectors `[n, dim]` of `texts` computed afresh, bypassing the cache: what a
    /// sentence nobody typed before costs (`murmur bench representation`).
    pub fn embed_uncached(&mut self, texts: &[&str]) -> anyhow::Result<Vec<f32>> {
        Ok(self.embedder.encode_uncached(texts)?.concat())
    }

    /// The stage applied to encoder vectors `[n, dim]` (returned unchanged without one).
    pub fn apply_stage(&mut self, x: Vec<f32>) -> anyhow::Result<Vec<f32>> {
        match &mut self.stage {
            Some(stage) => stage.apply(&x).context("the task representation"),
            None => Ok(x),
        }
    }

    /// Save the stage (if any) into `dir/representation`.
    pub fn save(&self, dir: &Path) -> anyhow::Result<()> {
        if let Some(stage) = &self.stage {
            stage.save(&dir.join(REPRESENTATION_DIR))?;
        }
        Ok(())
    }
}

/// "; flag threshold 0.144 m (folds: flagged 100 / 100 decoding > 0.5 m off, 3 / 692 within)".
fn describe_calibration(c: &Calibration) -> String {
    format!("; {} (folds: {})", c.rule(), c.validation)
}
