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
    /// The sentences, as given.
    pub commands: Vec<String>,
    /// The same sentences in the catalogue's words, as they were read ([`crate::plain`]).
    pub plain: Vec<String>,
    /// Each sentence's unseen share, when the stage's pool reports one.
    pub shares: Option<Vec<f64>>,
    /// The words each was read again without (`[sense]`): flagged as first read, it holds
    /// location words used in a sense the catalogue never shows, and its row and share are
    /// the second reading's. Empty: read once.
    pub set_aside: Vec<Vec<String>>,
    /// Each sentence's words as the encoder read them (the second reading's where it was
    /// read again), when the stage's encoder says.
    pub words: Option<Vec<Vec<String>>>,
    /// A second reading the sense check offered and that was not taken, where it points at
    /// another place than the reading used (with place words only).
    pub other: Vec<Option<OtherReading>>,
}

/// A reading without words the sense check finds used in another sense, not taken.
#[derive(Debug, Clone, PartialEq)]
pub struct OtherReading {
    /// Where it points, `[north, east]`.
    pub goal: [f64; 2],
    /// The words it leaves out.
    pub without: Vec<String>,
}

impl OtherReading {
    /// Why a sentence with this other reading is asked about.
    pub fn doubt(&self) -> String {
        let words: Vec<String> = self.without.iter().map(|w| format!("\"{w}\"")).collect();
        format!(
            "read without {} (used in another sense?) it points at ({:+.2} N, {:+.2} E) instead",
            words.join(", "),
            self.goal[0],
            self.goal[1]
        )
    }
}

impl Reading {
    /// Why the place words doubt each sentence (`None`: they do not), with `places`; `None`
    /// when the encoder did not say which words it read.
    pub fn place_doubts(
        &self,
        places: &crate::place_words::PlaceWords,
    ) -> Option<Vec<Option<String>>> {
        let words = self.words.as_ref()?;
        let rows = self.table.vectors.chunks_exact(self.table.dim);
        let doubts = words.iter().zip(rows).zip(&self.other).zip(&self.plain).map(
            |(((w, row), other), plain)| {
                let goal = [f64::from(row[0]), f64::from(row[1])];
                places
                    .verdict(w, goal)
                    .doubt()
                    .or_else(|| other.as_ref().map(OtherReading::doubt))
                    .or_else(|| crate::relations::doubt_plain(plain))
            },
        );
        Some(doubts.collect())
    }
}

/// Second readings offered and not taken, by row.
type Others = Vec<(usize, OtherReading)>;

/// Flagged rows the reader leaves words out of: their indices, the words set aside, the
/// stage's outputs for them, and their unseen shares and words read, as re-read.
struct Reread {
    rows: Vec<usize>,
    aside: Vec<Vec<String>>,
    outputs: Vec<f32>,
    shares: Option<Vec<f64>>,
    words: Option<Vec<Vec<String>>>,
}

impl Reread {
    /// Only its rows at positions `keep` (`dim`-wide outputs).
    fn select(&self, keep: &[usize], dim: usize) -> Self {
        let pick = |v: &Vec<Vec<String>>| keep.iter().map(|&k| v[k].clone()).collect();
        Self {
            rows: keep.iter().map(|&k| self.rows[k]).collect(),
            aside: pick(&self.aside),
            outputs: keep
                .iter()
                .flat_map(|&k| self.outputs[k * dim..(k + 1) * dim].to_vec())
                .collect(),
            shares: self.shares.as_ref().map(|s| keep.iter().map(|&k| s[k]).collect()),
            words: self.words.as_ref().map(pick),
        }
    }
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
    /// the flagged sentences read again, each first put in the catalogue's words
    /// ([`crate::plain`]); the reading keeps the sentences as given.
    pub fn read(&mut self, tasks: &[Task]) -> anyhow::Result<Reading> {
        let plain: Vec<Task> = tasks
            .iter()
            .map(|t| Task { command: crate::plain::plain(&t.command).into_owned(), goal: t.goal })
            .collect();
        let mut reading = self.read_plain(&plain)?;
        let given = tasks.iter().map(|t| t.command.clone()).collect();
        reading.plain = std::mem::replace(&mut reading.commands, given);
        Ok(reading)
    }

    /// [`Self::read`] of sentences already plain: `commands` holds them, `plain` is left for
    /// `read` to fill.
    fn read_plain(&mut self, tasks: &[Task]) -> anyhow::Result<Reading> {
        let (table, commands) = table(&mut self.embedder, tasks)?;
        let Some(dim) = self.stage.as_ref().map(Representation::dim) else {
            let set_aside = vec![Vec::new(); commands.len()];
            let other = vec![None; commands.len()];
            let plain = Vec::new();
            return Ok(Reading {
                table,
                commands,
                plain,
                shares: None,
                set_aside,
                words: None,
                other,
            });
        };
        let texts: Vec<&str> = commands.iter().map(String::as_str).collect();
        let mut shares = self.unseen_shares(&texts)?;
        let mut words = self.words_read(&texts);
        let mut x = self.apply_stage(table.vectors)?;
        let mut set_aside = vec![Vec::new(); texts.len()];
        let doubted = self.doubted(&x, shares.as_deref(), words.as_deref());
        // With place words the sense check is place evidence too: every sentence is offered
        // it, and a second reading is taken where the first was doubted or where the words
        // it keeps agree with the goal it reads.
        let asked = match self.place_words() {
            Some(_) => (0..texts.len()).collect(),
            None => doubted.clone(),
        };
        let mut other = vec![None; texts.len()];
        let reread = self.reread(&texts, &asked)?.map(|r| self.taken(r, &doubted, &x, dim));
        if let Some((r, others)) = reread {
            for (i, o) in others {
                other[i] = Some(o);
            }
            splice(&mut x, dim, &r.rows, &r.outputs);
            for (k, (&i, aside)) in r.rows.iter().zip(r.aside).enumerate() {
                set_aside[i] = aside;
                if let (Some(all), Some(again)) = (&mut shares, &r.shares) {
                    all[i] = again[k];
                }
                if let (Some(all), Some(again)) = (&mut words, &r.words) {
                    all[i] = again[k].clone();
                }
            }
        }
        let vectors: Vec<Vec<f32>> = x.chunks(dim).map(<[f32]>::to_vec).collect();
        let table = TaskTable::new(&vectors, table.goals)?;
        Ok(Reading { table, commands, plain: Vec::new(), shares, set_aside, words, other })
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

    /// The stage's place words, when its calibration uses them.
    fn place_words(&self) -> Option<&crate::place_words::PlaceWords> {
        self.stage.as_ref()?.calibration()?.places.as_ref()
    }

    /// Split the second readings `r` into those taken (the rows `doubted` as first read) and
    /// the others that point at another place than the first reading `x` (`dim`-wide rows
    /// of goal and spread): offered, not taken.
    fn taken(&self, r: Reread, doubted: &[usize], x: &[f32], dim: usize) -> (Reread, Others) {
        let goal = |v: &[f32], i: usize| [f64::from(v[i * dim]), f64::from(v[i * dim + 1])];
        let mut others = Vec::new();
        if let Some(places) = self.place_words() {
            for (k, &i) in r.rows.iter().enumerate().filter(|(_, i)| !doubted.contains(i)) {
                let (first, second) = (goal(x, i), goal(&r.outputs, k));
                if places.nearest(first) != places.nearest(second) {
                    others.push((i, OtherReading { goal: second, without: r.aside[k].clone() }));
                }
            }
        }
        let keep: Vec<usize> =
            (0..r.rows.len()).filter(|&k| doubted.contains(&r.rows[k])).collect();
        let taken = r.select(&keep, dim);
        (taken, others)
    }

    /// Each sentence's words as the stage's encoder reads them; `None` when it does not say.
    pub fn words_read(&mut self, commands: &[&str]) -> Option<Vec<Vec<String>>> {
        self.embedder.read_words(commands).ok()
    }

    /// The rows of the stage's `outputs` its flags doubt, when it re-reads them (`[sense]`
    /// and a calibration); none otherwise.
    fn doubted(
        &self,
        outputs: &[f32],
        shares: Option<&[f64]>,
        words: Option<&[Vec<String>]>,
    ) -> Vec<usize> {
        let calibration: Option<&Calibration> = self.stage.as_ref().and_then(|s| s.calibration());
        match (&self.reader, calibration) {
            (Some(_), Some(c)) => {
                let doubts = c.place_doubts(outputs, words);
                flagged_rows(outputs, shares, doubts.as_deref(), c)
            }
            _ => Vec::new(),
        }
    }

    /// The second reading (never cached) of the rows of `outputs` (the stage's, with
    /// `shares` and `words`) that it doubts: how many were read differently, or `None` when
    /// it doubts none (`murmur bench representation` times it).
    pub fn reread_doubted(
        &mut self,
        texts: &[&str],
        outputs: &[f32],
        shares: Option<&[f64]>,
        words: Option<&[Vec<String>]>,
    ) -> anyhow::Result<Option<usize>> {
        let doubted = self.doubted(outputs, shares, words);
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
        let left_out = reader.set_aside(&asked).context("the words set aside ([sense])")?;
        let (rows, aside): (Vec<usize>, Vec<Vec<String>>) =
            doubted.iter().copied().zip(left_out).filter(|(_, w)| !w.is_empty()).unzip();
        if rows.is_empty() {
            return Ok(None);
        }
        let changed: Vec<&str> = rows.iter().map(|&i| texts[i]).collect();
        let vectors = reader.encode_uncached(&changed)?.concat();
        let outputs = stage.apply(&vectors).context("the task representation, re-read")?;
        let shares = stage.config().unseen_shares(reader, &changed).context("the unseen share")?;
        let words = reader.read_words(&changed).ok();
        Ok(Some(Reread { rows, aside, outputs, shares, words }))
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
