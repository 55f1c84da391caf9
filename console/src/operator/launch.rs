//! Everything a session needs from a checkpoint: the policy, the encoder and stage it was
//! trained with, the robot model and rate of its data, and the catalogue (for completion).

use std::path::Path;

use murmur_policy_api::host::ModelInstance;
use murmur_robot_model::RobotConfig;

use super::understanding::{Interpreter, InterpreterParts};
use crate::plugins::Registry;
use crate::training::{
    catalogue, checkpoint_tasks, load_policy, resolve_checkpoint, robot_config_for, TrainState,
};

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
}

/// Load `checkpoint` (a checkpoint directory or a run directory) for the console; a spread
/// above `flag_spread` metres (default: the stage's calibrated threshold) makes the console
/// ask first.
pub fn load(
    registry: &Registry,
    checkpoint: &Path,
    flag_spread: Option<f64>,
) -> anyhow::Result<Loaded> {
    let dir = resolve_checkpoint(checkpoint)?;
    let state = TrainState::load(&dir)?;
    let cfg = state.config()?;
    let policy = load_policy(registry, &cfg, &dir)?;
    let t = checkpoint_tasks(registry, &cfg, &state, &dir)?;
    let dataset = crate::dataset::load(&state.dataset).ok();
    let robot = robot_config_for(&cfg.eval, dataset.as_ref())?;
    let period = dataset.as_ref().map_or(1.0, |d| 1.0 / d.meta.rate_hz);
    let cat = catalogue(&cfg.tasks)?;
    let interpreter = Interpreter::new(InterpreterParts {
        encoder: t.encoder,
        transform: t.transform,
        prefix: cat.prefix().to_string(),
        train: t.train,
        train_commands: t.train_commands,
        flag_spread,
        arena_half: robot.arena.half(),
    });
    let mut phrases: Vec<String> = cat
        .templates()
        .iter()
        .flat_map(|tpl| cat.locations().iter().map(move |l| tpl.replace("{}", &l.phrase)))
        .collect();
    phrases.extend(cat.locations().iter().map(|l| l.phrase.clone()));
    Ok(Loaded {
        policy,
        interpreter,
        robot,
        period,
        tau: cfg.eval.tau,
        arrive_distance: cfg.eval.success_distance,
        phrases,
    })
}
