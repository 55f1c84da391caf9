//! The variant benchmark behind `murmur probe --variants FILE`: for each named
//! representation, choose lr and epochs on validation folds of the training tasks (both
//! families; augmentation and post-processing fitted on each fold's own training rows
//! only), then train the seed ensemble on the whole training split and score train,
//! validation, test and a paraphrase file. The test tasks and paraphrases are only scored.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use murmur_policy_api::host::PluginLibrary;
use serde::{Deserialize, Serialize};

use super::augment::{augment, Vocabulary};
use super::config::RepresentationConfig;
use super::pool;
use super::post::Affine;
use super::tuned::tuned_embedder;
use super::RepresentationError;
use crate::catalogue::{Catalogue, Task};
use crate::embedding::Embedder;
use crate::probe::{
    calibrate, family, score, validate_families, Calibration, FamilyKind, FlagCounts, Fold,
    FoldData, FoldFamily, GoalData, GoalDecoder, Manifest, ProbeError, ProbeSettings, SplitScore,
    Validation, MIN_CROSS_FOLDS,
};

/// The `[benchmark]` table: how much work each variant gets.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BenchmarkConfig {
    /// Ensemble members (seeds 0..N) trained on the whole training split per variant.
    #[serde(default = "three")]
    pub seeds: usize,
    /// Learning rates validation chooses from.
    #[serde(default = "default_lrs")]
    pub lrs: Vec<f64>,
    /// Longest schedule validation tries (epochs, sampled every `eval_every`).
    #[serde(default = "default_max_epochs")]
    pub max_epochs: usize,
    /// Validation sampling interval, epochs.
    #[serde(default = "ten")]
    pub eval_every: usize,
    /// Leave-one-template-out folds merged into this many (0 = one per template).
    #[serde(default)]
    pub template_folds: usize,
    /// Leave-one-location-out folds merged into this many (0 = one per location phrase).
    #[serde(default)]
    pub location_folds: usize,
    /// Fold families validation averages over (default: template and location).
    #[serde(default = "default_families")]
    pub families: Vec<FamilyKind>,
    /// The cross family's folds (at least 2; template and location groups paired).
    #[serde(default = "three")]
    pub cross_folds: usize,
    /// Leave-one-word-out folds merged into this many (0 = one per location word).
    #[serde(default)]
    pub word_folds: usize,
    /// Paraphrase file (TSV, relative to the variants file), reported only.
    #[serde(default)]
    pub paraphrases: Option<PathBuf>,
    /// Also choose a spread threshold for flagging on the folds (an ensemble of `seeds` per
    /// fold at the chosen lr/epochs: `seeds` times the validation work) and report flags.
    #[serde(default)]
    pub calibrate: bool,
}

fn default_families() -> Vec<FamilyKind> {
    vec![FamilyKind::Template, FamilyKind::Location]
}
fn three() -> usize {
    3
}
fn ten() -> usize {
    10
}
fn default_lrs() -> Vec<f64> {
    vec![1e-3, 3e-3]
}
fn default_max_epochs() -> usize {
    300
}

impl BenchmarkConfig {
    /// The configured fold families, in `families` order.
    pub fn fold_families(&self, cat: &Catalogue) -> Vec<FoldFamily> {
        let groups = |k: FamilyKind| match k {
            FamilyKind::Template => self.template_folds,
            FamilyKind::Location => self.location_folds,
            FamilyKind::Cross => self.cross_folds,
            FamilyKind::Word => self.word_folds,
        };
        self.families.iter().map(|&k| family(cat, k, groups(k))).collect()
    }

    /// What is wrong with the table, if anything.
    fn problem(&self) -> Option<String> {
        let mut kinds = self.families.clone();
        kinds.sort_by_key(|k| *k as u8);
        kinds.dedup();
        if self.seeds == 0 || self.lrs.is_empty() || self.max_epochs == 0 {
            Some("[benchmark] needs seeds >= 1, lrs and max_epochs".into())
        } else if self.families.is_empty() || kinds.len() != self.families.len() {
            Some("[benchmark] families must name each of \"template\", \"location\", \"cross\", \"word\" at most once, at least one".into())
        } else if self.families.contains(&FamilyKind::Cross) && self.cross_folds < MIN_CROSS_FOLDS {
            Some(format!(
                "[benchmark] cross_folds must be >= {MIN_CROSS_FOLDS} (one fold would leave nothing to train on)"
            ))
        } else {
            None
        }
    }
}

impl Default for BenchmarkConfig {
    fn default() -> Self {
        Self {
            seeds: 3,
            lrs: default_lrs(),
            max_epochs: default_max_epochs(),
            eval_every: 10,
            template_folds: 0,
            location_folds: 0,
            families: default_families(),
            cross_folds: 3,
            word_folds: 0,
            paraphrases: None,
            calibrate: false,
        }
    }
}

/// One named variant.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Variant {
    /// Name in the table.
    pub name: String,
    /// Overrides `benchmark.max_epochs` (augmented variants have more rows per epoch).
    #[serde(default)]
    pub max_epochs: Option<usize>,
    /// The representation.
    #[serde(default)]
    pub representation: RepresentationConfig,
}

/// A variants file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VariantsFile {
    /// Work per variant.
    #[serde(default)]
    pub benchmark: BenchmarkConfig,
    /// The variants, in table order.
    #[serde(rename = "variant")]
    pub variants: Vec<Variant>,
}

impl VariantsFile {
    /// Read and check `path`; the paraphrase path becomes relative to the file's directory.
    pub fn load(path: &Path) -> Result<Self, RepresentationError> {
        let bad = |msg: String| RepresentationError::File { path: path.to_path_buf(), msg };
        let text = std::fs::read_to_string(path).map_err(|e| bad(format!("cannot read: {e}")))?;
        let mut f: Self = toml::from_str(&text).map_err(|e| bad(e.to_string()))?;
        if f.variants.is_empty() {
            return Err(bad("needs at least one [[variant]]".into()));
        }
        if let Some(msg) = f.benchmark.problem() {
            return Err(bad(msg));
        }
        for v in &f.variants {
            v.representation.check().map_err(|e| bad(format!("variant {}: {e}", v.name)))?;
            if v.representation.sense.is_some() {
                // Its folds would score the first reading only: the numbers of no [sense].
                return Err(bad(format!(
                    "variant {}: [sense] re-reads the sentences the stage's flags doubt, which \
                     the benchmark's folds do not do; drop it here, and measure it with \
                     `murmur eval --tasks FILE` on a checkpoint trained with it",
                    v.name
                )));
            }
        }
        if let Some(p) = &f.benchmark.paraphrases {
            let base = path.parent().unwrap_or(Path::new("."));
            f.benchmark.paraphrases = Some(base.join(p));
        }
        Ok(f)
    }
}

/// A variant's scores.
#[derive(Debug, Clone, Serialize)]
pub struct VariantResult {
    /// Variant name.
    pub name: String,
    /// Its representation.
    pub representation: RepresentationConfig,
    /// Augmented rows added to the full training split.
    pub augmented_rows: usize,
    /// The validation sweep (chooses lr, epochs).
    pub validation: Validation,
    /// train (the 396 catalogue tasks), test, paraphrases.
    pub splits: Vec<SplitScore>,
    /// The flag threshold chosen on the folds (`benchmark.calibrate`).
    pub calibration: Option<Calibration>,
    /// Flag counts on test and paraphrases at that threshold.
    pub flags: Vec<(String, FlagCounts)>,
    /// Wall time, seconds.
    pub seconds: f64,
}

/// Already-embedded evaluation splits (plain encoder vectors).
pub struct Split {
    /// `train`, `test`, `paraphrases`.
    pub name: String,
    /// Its tasks.
    pub tasks: Vec<Task>,
}

fn embed_tasks(embedder: &mut Embedder, tasks: &[Task]) -> Result<Vec<f32>, ProbeError> {
    let texts: Vec<&str> = tasks.iter().map(|t| t.command.as_str()).collect();
    Ok(embedder.embed_checked(&texts)?.concat())
}

/// Each task's unseen share when `rep`'s pool reports one.
fn unseen_shares(
    embedder: &mut Embedder,
    rep: &RepresentationConfig,
    tasks: &[Task],
) -> Result<Option<Vec<f64>>, ProbeError> {
    let texts: Vec<&str> = tasks.iter().map(|t| t.command.as_str()).collect();
    Ok(rep.unseen_shares(embedder, &texts)?)
}

fn rep_err(e: RepresentationError) -> ProbeError {
    ProbeError::Invalid(e.to_string())
}

/// Training rows `rows` plus the augmentation from their own vocabulary.
fn training_tasks(cat: &Catalogue, rep: &RepresentationConfig, rows: &[usize]) -> Vec<Task> {
    let aug =
        augment(cat, &Vocabulary::of_rows(cat, rows), &rep.augment.kinds, rep.augment.fraction);
    rows.iter().map(|&i| cat.train()[i].clone()).chain(aug).collect()
}

/// With `encoder.tune` and/or `encoder.attention`: an embedder whose fine-tuned model and
/// pool were fitted on `tasks` alone (so a fold's held-out rows never shape them). Without:
/// `None`, the plain embedder serves.
fn rows_embedder(
    embedder: &mut Embedder,
    rep: &RepresentationConfig,
    tasks: &[Task],
) -> Result<Option<Embedder>, ProbeError> {
    let mut tuned = match &rep.encoder.tune {
        None => None,
        Some(t) => Some(tuned_embedder(embedder, &rep.encoder, t, tasks).map_err(rep_err)?.0),
    };
    let Some(a) = &rep.encoder.attention else { return Ok(tuned) };
    let base = tuned.as_mut().unwrap_or(embedder);
    let (pooled, _) = pool::pooled_embedder(base, &rep.encoder, a, tasks, None).map_err(rep_err)?;
    Ok(Some(pooled))
}

/// A fold's data: its train rows plus augmentation from its own vocabulary, and its
/// held-out rows, both through the pool (if any) and post-processing fitted on the fold's
/// train rows only.
pub(super) fn fold_data(
    cat: &Catalogue,
    rep: &RepresentationConfig,
    embedder: &mut Embedder,
    fold: &Fold,
) -> Result<FoldData, ProbeError> {
    let tasks = training_tasks(cat, rep, &fold.train);
    let val: Vec<Task> = fold.val.iter().map(|&i| cat.train()[i].clone()).collect();
    let mut pooled = rows_embedder(embedder, rep, &tasks)?;
    let emb = pooled.as_mut().unwrap_or(embedder);
    let dim = emb.dim();
    let x = embed_tasks(emb, &tasks)?;
    let goals: Vec<[f64; 2]> = tasks.iter().map(|t| t.goal).collect();
    let post = Affine::fit(&rep.post, &x, dim, &goals).map_err(rep_err)?;
    Ok(FoldData {
        dim,
        train_x: post.apply(&x).map_err(rep_err)?,
        train_goals: goals,
        val_x: post.apply(&embed_tasks(emb, &val)?).map_err(rep_err)?,
        val_goals: val.iter().map(|t| t.goal).collect(),
        val_unseen: unseen_shares(emb, rep, &val)?,
        train_words: words_read(emb, &tasks),
        val_words: words_read(emb, &val),
        places: cat.train().iter().chain(cat.test()).map(|t| t.goal).collect(),
    })
}

/// Each task's words as `embedder` reads them; `None` when its encoder does not say.
pub(crate) fn words_read(embedder: &mut Embedder, tasks: &[Task]) -> Option<Vec<Vec<String>>> {
    let texts: Vec<&str> = tasks.iter().map(|t| t.command.as_str()).collect();
    embedder.read_words(&texts).ok()
}

/// Run one variant. `embedder` must be opened with the variant's encoder settings;
/// `extra` are splits scored after train and test (e.g. paraphrases).
pub fn run_variant(
    lib: &Arc<PluginLibrary>,
    cat: &Catalogue,
    bench: &BenchmarkConfig,
    variant: &Variant,
    embedder: &mut Embedder,
    extra: &[Split],
) -> Result<VariantResult, ProbeError> {
    let started = std::time::Instant::now();
    let rep = &variant.representation;
    let families = bench.fold_families(cat);
    let settings = ProbeSettings {
        epochs: variant.max_epochs.unwrap_or(bench.max_epochs),
        eval_every: bench.eval_every,
        blocks: rep.decoder.blocks,
        bounded: rep.decoder.bounded,
        ..Default::default()
    };
    let validation = validate_families(lib, &settings, &bench.lrs, &families, 0, &mut |fold| {
        fold_data(cat, rep, embedder, fold)
    })?;
    let all: Vec<usize> = (0..cat.train().len()).collect();
    let tasks = training_tasks(cat, rep, &all);
    let mut pooled = rows_embedder(embedder, rep, &tasks)?;
    let emb = pooled.as_mut().unwrap_or(&mut *embedder);
    let dim = emb.dim();
    let x = embed_tasks(emb, &tasks)?;
    let goals: Vec<[f64; 2]> = tasks.iter().map(|t| t.goal).collect();
    let post = Affine::fit(&rep.post, &x, dim, &goals).map_err(rep_err)?;
    let chosen =
        ProbeSettings { lr: validation.best_lr, epochs: validation.best_epochs, ..settings };
    let seeds: Vec<u64> = (0..bench.seeds as u64).collect();
    let mapped = post.apply(&x).map_err(rep_err)?;
    let (mut decoder, _) = GoalDecoder::fit(
        lib,
        &chosen,
        &seeds,
        GoalData { dim, x: &mapped, goals: &goals },
        None,
        Manifest::unsaved(dim, "variant benchmark"),
    )?;
    let mut splits = Vec::new();
    let named = [("train", cat.train()), ("test", cat.test())];
    let all_splits = named
        .iter()
        .map(|(n, t)| (n.to_string(), *t))
        .chain(extra.iter().map(|s| (s.name.clone(), s.tasks.as_slice())));
    // Shares only where flags are counted: with `calibrate`, on the splits after train.
    let mut shares = Vec::new();
    for (i, (name, tasks)) in all_splits.enumerate() {
        let xs = post.apply(&embed_tasks(emb, tasks)?).map_err(rep_err)?;
        splits.push(score(&name, &mut decoder, tasks, &xs)?);
        let counted = bench.calibrate && i > 0;
        shares.push(if counted { unseen_shares(emb, rep, tasks)? } else { None });
    }
    let calibration = if bench.calibrate {
        Some(calibrate(lib, &chosen, &seeds, &families, &mut |fold| {
            fold_data(cat, rep, embedder, fold)
        })?)
    } else {
        None
    };
    let flags = calibration.as_ref().map_or_else(Vec::new, |c| {
        splits
            .iter()
            .zip(&shares)
            .skip(1)
            .map(|(s, u)| (s.name.clone(), FlagCounts::of_split_by(s, c, u.as_deref())))
            .collect()
    });
    Ok(VariantResult {
        calibration,
        flags,
        name: variant.name.clone(),
        representation: rep.clone(),
        augmented_rows: goals.len() - cat.train().len(),
        validation,
        splits,
        seconds: started.elapsed().as_secs_f64(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_variant_files_load_with_unique_names() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        for file in ["../../configs/probe-variants.toml", "../tests/data/probe-variants-ci.toml"] {
            let f = VariantsFile::load(&root.join(file)).unwrap();
            let mut names: Vec<&str> = f.variants.iter().map(|v| v.name.as_str()).collect();
            let n = names.len();
            names.sort_unstable();
            names.dedup();
            assert_eq!(names.len(), n, "{file}: variant names repeat");
            assert!(f.benchmark.paraphrases.as_ref().is_some_and(|p| p.is_file()), "{file}");
        }
    }

    fn load_benchmark(table: &str) -> Result<VariantsFile, RepresentationError> {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("v.toml");
        std::fs::write(&path, format!("[benchmark]\n{table}\n[[variant]]\nname = \"plain\"\n"))
            .unwrap();
        VariantsFile::load(&path)
    }

    #[test]
    fn families_are_built_in_the_order_named() {
        let f = load_benchmark("families = [\"cross\", \"template\"]\ncross_folds = 4").unwrap();
        let fams = f.benchmark.fold_families(&Catalogue::builtin());
        let names: Vec<&str> = fams.iter().map(|f| f.name.as_str()).collect();
        assert_eq!(names, ["cross", "template"]);
        let kinds: Vec<&str> = f.benchmark.families.iter().map(|k| k.name()).collect();
        assert_eq!(kinds, names, "a kind's name is its family's");
        assert_eq!((fams[0].folds.len(), fams[1].folds.len()), (4, 11));
        let default = BenchmarkConfig::default().fold_families(&Catalogue::builtin());
        let names: Vec<&str> = default.iter().map(|f| f.name.as_str()).collect();
        assert_eq!(names, ["template", "location"]);
        let f = load_benchmark("families = [\"word\", \"template\"]\nword_folds = 5").unwrap();
        let fams = f.benchmark.fold_families(&Catalogue::builtin());
        let shape: Vec<(&str, usize)> =
            fams.iter().map(|f| (f.name.as_str(), f.folds.len())).collect();
        assert_eq!(shape, [("word", 5), ("template", 11)]);
        let f = load_benchmark("families = [\"word\"]").unwrap();
        assert_eq!(f.benchmark.fold_families(&Catalogue::builtin())[0].folds.len(), 16);
    }

    #[test]
    fn bad_family_tables_are_refused_with_the_rule() {
        for (table, says) in [
            ("families = []", "at most once, at least one"),
            ("families = [\"cross\", \"cross\"]", "at most once"),
            ("families = [\"word\", \"word\"]", "\"word\" at most once"),
            ("families = [\"cross\"]\ncross_folds = 1", "cross_folds must be >= 2"),
            ("families = [\"crosses\"]", "unknown variant"),
            ("seeds = 0", "seeds >= 1"),
        ] {
            let err = load_benchmark(table).unwrap_err().to_string();
            assert!(err.contains(says) && err.contains("v.toml"), "{table}: {err}");
        }
        // cross_folds is checked only when the cross family is used.
        assert!(load_benchmark("cross_folds = 1").is_ok());
    }
}
