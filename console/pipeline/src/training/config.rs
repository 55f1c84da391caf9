//! The training config file (TOML, unknown keys refused). `configs/ci.toml` and
//! `configs/paper.toml` document every key.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::evaluation::{GoalDraw, SimKind};
use murmur_language::TasksConfig;

/// A whole training config.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainConfig {
    /// Where the transitions come from.
    pub data: DataConfig,
    /// Which tasks to train and evaluate on, and the encoder.
    #[serde(default)]
    pub tasks: TasksConfig,
    /// Batch shape and reward.
    pub batch: BatchConfig,
    /// Updates, logging, evaluation and checkpoint cadence.
    pub schedule: ScheduleConfig,
    /// Periodic evaluation.
    #[serde(default)]
    pub eval: EvalConfig,
    /// The objective plugin and its config table.
    pub objective: ObjectiveConfig,
    /// Passed verbatim (as TOML) to the policy-model plugin.
    pub model: toml::Table,
    /// The policy-model plugin's name.
    #[serde(default = "default_model_plugin")]
    pub model_plugin: String,
}

fn default_model_plugin() -> String {
    "graph-q".into()
}

/// `[data]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DataConfig {
    /// Dataset file (relative paths are relative to the config file; `--dataset` overrides).
    pub dataset: PathBuf,
}

/// `[batch]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BatchConfig {
    /// Rows per batch.
    pub size: usize,
    /// Agents per row.
    pub agents: usize,
    /// Collision radius, metres.
    #[serde(default = "default_radius")]
    pub collision_radius: f64,
    /// Collision / arena-exit penalty scale.
    #[serde(default = "default_penalty")]
    pub collision_penalty: f64,
    /// Goals drawn anywhere in the arena besides the catalogue's (a goal-output stage only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub random_goals: Option<RandomGoals>,
}

/// `[batch] random_goals`: a share of the agents get a goal drawn uniformly inside the arena
/// instead of a catalogue task, so the policy learns to reach any point, not only the places.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RandomGoals {
    /// Share of agents with a random goal, 0..1.
    pub share: f64,
    /// Random goals keep at least this far inside the walls, metres.
    #[serde(default = "default_margin")]
    pub margin: f64,
}

fn default_margin() -> f64 {
    RandomGoals::DEFAULT_MARGIN
}

impl RandomGoals {
    /// The margin when none is configured (also `murmur eval --goals random`'s on a run
    /// trained without random goals).
    pub const DEFAULT_MARGIN: f64 = 0.3;
}

fn default_radius() -> f64 {
    0.4
}

fn default_penalty() -> f64 {
    1.0
}

/// `[schedule]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScheduleConfig {
    /// Gradient updates in total.
    pub updates: u64,
    /// Write a training-metrics line every this many updates.
    #[serde(default = "default_log_every")]
    pub log_every: u64,
    /// Evaluate every this many updates (0: only at the end).
    #[serde(default)]
    pub eval_every: u64,
    /// Checkpoint every this many updates (a final one is always written).
    pub checkpoint_every: u64,
    /// Checkpoints kept (older ones are deleted).
    #[serde(default = "default_keep")]
    pub keep: usize,
    /// Seed of batch sampling (the model has its own in `[model]`).
    #[serde(default)]
    pub seed: u64,
}

fn default_log_every() -> u64 {
    50
}

fn default_keep() -> usize {
    3
}

/// The safety layer's clearance by default, metres: the collision radius (0.4 m) and room
/// for a period's noise.
pub const DEFAULT_SHIELD: f64 = 0.45;

/// `[eval]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EvalConfig {
    /// Agents per episode.
    pub agents: usize,
    /// Episodes per split (train and test).
    pub episodes: usize,
    /// Steps per episode (1 Hz).
    pub steps: usize,
    /// Boltzmann temperature for acting.
    pub tau: f64,
    /// Episode success: final mean distance below this, metres.
    pub success_distance: f64,
    /// `robot` (the simulated robot model) or `learned` (the transition model).
    pub sim: SimKind,
    /// Robot model parameters for `sim = "robot"` (default: the dataset's recorded robot).
    pub robot_config: Option<PathBuf>,
    /// Seed of evaluation episodes.
    pub seed: u64,
    /// `distinct` (goals kept a collision radius apart where the split allows) or `any`.
    pub goals: GoalDraw,
    /// The safety layer's clearance, metres: predicted centres are kept this far apart
    /// (`crate::shield`); 0 turns it off.
    pub shield: f64,
}

impl Default for EvalConfig {
    fn default() -> Self {
        Self {
            agents: 3,
            episodes: 5,
            steps: 50,
            tau: 0.01,
            success_distance: 0.25,
            sim: SimKind::Robot,
            robot_config: None,
            seed: 1,
            goals: GoalDraw::Distinct,
            shield: DEFAULT_SHIELD,
        }
    }
}

/// `[objective]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectiveConfig {
    /// Objective plugin name: max-q, mean-q, soft-q, cql or any installed one.
    pub name: String,
    /// Passed (as TOML) to the objective plugin, e.g. `tau = 1.0` for soft-q.
    #[serde(default)]
    pub config: toml::Table,
}

impl TrainConfig {
    /// Read `path`; relative paths inside are resolved against its directory.
    pub fn load(path: &Path) -> anyhow::Result<Self> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| anyhow::anyhow!("training config {}: {e}", path.display()))?;
        Self::parse(&text, path)
    }

    /// Parse and check `text` (the contents of `path`: errors name it, relative paths are
    /// resolved against its directory).
    pub fn parse(text: &str, path: &Path) -> anyhow::Result<Self> {
        let mut cfg: Self = toml::from_str(text)
            .map_err(|e| anyhow::anyhow!("training config {}: {e}", path.display()))?;
        let base = path.parent().unwrap_or(Path::new("."));
        cfg.rebase(base);
        cfg.check().map_err(|e| anyhow::anyhow!("training config {}: {e}", path.display()))?;
        Ok(cfg)
    }

    fn rebase(&mut self, base: &Path) {
        let fix = |p: &mut PathBuf| {
            if p.is_relative() {
                *p = base.join(&*p);
            }
        };
        fix(&mut self.data.dataset);
        self.tasks.catalogue.as_mut().map(fix);
        self.tasks.model_dir.as_mut().map(fix);
        self.eval.robot_config.as_mut().map(fix);
    }

    /// Check every value; the first problem is reported by its key.
    pub(crate) fn check(&self) -> Result<(), String> {
        const MAX_BATCH: usize = 65_536;
        const MAX_AGENTS: usize = 64;
        let b = &self.batch;
        let s = &self.schedule;
        let e = &self.eval;
        // Upper bounds before anything is allocated: a batch of 1e12 rows or 1e6 agents is a
        // typo, and the allocation would abort the process instead of explaining.
        let rules = [
            (!(1..=MAX_BATCH).contains(&b.size), "[batch] size must be 1 to 65536"),
            (!(1..=MAX_AGENTS).contains(&b.agents), "[batch] agents must be 1 to 64"),
            (
                !(0.0..=10.0).contains(&b.collision_radius),
                "[batch] collision_radius must be 0 to 10 m",
            ),
            (
                !(0.0..=1000.0).contains(&b.collision_penalty),
                "[batch] collision_penalty must be 0 to 1000",
            ),
            (
                b.random_goals.is_some_and(|r| !(0.0..=1.0).contains(&r.share)),
                "[batch] random_goals.share must be 0 to 1",
            ),
            (
                b.random_goals.is_some_and(|r| !(0.0..=10.0).contains(&r.margin)),
                "[batch] random_goals.margin must be 0 to 10 m",
            ),
            (s.updates == 0, "[schedule] updates must be at least 1"),
            (s.checkpoint_every == 0, "[schedule] checkpoint_every must be at least 1"),
            (s.log_every == 0, "[schedule] log_every must be at least 1"),
            (s.keep == 0, "[schedule] keep must be at least 1"),
            (
                !(1..=MAX_AGENTS).contains(&e.agents) || !(1..=100_000).contains(&e.steps),
                "[eval] agents must be 1 to 64 and steps 1 to 100000",
            ),
            (e.episodes > 100_000, "[eval] episodes must be at most 100000"),
            (!(0.0..=10.0).contains(&e.shield), "[eval] shield must be 0 (off) to 10 m"),
            (!(0.0..=100.0).contains(&e.tau), "[eval] tau must be 0 to 100"),
            (
                !(e.success_distance > 0.0 && e.success_distance <= 10.0),
                "[eval] success_distance must be more than 0 and at most 10 m",
            ),
            (self.objective.name.trim().is_empty(), "[objective] name is empty"),
        ];
        match rules.iter().find(|(bad, _)| *bad) {
            Some((_, why)) => Err((*why).to_string()),
            None => Ok(()),
        }
    }

    /// The `[model]` table as the TOML text the plugin gets.
    pub fn model_toml(&self) -> anyhow::Result<String> {
        Ok(toml::to_string(&self.model)?)
    }

    /// The `[objective.config]` table as TOML text.
    pub fn objective_toml(&self) -> anyhow::Result<String> {
        Ok(toml::to_string(&self.objective.config)?)
    }

    /// The resolved config as TOML (what a checkpoint records).
    pub fn to_toml(&self) -> anyhow::Result<String> {
        Ok(toml::to_string(self)?)
    }

    /// Why a run with this config cannot resume one made with `old`, if it cannot. The
    /// dataset (checked by hash), the update count and the cadence may change.
    pub fn resume_conflict(&self, old: &TrainConfig) -> Option<String> {
        let norm = |c: &TrainConfig| {
            let mut c = c.clone();
            c.data.dataset = PathBuf::new();
            c.schedule.updates = 0;
            c.schedule.log_every = 0;
            c.schedule.eval_every = 0;
            c.schedule.checkpoint_every = 0;
            c.schedule.keep = 0;
            c.eval = EvalConfig::default();
            c
        };
        let (a, b) = (norm(self), norm(old));
        if a == b {
            return None;
        }
        let sections = [
            ("[model]", a.model != b.model),
            ("[objective]", a.objective != b.objective),
            ("[batch]", a.batch != b.batch),
            ("[schedule] seed", a.schedule.seed != b.schedule.seed),
            ("[tasks]", a.tasks != b.tasks),
            ("model_plugin", a.model_plugin != b.model_plugin),
        ];
        let diff: Vec<&str> = sections.iter().filter(|(_, d)| *d).map(|(n, _)| *n).collect();
        Some(format!("the config differs from the checkpoint's in {}", diff.join(", ")))
    }
}
