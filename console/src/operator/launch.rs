//! Everything a session needs from a checkpoint: the policy, the encoder and stage it was
//! trained with, the robot model and rate of its data, and the catalogue (for completion).

use std::path::Path;

use murmur_policy_api::host::ModelInstance;
use murmur_robot_model::RobotConfig;

use murmur_language::site::Site;
use murmur_language::understanding::{Interpreter, InterpreterParts};
use murmur_pipeline::shield::Shield;
use murmur_pipeline::training::{
    checkpoint_tasks, load_policy, resolve_checkpoint, robot_config_for, shield, TrainState,
};
use murmur_policy_api::host::Registry;

/// A checkpoint, loaded for the console.
#[derive(Debug)]
pub struct Loaded {
    /// The policy.
    pub policy: ModelInstance,
    /// Sentences to task vectors, as in training.
    pub interpreter: Interpreter,
    /// The robot model (a simulated fleet uses it; its arena bounds every goal).
    pub robot: RobotConfig,
    /// The policy's period, seconds.
    pub period: f64,
    /// Acting temperature (the training config's `[eval] tau`).
    pub tau: f64,
    /// A robot this close to its goal has arrived (`[eval] success_distance`).
    pub arrive_distance: f64,
    /// What an operator might type after an address, for Tab completion: every catalogue
    /// template filled with every location phrase, then the phrases alone.
    pub phrases: Vec<String>,
    /// The site's places: the catalogue's, each by its shortest phrase, then the site file's.
    pub places: Vec<(String, [f64; 2])>,
    /// The site (the default: the arena and the catalogue's places).
    pub site: Site,
    /// The safety layer between the policy and the robots (`[eval] shield`, or `--shield`).
    pub shield: Option<Shield>,
    /// The most legs a sequence may hold.
    pub max_legs: usize,
}

/// The operator's own flag limits (`None`: the stage's calibrated ones).
#[derive(Debug, Clone, Default)]
pub struct Flags {
    /// `--flag-spread`, metres.
    pub spread: Option<f64>,
    /// `--flag-unseen`, a share.
    pub unseen: Option<f64>,
    /// `--shield`, metres (0: off).
    pub shield: Option<f64>,
    /// `--site FILE`: the site's places beside the catalogue's.
    pub site: Option<std::path::PathBuf>,
    /// `--max-legs`: the most legs a sequence may hold (`None`: the default, 16).
    pub max_legs: Option<usize>,
}

/// Load `checkpoint` (a checkpoint directory or a run directory) for the console; a spread
/// or unseen share above `flags`' (default: the stage's calibrated ones) makes the console
/// ask first.
pub fn load(registry: &Registry, checkpoint: &Path, flags: Flags) -> anyhow::Result<Loaded> {
    let dir = resolve_checkpoint(checkpoint)?;
    let state = TrainState::load(&dir)?;
    let cfg = state.config()?;
    let policy = load_policy(registry, &cfg, &dir)?;
    let t = checkpoint_tasks(registry, &cfg, &state, &dir)?;
    let dataset = murmur_dataset::load(&state.dataset).ok();
    let robot = robot_config_for(&cfg.eval, dataset.as_ref())?;
    let period = dataset.as_ref().map_or(1.0, |d| 1.0 / d.meta.rate_hz);
    let cat = cfg.tasks.load_catalogue()?;
    if flags.unseen.is_some() && !t.encoder.reports_unseen() {
        anyhow::bail!(
            "--flag-unseen needs a stage whose pool keeps its vocabulary \
             ([tasks.representation.encoder.attention] with unseen_weight below 1); this \
             checkpoint's does not: drop --flag-unseen"
        );
    }
    let catalogue_places = cat.places();
    let site = match &flags.site {
        Some(path) => Site::load(path, &catalogue_places)?,
        None => Site::of_catalogue(robot.arena.size, &catalogue_places),
    };
    if (site.arena_size - robot.arena.size).abs() > 1e-9 {
        anyhow::bail!(
            "the site's arena is {} m across, but this policy was trained in a {} m arena: use a site of the same arena",
            site.arena_size,
            robot.arena.size
        );
    }
    let places = site.names();
    let interpreter = Interpreter::new(InterpreterParts {
        encoder: t.encoder,
        transform: t.transform,
        prefix: cat.prefix().to_string(),
        train: t.train,
        train_commands: t.train_commands,
        flag_spread: flags.spread,
        flag_unseen: flags.unseen,
        arena_half: robot.arena.half(),
        place_names: catalogue_places,
    });
    let shield = shield(flags.shield.unwrap_or(cfg.eval.shield), &robot, period);
    let mut phrases: Vec<String> = cat
        .templates()
        .iter()
        .flat_map(|tpl| cat.locations().iter().map(move |l| tpl.replace("{}", &l.phrase)))
        .collect();
    phrases.extend(cat.locations().iter().map(|l| l.phrase.clone()));
    // The site's own places complete too ("go to the ch" -> "go to the charger").
    phrases.extend(site.own().iter().map(|p| format!("go to the {}", p.name)));
    Ok(Loaded {
        policy,
        interpreter,
        robot,
        period,
        tau: cfg.eval.tau,
        arrive_distance: cfg.eval.success_distance,
        phrases,
        places,
        site,
        shield,
        max_legs: flags.max_legs.unwrap_or(murmur_language::sequence::DEFAULT_MAX_LEGS),
    })
}
