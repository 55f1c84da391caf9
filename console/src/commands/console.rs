//! `murmur console`: command robots in plain language. With a terminal, the TUI; with
//! `--script FILE`, the same session headless (CI, tests, batch runs).

use murmur_bridge::numbers;
use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::Duration;

use anyhow::Context;

use crate::operator::control::Controller;
use crate::operator::journal::Journal;
use crate::operator::launch::{self, Loaded};
use crate::operator::script;
use crate::operator::ui::{self, App, LoopSettings};
use crate::operator::{FleetBackend, Session, SessionSettings, SimFleet, Unsure, ZenohFleet};

/// Options of `murmur console`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The policy: a checkpoint directory, or a training run directory (its newest checkpoint).
    #[arg(long)]
    pub checkpoint: PathBuf,
    /// The robots: simulated in this process, or a real fleet over Zenoh (murmur-bridge or
    /// zenoh-bridge-ros2dds).
    #[arg(long, value_enum, default_value_t = FleetKind::Sim)]
    pub fleet: FleetKind,
    /// Robots: how many to simulate (default 3), or how many to wait for over Zenoh (default:
    /// every robot that reports within a second of the first).
    #[arg(long, value_parser = numbers::robots)]
    pub robots: Option<usize>,
    /// `--fleet zenoh`: Zenoh endpoint to connect to (repeatable; default tcp/127.0.0.1:7447).
    #[arg(long, value_name = "ENDPOINT")]
    pub connect: Vec<String>,
    /// `--fleet zenoh`: fleet settings (TOML: zenoh session, namespace pattern, mode; see
    /// docs/bridge.md); `--connect` overrides its endpoints.
    #[arg(long, value_name = "FILE")]
    pub fleet_config: Option<PathBuf>,
    /// `--fleet zenoh`: seconds to wait for the robots' first states.
    #[arg(long, default_value_t = 10.0, value_parser = numbers::seconds)]
    pub wait_robots: f64,
    /// Ask before moving when the stage's decoders disagree by more than this, metres.
    /// Default: the threshold the checkpoint's stage chose on validation folds when it was
    /// fitted (`[tasks.representation.flags]`, docs/language.md, "Confidence: when the console asks"); a stage
    /// fitted without one has every decoded sentence asked about.
    #[arg(long, value_name = "METRES")]
    pub flag_spread: Option<f64>,
    /// Also ask when words the stage's pool never saw carry more than this share (0..1) of
    /// a sentence's pooling weight. Needs a stage whose pool keeps its vocabulary
    /// (`unseen_weight` below 1). Default: the limit its calibration chose, if it chose one.
    #[arg(long, value_name = "SHARE")]
    pub flag_unseen: Option<f64>,
    /// The site: its arena (the policy's own) and named places beside the catalogue's
    /// (`configs/site.toml` documents the format). Default: the catalogue's eight places.
    #[arg(long, value_name = "FILE")]
    pub site: Option<PathBuf>,
    /// With --script: exit non-zero when fewer than this share (0..1) of the tasks given were
    /// reached (each task's record is in the report: reached, time, final distance, collisions).
    #[arg(long, value_name = "SHARE", requires = "script", value_parser = numbers::share)]
    pub min_success: Option<f64>,
    /// The safety layer's clearance, metres: each period, a robot whose action would bring it
    /// this close to another's predicted place takes its best clear action instead (0: off;
    /// default: the checkpoint's `[eval] shield`, 0.45).
    #[arg(long, value_name = "METRES", value_parser = numbers::clearance_m)]
    pub shield: Option<f64>,
    /// The most legs one sequence or patrol may hold ("go to A, then B, then ..."); a longer
    /// one is refused, nothing changed.
    #[arg(long, value_name = "N", default_value_t = murmur_language::sequence::DEFAULT_MAX_LEGS,
          value_parser = max_legs)]
    pub max_legs: usize,
    /// What to do with a sentence it is unsure of (default: ask in the TUI, refuse in a script).
    #[arg(long, value_enum)]
    pub unsure: Option<Unsure>,
    /// Run these lines headless (operator lines and `wait SECONDS`), print where every robot
    /// ended, and exit non-zero if a line was refused.
    #[arg(long, value_name = "FILE")]
    pub script: Option<PathBuf>,
    /// Append every typed line and every note to this file (JSON lines), as they happen.
    #[arg(long, value_name = "FILE")]
    pub journal: Option<PathBuf>,
    /// `--script`: print the report as JSON.
    #[arg(long)]
    pub json: bool,
    /// Seed of the simulated robots' noise and of the policy's action sampling.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Simulated seconds per real second in the TUI (a simulated fleet only).
    #[arg(long, default_value_t = 1.0)]
    pub speed: f64,
}

/// `--max-legs`: 2 to 1000.
fn max_legs(s: &str) -> Result<usize, String> {
    match s.parse::<usize>() {
        Ok(n) if (2..=1000).contains(&n) => Ok(n),
        _ => Err(format!("{s:?} is not a number of legs from 2 to 1000")),
    }
}

/// Where the robots are.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum FleetKind {
    /// Simulated robots (the robot model murmur collects and evaluates with).
    Sim,
    /// A real fleet over Zenoh.
    Zenoh,
}

/// The control and redraw tick, seconds (10 Hz keeps the bridge's deadman fed).
const TICK: f64 = 0.1;

/// Run the command.
pub fn run(args: &Args, registry: &murmur_policy_api::host::Registry) -> anyhow::Result<()> {
    let script_text = match &args.script {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("reading the script {}", path.display()))?;
            script::check(&text).with_context(|| format!("in {}", path.display()))?;
            Some(text)
        }
        None => None,
    };
    let unsure = unsure_policy(args, script_text.is_some())?;
    if script_text.is_none() && !std::io::stdout().is_terminal() {
        anyhow::bail!(
            "murmur console needs a terminal (run it in an SSH session or a terminal), or \
             --script FILE to run operator lines headless"
        );
    }
    if !(args.speed.is_finite() && args.speed > 0.0) {
        anyhow::bail!("--speed must be a positive number, got {}", args.speed);
    }
    if let Some(t) = args.flag_spread {
        if !(t.is_finite() && t >= 0.0) {
            anyhow::bail!("--flag-spread must be a distance in metres (0 or more), got {t}");
        }
    }
    if let Some(u) = args.flag_unseen {
        if !(0.0..=1.0).contains(&u) {
            anyhow::bail!("--flag-unseen must be a share between 0 and 1, got {u}");
        }
    }
    let flags = launch::Flags {
        spread: args.flag_spread,
        unseen: args.flag_unseen,
        shield: args.shield,
        site: args.site.clone(),
        max_legs: Some(args.max_legs),
    };
    let loaded = launch::load(registry, &args.checkpoint, flags)?;
    // Zenoh needs a multi-threaded runtime; two workers are plenty for a console.
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .context("starting the runtime")?;
    let flag = loaded.interpreter.flag_threshold();
    runtime.block_on(async move {
        let fleet = open_fleet(args, &loaded).await?;
        let phrases = loaded.phrases.clone();
        let mut session = session(fleet, loaded, unsure, args.seed);
        if let Some(path) = &args.journal {
            session.set_journal(Journal::open(path)?);
        }
        match script_text {
            Some(text) => run_script(&mut session, &text, args.json, args.min_success),
            None => {
                let color = std::env::var_os("NO_COLOR").is_none_or(|v| v.is_empty());
                let mut app = App::new(session.view(), phrases, color);
                app.push_notes(ui::terminal::welcome(session.view().robots.len(), flag));
                let set = LoopSettings { tick: Duration::from_secs_f64(TICK), speed: args.speed };
                ui::run(&mut session, app, set).await
            }
        }
    })
}

fn unsure_policy(args: &Args, scripted: bool) -> anyhow::Result<Unsure> {
    match (args.unsure, scripted) {
        (Some(Unsure::Ask), true) => anyhow::bail!(
            "--unsure ask needs an operator to answer; a script takes --unsure refuse (the default) or go"
        ),
        (Some(u), _) => Ok(u),
        (None, true) => Ok(Unsure::Refuse),
        (None, false) => Ok(Unsure::Ask),
    }
}

async fn open_fleet(args: &Args, loaded: &Loaded) -> anyhow::Result<Box<dyn FleetBackend>> {
    Ok(match args.fleet {
        FleetKind::Sim => {
            Box::new(SimFleet::new(&loaded.robot, args.robots.unwrap_or(3), args.seed)?)
        }
        FleetKind::Zenoh => {
            let cfg = super::collect::fleet_config(args.fleet_config.as_deref(), &args.connect)?;
            let wait = Duration::from_secs_f64(args.wait_robots);
            Box::new(ZenohFleet::open(cfg, args.robots, wait).await?)
        }
    })
}

/// A session over `fleet` with the checkpoint `loaded` (also what `murmur bench follow` drives).
pub fn session(fleet: Box<dyn FleetBackend>, loaded: Loaded, unsure: Unsure, seed: u64) -> Session {
    let n = fleet.names().len();
    let set = SessionSettings {
        period: loaded.period,
        arena_half: loaded.robot.arena.half(),
        arrive_distance: loaded.arrive_distance,
        unsure,
        robot: loaded.robot.clone(),
        places: loaded.places.clone(),
        site: loaded.site.clone(),
        max_legs: loaded.max_legs,
    };
    let controller = Controller::new(n, loaded.tau, seed, loaded.period).with_shield(loaded.shield);
    Session::new(fleet, loaded.interpreter, Box::new(loaded.policy), controller, set)
}

fn run_script(
    session: &mut Session,
    text: &str,
    json: bool,
    min_success: Option<f64>,
) -> anyhow::Result<()> {
    let report = script::run(session, text, TICK)?;
    super::print_report(json, &report, |out, r| {
        use std::io::Write as _;
        write!(out, "{}", r.text())
    })?;
    if report.refused > 0 {
        anyhow::bail!(
            "{} script line(s) were refused (see above); nothing changed for them",
            report.refused
        );
    }
    let (reached, all) = report.reached();
    if let Some(min) = min_success {
        let share = if all == 0 { 0.0 } else { reached as f64 / all as f64 };
        if share < min {
            anyhow::bail!(
                "{reached} of {all} tasks reached ({:.0} %), below --min-success {min}",
                share * 100.0
            );
        }
    }
    Ok(())
}
