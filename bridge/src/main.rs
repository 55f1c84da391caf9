//! `murmur-bridge`: run the Freyja <-> Zenoh bridge, simulated Freyja robots, or the load
//! benchmark.

#![forbid(unsafe_code)]

use std::path::PathBuf;
use std::time::Duration;

use anyhow::{Context as _, Result};
use clap::{Parser, Subcommand, ValueEnum};
use murmur_bridge::bench::{self, BenchConfig};
use murmur_bridge::core::ControlMode;
use murmur_bridge::sim::{Sim, SimConfig};
use murmur_bridge::watchdog::{Watchdog, WatchdogConfig};
use murmur_bridge::RobotId;
use murmur_bridge::{netguard, numbers};
use murmur_bridge::{Bridge, BridgeConfig};

#[derive(Parser)]
#[command(name = "murmur-bridge", version, about = "Freyja robots over ROS 2 <-> Zenoh")]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Clone, Copy, ValueEnum)]
enum Mode {
    VelOnly,
    PosVel,
}

#[derive(Subcommand)]
enum Cmd {
    /// Run the bridge (defaults: listen tcp/127.0.0.1:7447, every /robomaster_<i>, domain 0).
    Run {
        /// TOML config (see configs/bridge.toml); without it the defaults are used.
        #[arg(long)]
        config: Option<PathBuf>,
    },
    /// Simulated Freyja robots /robomaster_<i> over real DDS (run inside scripts/netns-run).
    Sim {
        /// Number of robots.
        #[arg(long, default_value_t = 1, value_parser = numbers::robots)]
        robots: usize,
        /// Index of the first robot.
        #[arg(long, default_value_t = 1)]
        first_index: usize,
        /// DDS domain id.
        #[arg(long, default_value_t = 0)]
        domain: u16,
        /// CurrentState rate, Hz.
        #[arg(long, default_value_t = 50.0, value_parser = numbers::rate_hz)]
        rate: f64,
        /// Freyja controller the robots run.
        #[arg(long, value_enum, default_value = "vel-only")]
        mode: Mode,
        /// Noise seed.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Stop after this many seconds (default: until Ctrl-C).
        #[arg(long, value_parser = numbers::seconds)]
        seconds: Option<f64>,
        /// Run the robot-side watchdog beside the robots, as on real ones: a moving reference
        /// unrepeated for this many seconds gets one stop (`watchdog` below).
        #[arg(long, value_name = "SECONDS", value_parser = numbers::seconds)]
        watchdog: Option<f64>,
        /// Open DDS even though a non-loopback interface is up.
        #[arg(long)]
        allow_network: bool,
    },
    /// The robot-side watchdog, beside Freyja on each robot: one stop reference when the
    /// bridge's references stop coming while the robot moves (the bridge died).
    Watchdog {
        /// The robots' names (`robomaster_1`; several with commas).
        #[arg(long, value_delimiter = ',', required = true)]
        robots: Vec<String>,
        /// DDS domain id.
        #[arg(long, default_value_t = 0)]
        domain: u16,
        /// A moving reference unrepeated for this long is stopped, seconds (the bridge
        /// republishes every 0.1 s).
        #[arg(long, default_value_t = 0.5, value_parser = numbers::seconds)]
        timeout: f64,
        /// Open DDS even though a non-loopback interface is up (on a robot, it is).
        #[arg(long)]
        allow_network: bool,
    },
    /// Load benchmark: sim robots -> DDS -> bridge -> Zenoh subscriber (inside netns-run).
    Bench {
        /// Simulated robots.
        #[arg(long, default_value_t = 50, value_parser = numbers::robots)]
        robots: usize,
        /// State rate per robot, Hz.
        #[arg(long, default_value_t = 50.0, value_parser = numbers::rate_hz)]
        rate: f64,
        /// Measurement window, seconds.
        #[arg(long, default_value_t = 60.0, value_parser = numbers::seconds)]
        seconds: f64,
        /// Zenoh port on 127.0.0.1.
        #[arg(long, default_value_t = 17447)]
        port: u16,
        /// DDS domain id.
        #[arg(long, default_value_t = 0)]
        domain: u16,
        /// Print the report as JSON.
        #[arg(long)]
        json: bool,
        /// Open DDS even though a non-loopback interface is up.
        #[arg(long)]
        allow_network: bool,
    },
}

fn main() -> Result<()> {
    let cli = Cli::parse();
    let rt = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .context("cannot start the async runtime")?;
    rt.block_on(async {
        match cli.cmd {
            Cmd::Run { config } => run(config).await,
            Cmd::Sim {
                robots,
                first_index,
                domain,
                rate,
                mode,
                seed,
                seconds,
                watchdog,
                allow_network,
            } => {
                guard(allow_network)?;
                let mode = match mode {
                    Mode::VelOnly => ControlMode::VelOnly,
                    Mode::PosVel => ControlMode::PosVel,
                };
                let cfg = SimConfig {
                    robots,
                    first_index,
                    domain_id: domain,
                    rate_hz: rate,
                    mode,
                    seed,
                    ..SimConfig::default()
                };
                sim(cfg, seconds, watchdog).await
            }
            Cmd::Watchdog { robots, domain, timeout, allow_network } => {
                guard(allow_network)?;
                let robots =
                    robots.iter().map(|r| RobotId::new(r)).collect::<Result<Vec<_>, _>>()?;
                watch(WatchdogConfig { robots, domain_id: domain, timeout }).await
            }
            Cmd::Bench { robots, rate, seconds, port, domain, json, allow_network } => {
                guard(allow_network)?;
                let cfg = BenchConfig { robots, rate_hz: rate, seconds, port, domain_id: domain };
                let report = bench::run(&cfg).await?;
                if json {
                    println!("{}", serde_json::to_string(&report)?);
                } else {
                    println!("{}", report.render());
                }
                Ok(())
            }
        }
    })
}

fn guard(allow_network: bool) -> Result<()> {
    if !allow_network {
        netguard::require_loopback_only()?;
    }
    Ok(())
}

/// Resolves on SIGINT or SIGTERM.
async fn stop_signal() -> Result<&'static str> {
    let mut term = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate())
        .context("cannot install the SIGTERM handler")?;
    tokio::select! {
        r = tokio::signal::ctrl_c() => { r.context("cannot wait for SIGINT")?; Ok("SIGINT") }
        _ = term.recv() => Ok("SIGTERM"),
    }
}

async fn run(config: Option<PathBuf>) -> Result<()> {
    let cfg = match &config {
        Some(path) => BridgeConfig::load(path)?,
        None => BridgeConfig::default(),
    };
    let interval = cfg.status.interval;
    let domain = cfg.ros.domain_id;
    let bridge = Bridge::start(cfg).await?;
    eprintln!("murmur-bridge: ready (DDS domain {domain})");
    let handle = bridge.handle();
    let status = async {
        if interval <= 0.0 {
            return std::future::pending::<()>().await;
        }
        let mut tick = tokio::time::interval(Duration::from_secs_f64(interval));
        loop {
            tick.tick().await;
            eprint!("{}", handle.status().render());
        }
    };
    let why = tokio::select! {
        why = stop_signal() => why?,
        _ = status => "status loop ended",
    };
    let robots = handle.status().robots.len();
    bridge.shutdown().await;
    eprintln!("murmur-bridge: {why}: sent zero to {robots} robots, stopped");
    Ok(())
}

async fn sim(cfg: SimConfig, seconds: Option<f64>, watchdog: Option<f64>) -> Result<()> {
    let n = cfg.robots;
    let robots = (0..n)
        .map(|i| RobotId::new(&format!("robomaster_{}", cfg.first_index + i)))
        .collect::<Result<Vec<_>, _>>()?;
    let domain_id = cfg.domain_id;
    let sim = tokio::task::spawn_blocking(move || Sim::start(cfg)).await??;
    let dog = match watchdog {
        Some(timeout) => {
            let wcfg = WatchdogConfig { robots, domain_id, timeout };
            Some(tokio::task::spawn_blocking(move || Watchdog::start(wcfg)).await??)
        }
        None => None,
    };
    let with = if dog.is_some() { ", each with its watchdog" } else { "" };
    eprintln!("murmur-bridge sim: {n} robots ready{with}");
    match seconds {
        Some(s) => tokio::time::sleep(Duration::from_secs_f64(s)).await,
        None => {
            stop_signal().await?;
        }
    }
    tokio::task::spawn_blocking(move || {
        drop(dog);
        sim.stop();
    })
    .await?;
    Ok(())
}

async fn watch(cfg: WatchdogConfig) -> Result<()> {
    let names: Vec<String> = cfg.robots.iter().map(ToString::to_string).collect();
    let dog = tokio::task::spawn_blocking(move || Watchdog::start(cfg)).await??;
    eprintln!("murmur-bridge watchdog: watching {}", names.join(", "));
    stop_signal().await?;
    tokio::task::spawn_blocking(move || dog.stop()).await?;
    Ok(())
}
