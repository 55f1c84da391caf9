//! `murmur collect`: record random driving from a robot into a dataset file.

use std::path::PathBuf;
use std::time::{SystemTime, UNIX_EPOCH};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::collect::{drive, load_robot_config, DriveOptions, RobotLink, SimLink};
use crate::dataset::{DatasetWriter, Meta, Session};

/// Options of `murmur collect`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Dataset file to write (CSV with a metadata header; see docs/pipeline.md).
    #[arg(long)]
    pub out: PathBuf,
    /// Minutes of driving to record (the paper used 90).
    #[arg(long, default_value_t = 20.0)]
    pub minutes: f64,
    /// Transitions per second.
    #[arg(long, default_value_t = 1.0)]
    pub rate: f64,
    /// Seed of the random actions and the simulated robot's noise.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Simulated robot parameters (TOML, see configs/robot.toml); built-in defaults otherwise.
    #[arg(long)]
    pub robot_config: Option<PathBuf>,
    /// Add a session to an existing dataset instead of refusing to touch it.
    #[arg(long)]
    pub append: bool,
    /// Where the robot is: `sim` (the simulated robot model; the bridge link comes later).
    #[arg(long, default_value = "sim", value_parser = ["sim"])]
    pub source: String,
}

/// Run the command.
pub fn run(args: &Args, _registry: &crate::plugins::Registry) -> anyhow::Result<()> {
    if !(args.rate.is_finite() && args.rate > 0.0) {
        anyhow::bail!(
            "--rate must be a positive number of transitions per second, got {}",
            args.rate
        );
    }
    if !(args.minutes.is_finite() && args.minutes > 0.0) {
        anyhow::bail!("--minutes must be positive, got {}", args.minutes);
    }
    let cfg = load_robot_config(args.robot_config.as_deref())?;
    let mut link = SimLink::new(cfg.clone(), args.seed)?;
    let steps = (args.minutes * 60.0 * args.rate).round() as usize;
    let meta = Meta::current(args.rate, cfg.arena.size);
    let session = Session {
        source: link.source(),
        started_unix_s: SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |d| d.as_secs()),
        seed: args.seed,
        robot: link.describe(),
    };
    let mut writer = if args.append && args.out.exists() {
        let (w, warnings) = DatasetWriter::append(&args.out, &meta, &session)?;
        warnings.iter().for_each(|w| eprintln!("murmur: warning: {w}"));
        w
    } else {
        DatasetWriter::create(&args.out, &meta, &session)?
    };
    let before = writer.rows();
    let bar = crate::progress::bar(steps as u64, "collect");
    // A different stream per appended session, so appending with the same seed adds new data.
    let mut rng = ChaCha8Rng::seed_from_u64(args.seed ^ (before as u64).rotate_left(32));
    drive(
        &mut link,
        &mut writer,
        DriveOptions { steps, rate_hz: args.rate },
        &mut rng,
        &mut |i| bar.set_position(i as u64),
    )?;
    bar.finish_and_clear();
    let total = writer.finish()?;
    println!(
        "recorded {} transitions ({:.1} min at {} Hz) into {} ({} in the file)",
        total - before,
        (total - before) as f64 / args.rate / 60.0,
        args.rate,
        args.out.display(),
        total
    );
    Ok(())
}
