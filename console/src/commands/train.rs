//! `murmur train`: offline training from a dataset, with checkpoints and resume.

use std::path::PathBuf;

use murmur_pipeline::training::{train, TrainOptions};

/// Options of `murmur train`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Training config (TOML; see configs/ci.toml and configs/paper.toml).
    #[arg(long)]
    pub config: PathBuf,
    /// Run directory: metrics.jsonl, checkpoints/, latest, plots/.
    #[arg(long)]
    pub out: PathBuf,
    /// Continue from the newest checkpoint in --out (after a crash or kill).
    #[arg(long)]
    pub resume: bool,
    /// Dataset file, overriding `[data] dataset` in the config.
    #[arg(long)]
    pub dataset: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// Run the command.
pub fn run(args: &Args, registry: &murmur_policy_api::host::Registry) -> anyhow::Result<()> {
    let opts = TrainOptions {
        config: args.config.clone(),
        out: args.out.clone(),
        resume: args.resume,
        dataset: args.dataset.clone(),
        quiet: args.quiet,
    };
    let s = train(&opts, registry)?;
    println!(
        "trained to update {} in {:.1} s; checkpoint {}",
        s.steps,
        s.seconds,
        s.checkpoint.display()
    );
    for r in &s.eval {
        println!("  {}", r.line());
    }
    Ok(())
}
