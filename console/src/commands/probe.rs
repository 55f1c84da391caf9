//! `murmur probe`: train the latent-space probe (task vector -> goal) on the training tasks,
//! report mean goal error on train and test tasks (and any `--tasks` file) per task and over
//! seeds, and save the seed ensemble so the console can show where a sentence points.

use std::path::PathBuf;

use murmur_language::catalogue::Catalogue;
use murmur_language::probe::{run_probe, ProbeRun, DEFAULT_EPOCHS, DEFAULT_LR, DEFAULT_SEEDS};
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

/// Run the command.
pub fn run(args: &Args, registry: &Registry) -> anyhow::Result<()> {
    let probe = ProbeRun {
        model: args.model.clone(),
        tasks: args.tasks.clone(),
        seeds: args.seeds,
        lr: args.lr,
        epochs: args.epochs,
        validate: args.validate,
        lrs: args.lrs.clone(),
        save: args.save.clone(),
        no_save: args.no_save,
        calibrate: args.calibrate,
        calibrate_folds: args.calibrate_folds,
        cross_folds: args.cross_folds,
        word_folds: args.word_folds.map(|n| usize::try_from(n).unwrap_or(usize::MAX)),
        flag_spread: args.flag_spread,
    };
    probe.check()?;
    let cat = match &args.catalogue {
        Some(dir) => Catalogue::from_dir(dir)?,
        None => Catalogue::builtin(),
    };
    if let Some(file) = &args.variants {
        return super::probe_variants::run(file, args, &cat, registry);
    }
    let report = run_probe(&probe, &cat, registry)?;
    super::print_report(args.json, &report, |out, r| r.write_text(out))
}
