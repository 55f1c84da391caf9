//! A probe run (`murmur probe`): train the latent-space probe (task vector -> goal) on the
//! training tasks, score it on train and test tasks (and any extra task file) per task and
//! over seeds, optionally choose lr/epochs and a spread flag on validation folds, and save
//! the seed ensemble so the console can show where a sentence points.

use std::io::Write;
use std::path::PathBuf;

use anyhow::Context;
use murmur_policy_api::host::Registry;
use murmur_policy_api::PluginKind;
use serde::Serialize;

use super::{
    calibrate, default_probe_dir, describe_repeats, family, fold_families, plain_fold_data, score,
    validate_families, Calibration, FamilyKind, FlagCounts, FoldFamily, GoalData, GoalDecoder,
    Manifest, ProbeSettings, SplitScore, Validation, CONFIDENCE_FILE, MIN_CROSS_FOLDS,
};
use crate::catalogue::{load_tsv, Catalogue, Task};
use crate::embedding::{Embedder, EmbedderOptions, DEFAULT_ENCODER_PLUGIN};

/// What a probe run does (the options of `murmur probe`).
#[derive(Debug, Clone)]
pub struct ProbeRun {
    /// Sentence-transformers model directory (`None`: the installed default).
    pub model: Option<PathBuf>,
    /// Also score these sentences (a task file).
    pub tasks: Option<PathBuf>,
    /// Seeds (ensemble members) 0..N.
    pub seeds: usize,
    /// AdamW learning rate (without `validate`).
    pub lr: f64,
    /// Training epochs (with `validate`: the longest schedule tried).
    pub epochs: usize,
    /// Choose lr and epochs on validation folds of the training tasks first.
    pub validate: bool,
    /// Learning rates `validate` tries.
    pub lrs: Vec<f64>,
    /// Where to save the ensemble (`None`: the cache's directory for the encoder key).
    pub save: Option<PathBuf>,
    /// Do not save the ensemble.
    pub no_save: bool,
    /// Choose a spread threshold on validation folds (needs `seeds >= 2`).
    pub calibrate: bool,
    /// Folds per family for `calibrate` (0 = all).
    pub calibrate_folds: usize,
    /// Also the cross family in this many folds (0 = not used).
    pub cross_folds: usize,
    /// Also the word family, merged into this many folds.
    pub word_folds: Option<usize>,
    /// Flag sentences whose spread exceeds this many metres (instead of `calibrate`).
    pub flag_spread: Option<f64>,
}

impl ProbeRun {
    /// Refuse settings that cannot run, before anything is embedded or trained.
    pub fn check(&self) -> anyhow::Result<()> {
        anyhow::ensure!(self.seeds > 0, "--seeds must be at least 1");
        anyhow::ensure!(
            !self.calibrate || self.seeds >= 2,
            "--calibrate needs --seeds 2 or more (the flag is the ensemble's spread)"
        );
        anyhow::ensure!(
            self.cross_folds == 0 || self.cross_folds >= MIN_CROSS_FOLDS,
            "--cross-folds {} would leave no training sentences: use {MIN_CROSS_FOLDS} or more, or 0 for none",
            self.cross_folds
        );
        Ok(())
    }
}

/// What a probe run found.
#[derive(Serialize)]
pub struct ProbeReport {
    model_dir: String,
    model_id: String,
    embedding_key: String,
    catalogue: String,
    seeds: Vec<u64>,
    lr: f64,
    epochs: usize,
    validation: Option<Validation>,
    calibration: Option<Calibration>,
    flag_threshold_m: Option<f64>,
    flags: Vec<(String, FlagCounts)>,
    splits: Vec<SplitScore>,
    saved: Option<String>,
    seconds: f64,
}

/// Tasks with their vectors, flat `[n, dim]`.
struct Embedded {
    name: String,
    tasks: Vec<Task>,
    x: Vec<f32>,
}

fn embed(embedder: &mut Embedder, name: &str, tasks: &[Task]) -> anyhow::Result<Embedded> {
    let texts: Vec<&str> = tasks.iter().map(|t| t.command.as_str()).collect();
    let x = embedder.embed(&texts)?.concat();
    Ok(Embedded { name: name.to_string(), tasks: tasks.to_vec(), x })
}

fn goals(e: &Embedded) -> Vec<[f64; 2]> {
    e.tasks.iter().map(|t| t.goal).collect()
}

/// Run `probe` on `cat` (checked first).
pub fn run_probe(
    probe: &ProbeRun,
    cat: &Catalogue,
    registry: &Registry,
) -> anyhow::Result<ProbeReport> {
    let started = std::time::Instant::now();
    probe.check()?;
    let opts = EmbedderOptions { model_dir: probe.model.clone(), ..Default::default() };
    let mut embedder = Embedder::open_with(registry, &opts)?;
    let lib = registry.load(PluginKind::Encoder, DEFAULT_ENCODER_PLUGIN)?;
    let mut splits = vec![
        embed(&mut embedder, "train", cat.train())?,
        embed(&mut embedder, "test", cat.test())?,
    ];
    if let Some(path) = &probe.tasks {
        splits.push(embed(&mut embedder, &path.display().to_string(), &load_tsv(path)?)?);
    }
    for w in embedder.take_warnings() {
        eprintln!("murmur: warning: {w}");
    }
    let dim = embedder.dim();
    let train_goals = goals(&splits[0]);
    let train = GoalData { dim, x: &splits[0].x, goals: &train_goals };
    let mut settings = ProbeSettings { lr: probe.lr, epochs: probe.epochs, ..Default::default() };
    let validation = if probe.validate {
        let families = with_extra(fold_families(cat, 0, 0), cat, probe);
        let v = validate_families(&lib, &settings, &probe.lrs, &families, 0, &mut |f| {
            Ok(plain_fold_data(train, f))
        })?;
        settings.lr = v.best_lr;
        settings.epochs = v.best_epochs;
        Some(v)
    } else {
        None
    };
    let seeds: Vec<u64> = (0..probe.seeds as u64).collect();
    let info = embedder.info().clone();
    let manifest = Manifest {
        format: 1,
        embedding_key: info.cache_key.clone(),
        model_id: info.model_id.clone(),
        dim,
        seeds: seeds.clone(),
        lr: settings.lr,
        epochs: settings.epochs,
        trained_on: cat.source().to_string(),
        train_tasks: cat.train().len(),
    };
    let (mut decoder, _reports) = GoalDecoder::fit(&lib, &settings, &seeds, train, None, manifest)?;
    let scores = splits
        .iter()
        .map(|s| score(&s.name, &mut decoder, &s.tasks, &s.x))
        .collect::<Result<Vec<_>, _>>()?;
    let calibration = if probe.calibrate {
        let merged = fold_families(cat, probe.calibrate_folds, probe.calibrate_folds);
        let families = with_extra(merged, cat, probe);
        Some(calibrate(&lib, &settings, &seeds, &families, &mut |f| Ok(plain_fold_data(train, f)))?)
    } else {
        None
    };
    let threshold = probe.flag_spread.or(calibration.as_ref().map(|c| c.threshold_m));
    let flags = threshold.map_or_else(Vec::new, |t| {
        scores.iter().skip(1).map(|s| (s.name.clone(), FlagCounts::of_split(s, t))).collect()
    });
    let saved = if probe.no_save {
        None
    } else {
        let dir = probe.save.clone().unwrap_or_else(|| default_probe_dir(&info.cache_key));
        decoder
            .save(&dir)
            .with_context(|| format!("saving the goal probe to {}", dir.display()))?;
        if let Some(c) = &calibration {
            let path = dir.join(CONFIDENCE_FILE);
            crate::files::replace_named(&path, serde_json::to_string_pretty(c)?.as_bytes())?;
        }
        Some(dir.display().to_string())
    };
    Ok(ProbeReport {
        model_dir: embedder.model_dir().display().to_string(),
        model_id: info.model_id,
        embedding_key: info.cache_key,
        catalogue: cat.source().to_string(),
        seeds,
        lr: settings.lr,
        epochs: settings.epochs,
        validation,
        calibration,
        flag_threshold_m: threshold,
        flags,
        splits: scores,
        saved,
        seconds: started.elapsed().as_secs_f64(),
    })
}

/// `families` plus the cross family (`--cross-folds`, 0: none) and the word family
/// (`--word-folds`).
fn with_extra(mut families: Vec<FoldFamily>, cat: &Catalogue, probe: &ProbeRun) -> Vec<FoldFamily> {
    if probe.cross_folds > 0 {
        families.push(family(cat, FamilyKind::Cross, probe.cross_folds));
    }
    if let Some(n) = probe.word_folds {
        families.push(family(cat, FamilyKind::Word, n));
    }
    families
}

impl ProbeReport {
    /// The report as text.
    pub fn write_text(&self, out: &mut impl Write) -> std::io::Result<()> {
        let r = self;
        writeln!(
            out,
            "probe: model {} (id {:.12}), catalogue {}",
            r.model_dir, r.model_id, r.catalogue
        )?;
        if let Some(v) = &r.validation {
            writeln!(
                out,
                "validation ({} folds of the training tasks: {}; score = mean over the families):",
                v.folds.len(),
                v.best_per_family.iter().map(|(f, _)| f.as_str()).collect::<Vec<_>>().join(", ")
            )?;
            for c in &v.curves {
                let (best_e, best_v) = c
                    .epochs
                    .iter()
                    .zip(&c.val_mean_m)
                    .min_by(|a, b| a.1.total_cmp(b.1))
                    .map_or((0, f64::NAN), |(e, v)| (*e, *v));
                let last = c.val_mean_m.last().copied().unwrap_or(f64::NAN);
                writeln!(
                    out,
                    "  lr {:<8e} best {best_v:.3} m at epoch {best_e}, {last:.3} m at the end",
                    c.lr
                )?;
            }
            let fams: Vec<String> =
                v.best_per_family.iter().map(|(f, m)| format!("{f} {m:.3} m")).collect();
            writeln!(
                out,
                "  chosen: lr {:e}, {} epochs ({:.3} m: {})",
                v.best_lr,
                v.best_epochs,
                v.best_val_m,
                fams.join(", ")
            )?;
            if let Some(line) = describe_repeats(&v.repeated) {
                writeln!(out, "  {line}")?;
            }
        }
        writeln!(out, "decoder: {} seeds, lr {:e}, {} epochs", r.seeds.len(), r.lr, r.epochs)?;
        writeln!(
            out,
            "{:<12} {:>6} {:>9} {:>8} {:>11}  per seed",
            "split", "tasks", "mean (m)", "std (m)", "ensemble(m)"
        )?;
        for s in &r.splits {
            let per: Vec<String> = s.per_seed_mean_m.iter().map(|v| format!("{v:.3}")).collect();
            let name: String =
                s.name.chars().rev().take(12).collect::<Vec<_>>().into_iter().rev().collect();
            writeln!(
                out,
                "{name:<12} {:>6} {:>9.3} {:>8.3} {:>11.3}  {}",
                s.per_task.len(),
                s.mean_m,
                s.std_m,
                s.ensemble_mean_m,
                per.join(" ")
            )?;
        }
        for s in r.splits.iter().skip(1) {
            writeln!(
                out,
                "\n{}: error (mean over seeds), goal -> ensemble estimate +- spread, flag",
                s.name
            )?;
            for t in &s.per_task {
                let e = &t.estimate;
                let flag = match r.flag_threshold_m {
                    Some(th) if e.spread_m > th => "FLAG",
                    Some(_) => "ok  ",
                    None => "-   ",
                };
                writeln!(
                    out,
                    "  {:>6.3} m  ({:+.2}, {:+.2}) -> ({:+.2}, {:+.2}) +- {:.2}  {flag}  {}",
                    t.mean_error_m,
                    t.goal[0],
                    t.goal[1],
                    e.goal[0],
                    e.goal[1],
                    e.spread_m,
                    t.command
                )?;
            }
        }
        if let Some(th) = r.flag_threshold_m {
            writeln!(out, "\nflag: ensemble spread > {th:.3} m")?;
            let mut rows: Vec<(String, FlagCounts)> = Vec::new();
            if let Some(c) = &r.calibration {
                rows.push(("validation folds (chose it)".into(), c.validation));
            }
            rows.extend(r.flags.iter().cloned());
            for (name, c) in rows {
                writeln!(out, "  {name}: {c}")?;
            }
        }
        if let Some(dir) = &r.saved {
            writeln!(out, "\nsaved the {}-member goal decoder to {dir}", r.seeds.len())?;
        }
        writeln!(out, "({:.1} s)", r.seconds)
    }
}
