//! `murmur collect`: record random driving from a robot into a dataset file.

use murmur_bridge::numbers;
use std::path::PathBuf;
use std::time::{SystemTime, UNIX_EPOCH};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::collect::{
    drive, load_robot_config, BridgeLink, BridgeOptions, CollectLink, DriveOptions, SimLink,
};
use murmur_dataset::{DatasetWriter, Meta, Session};

/// Options of `murmur collect`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Dataset file to write (CSV with a metadata header; see docs/pipeline.md).
    #[arg(long)]
    pub out: PathBuf,
    /// Minutes of driving to record (the paper used 90).
    #[arg(long, default_value_t = 20.0, value_parser = numbers::minutes)]
    pub minutes: f64,
    /// Transitions per second.
    #[arg(long, default_value_t = 1.0, value_parser = numbers::rate_hz)]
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
    /// Where the robot is: `sim` (the simulated robot model, simulated time) or `bridge` (a
    /// robot behind murmur-bridge or zenoh-bridge-ros2dds, over Zenoh, in real time).
    #[arg(long, value_enum, default_value_t = Source::Sim)]
    pub source: Source,
    /// `--source bridge`: the robot's namespace.
    #[arg(long, default_value = "robomaster_1")]
    pub robot: String,
    /// `--source bridge`: Zenoh endpoint to connect to (repeatable; default
    /// tcp/127.0.0.1:7447, murmur-bridge's default listener).
    #[arg(long, value_name = "ENDPOINT")]
    pub connect: Vec<String>,
    /// `--source bridge`: fleet settings (TOML: zenoh session, namespace pattern, mode; see
    /// docs/bridge.md); `--connect` overrides its endpoints.
    #[arg(long, value_name = "FILE")]
    pub fleet_config: Option<PathBuf>,
    /// `--source bridge`: seconds to wait for the robot's first state.
    #[arg(long, default_value_t = 10.0, value_parser = numbers::seconds)]
    pub wait_state: f64,
}

/// Where `murmur collect` gets its robot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Source {
    /// The simulated robot model.
    Sim,
    /// A robot over Zenoh (murmur-bridge).
    Bridge,
}

/// Run the command.
pub fn run(args: &Args, _registry: &murmur_policy_api::host::Registry) -> anyhow::Result<()> {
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
    let mut link: Box<dyn CollectLink> = match args.source {
        Source::Sim => Box::new(SimLink::new(cfg.clone(), args.seed)?),
        Source::Bridge => {
            let mut opts = BridgeOptions::new(
                fleet_config(args.fleet_config.as_deref(), &args.connect)?,
                &args.robot,
            );
            opts.first_state_timeout = std::time::Duration::from_secs_f64(args.wait_state);
            Box::new(BridgeLink::open(opts)?)
        }
    };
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
    let mut bar = murmur_pipeline::progress::bar(steps as u64, "collect");
    // A different stream per appended session, so appending with the same seed adds new data.
    let mut rng = ChaCha8Rng::seed_from_u64(args.seed ^ (before as u64).rotate_left(32));
    drive(
        link.as_mut(),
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

/// Fleet settings: `file`'s (TOML, see docs/bridge.md), else the defaults, with `connect`
/// endpoints on top when given (`murmur collect --source bridge`, `murmur console --fleet zenoh`).
pub(crate) fn fleet_config(
    file: Option<&std::path::Path>,
    connect: &[String],
) -> anyhow::Result<murmur_bridge::FleetConfig> {
    let mut cfg = match file {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .map_err(|e| anyhow::anyhow!("fleet config {}: {e}", path.display()))?;
            toml::from_str(&text)
                .map_err(|e| anyhow::anyhow!("fleet config {}: {e}", path.display()))?
        }
        None => murmur_bridge::FleetConfig::default(),
    };
    if !connect.is_empty() {
        cfg.zenoh.connect = Some(connect.to_vec());
    }
    Ok(cfg)
}
