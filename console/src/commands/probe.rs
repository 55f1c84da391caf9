//! `murmur probe`: train the latent-space probe (task vector -> goal) on the training tasks,
//! report mean goal error on train and test tasks (and any `--tasks` file) per task and over
//! seeds, and save the seed ensemble so the console can show where a sentence points.

use std::io::Write;
use std::path::PathBuf;

use anyhow::Context;
use murmur_policy_api::PluginKind;
use serde::Serialize;

use murmur_language::catalogue::{load_tsv, Catalogue, Task};
use murmur_language::embedding::{Embedder, EmbedderOptions, DEFAULT_ENCODER_PLUGIN};
use murmur_language::probe::{
    calibrate, default_probe_dir, describe_repeats, family, fold_families, plain_fold_data, score,
    validate_families, Calibration, FamilyKind, FlagCounts, FoldFamily, GoalData, GoalDecoder,
    Manifest, ProbeSettings, SplitScore, Validation, CONFIDENCE_FILE, DEFAULT_EPOCHS, DEFAULT_LR,
    DEFAULT_SEEDS, MIN_CROSS_FOLDS,
};
use murmur_policy_api::host::Registry;

/// Options of `murmur probe`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Sentence-transformers model directory (default: the installed MiniLM).
    #[arg(long, value_name = "DIR")]
    pub model: Option<PathBuf>,
    /// Task catalogue directory (default: the built-in one, configs/tasks).
    #[arg(long, value_name = "DIR")]
    pub catalogue: Option<PathBuf>,
    /// Also score these sentences: `command<TAB>goal_north_m<TAB>goal_east_m` lines.
    #[arg(long, value_name = "FILE")]
    pub tasks: Option<PathBuf>,
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
    /// Seeds (ensemble members) 0..N.
    #[arg(long, default_value_t = DEFAULT_SEEDS)]
    pub seeds: usize,
    /// AdamW learning rate.
    #[arg(long, default_value_t = DEFAULT_LR)]
    pub lr: f64,
    /// Training epochs (with --validate: the longest schedule tried).
    #[arg(long, default_value_t = DEFAULT_EPOCHS)]
    pub epochs: usize,
    /// Choose lr and epochs on leave-one-template-out and leave-one-location-out folds of the
    /// training tasks first (the test tasks play no part), then train with the choice.
    #[arg(long)]
    pub validate: bool,
    /// Learning rates tried by --validate.
    #[arg(long, value_delimiter = ',', default_value = "1e-4,3e-4,1e-3,3e-3")]
    pub lrs: Vec<f64>,
    /// Where to save the trained ensemble (default: $MURMUR_CACHE/probes/<encoder key>).
    #[arg(long, value_name = "DIR")]
    pub save: Option<PathBuf>,
    /// Do not save the ensemble.
    #[arg(long)]
    pub no_save: bool,
    /// Choose a spread threshold for flagging sentences on validation folds of the training
    /// tasks (an ensemble of --seeds members per fold; needs --seeds >= 2), print a `flag`
    /// column and how often it flags bad (> 0.5 m off) and good decodes.
    #[arg(long)]
    pub calibrate: bool,
    /// Folds per family for --calibrate (merged leave-one-template/location-out; 0 = all).
    #[arg(long, default_value_t = 3)]
    pub calibrate_folds: usize,
    /// With --validate and --calibrate, also the cross family (a template and a location held
    /// out together, scored on their crossings) in this many folds (>= 2; 0 = not used).
    #[arg(long, default_value_t = 0, value_name = "N")]
    pub cross_folds: usize,
    /// With --validate and --calibrate, also the word family (every sentence with one word of
    /// the location phrases held out), its 16 folds merged into N (16 or more: one per word;
    /// too few can hold out every sentence, which is refused).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    pub word_folds: Option<u64>,
    /// Flag sentences whose ensemble spread exceeds this many metres (instead of --calibrate).
    #[arg(long, value_name = "M")]
    pub flag_spread: Option<f64>,
    /// Benchmark the representation variants in this TOML file (see
    /// configs/probe-variants.toml) instead: validation chooses lr/epochs per variant, then
    /// train, validation, test and paraphrase (--tasks, or the file's own) error per variant.
    #[arg(long, value_name = "FILE")]
    pub variants: Option<PathBuf>,
    /// With --variants: run only the variants of these names (repeat or comma-separate).
    #[arg(long, value_name = "NAME", value_delimiter = ',', requires = "variants")]
    pub only: Vec<String>,
}

#[derive(Serialize)]
struct Report {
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

/// Run the command.
pub fn run(args: &Args, registry: &Registry) -> anyhow::Result<()> {
    let started = std::time::Instant::now();
    anyhow::ensure!(args.seeds > 0, "--seeds must be at least 1");
    anyhow::ensure!(
        !args.calibrate || args.seeds >= 2,
        "--calibrate needs --seeds 2 or more (the flag is the ensemble's spread)"
    );
    anyhow::ensure!(
        args.cross_folds == 0 || args.cross_folds >= MIN_CROSS_FOLDS,
        "--cross-folds {} would leave no training sentences: use {MIN_CROSS_FOLDS} or more, or 0 for none",
        args.cross_folds
    );
    let cat = match &args.catalogue {
        Some(dir) => Catalogue::from_dir(dir)?,
        None => Catalogue::builtin(),
    };
    if let Some(file) = &args.variants {
        return super::probe_variants::run(file, args, &cat, registry);
    }
    let opts = EmbedderOptions { model_dir: args.model.clone(), ..Default::default() };
    let mut embedder = Embedder::open_with(registry, &opts)?;
    let lib = registry.load(PluginKind::Encoder, DEFAULT_ENCODER_PLUGIN)?;
    let mut splits = vec![
        embed(&mut embedder, "train", cat.train())?,
        embed(&mut embedder, "test", cat.test())?,
    ];
    if let Some(path) = &args.tasks {
        splits.push(embed(&mut embedder, &path.display().to_string(), &load_tsv(path)?)?);
    }
    for w in embedder.take_warnings() {
        eprintln!("murmur: warning: {w}");
    }
    let dim = embedder.dim();
    let train_goals = goals(&splits[0]);
    let train = GoalData { dim, x: &splits[0].x, goals: &train_goals };
    let mut settings = ProbeSettings { lr: args.lr, epochs: args.epochs, ..Default::default() };
    let validation = if args.validate {
        let families = with_extra(fold_families(&cat, 0, 0), &cat, args);
        let v = validate_families(&lib, &settings, &args.lrs, &families, 0, &mut |f| {
            Ok(plain_fold_data(train, f))
        })?;
        settings.lr = v.best_lr;
        settings.epochs = v.best_epochs;
        Some(v)
    } else {
        None
    };
    let seeds: Vec<u64> = (0..args.seeds as u64).collect();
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
    let calibration = if args.calibrate {
        let merged = fold_families(&cat, args.calibrate_folds, args.calibrate_folds);
        let families = with_extra(merged, &cat, args);
        Some(calibrate(&lib, &settings, &seeds, &families, &mut |f| Ok(plain_fold_data(train, f)))?)
    } else {
        None
    };
    let threshold = args.flag_spread.or(calibration.as_ref().map(|c| c.threshold_m));
    let flags = threshold.map_or_else(Vec::new, |t| {
        scores.iter().skip(1).map(|s| (s.name.clone(), FlagCounts::of_split(s, t))).collect()
    });
    let saved = if args.no_save {
        None
    } else {
        let dir = args.save.clone().unwrap_or_else(|| default_probe_dir(&info.cache_key));
        decoder
            .save(&dir)
            .with_context(|| format!("saving the goal probe to {}", dir.display()))?;
        if let Some(c) = &calibration {
            let path = dir.join(CONFIDENCE_FILE);
            murmur_language::files::replace_named(
                &path,
                serde_json::to_string_pretty(c)?.as_bytes(),
            )?;
        }
        Some(dir.display().to_string())
    };
    let report = Report {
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
    };
    super::print_report(args.json, &report, print_text)
}

/// `families` plus the cross family (`--cross-folds`, 0: none) and the word family
/// (`--word-folds`).
fn with_extra(mut families: Vec<FoldFamily>, cat: &Catalogue, args: &Args) -> Vec<FoldFamily> {
    if args.cross_folds > 0 {
        families.push(family(cat, FamilyKind::Cross, args.cross_folds));
    }
    if let Some(n) = args.word_folds {
        families.push(family(cat, FamilyKind::Word, usize::try_from(n).unwrap_or(usize::MAX)));
    }
    families
}

fn print_text(out: &mut impl Write, r: &Report) -> std::io::Result<()> {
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
                t.mean_error_m, t.goal[0], t.goal[1], e.goal[0], e.goal[1], e.spread_m, t.command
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
