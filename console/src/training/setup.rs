//! What training and evaluation share: task tables (sentences through the encoder), the robot
//! model for evaluation and the evaluation settings.

use anyhow::Context;
use murmur_robot_model::RobotConfig;

use super::{EvalConfig, TasksConfig};
use crate::batch::{TaskTable, TaskTransform};
use crate::collect::load_robot_config;
use crate::dataset::Dataset;
use crate::embedding::TaskEmbedder;
use crate::evaluation::EvalSettings;
use crate::plugins::Registry;
use crate::tasks::{Catalogue, Task};

/// Train and test tasks with their vectors.
#[derive(Debug, Clone)]
pub struct TaskTables {
    /// Training tasks.
    pub train: TaskTable,
    /// Their sentences.
    pub train_commands: Vec<String>,
    /// Held-out tasks.
    pub test: TaskTable,
    /// Their sentences.
    pub test_commands: Vec<String>,
    /// The encoder's content hash (a checkpoint is only valid with the same encoder).
    pub encoder_id: String,
    /// The standardisation applied to both tables (saved with checkpoints).
    pub transform: TaskTransform,
}

/// Embed the catalogue's train and test tasks.
pub fn task_tables(registry: &Registry, cfg: &TasksConfig) -> anyhow::Result<TaskTables> {
    let mut cat = match &cfg.catalogue {
        Some(dir) => Catalogue::from_dir(dir)?,
        None => Catalogue::builtin(),
    };
    if let Some(k) = cfg.goal_offset {
        cat = cat.with_goal_offset(k)?;
    }
    let mut embedder = TaskEmbedder::open(registry, cfg.model_dir.as_deref())?;
    let (mut train, train_commands) = table(&mut embedder, cat.train())?;
    let (mut test, test_commands) = table(&mut embedder, cat.test())?;
    let transform = if cfg.standardize.unwrap_or(true) {
        TaskTransform::fit(&train)
    } else {
        TaskTransform::identity(train.dim)
    };
    transform.apply_table(&mut train);
    transform.apply_table(&mut test);
    let encoder_id = embedder.model_id().to_string();
    Ok(TaskTables { train, train_commands, test, test_commands, encoder_id, transform })
}

/// Embed `tasks` into a table (and their sentences).
pub fn table(
    embedder: &mut TaskEmbedder,
    tasks: &[Task],
) -> anyhow::Result<(TaskTable, Vec<String>)> {
    let texts: Vec<&str> = tasks.iter().map(|t| t.command.as_str()).collect();
    let vectors = embedder.embed(&texts).context("embedding the tasks")?;
    let goals = tasks.iter().map(|t| t.goal).collect();
    Ok((TaskTable::new(&vectors, goals)?, texts.iter().map(|s| s.to_string()).collect()))
}

/// The robot model evaluation uses: the config file given, else the robot recorded in the
/// dataset's first simulated session, else the defaults.
pub fn robot_config_for(
    eval: &EvalConfig,
    dataset: Option<&Dataset>,
) -> anyhow::Result<RobotConfig> {
    if eval.robot_config.is_some() {
        return load_robot_config(eval.robot_config.as_deref());
    }
    let recorded = dataset
        .and_then(|d| d.sessions.iter().find(|s| s.source == "sim"))
        .and_then(|s| serde_json::from_value::<RobotConfig>(s.robot.clone()).ok());
    Ok(recorded.unwrap_or_default())
}

/// Evaluation settings from `[eval]` and the robot (starts keep a body's clearance).
pub fn eval_settings(
    eval: &EvalConfig,
    robot: &RobotConfig,
    collision_radius: f64,
    seed: u64,
) -> EvalSettings {
    EvalSettings {
        agents: eval.agents,
        episodes: eval.episodes,
        steps: eval.steps,
        tau: eval.tau,
        collision_radius,
        success_distance: eval.success_distance,
        start_limit: robot.arena.half() - robot.radius - 0.1,
        seed,
        goals: eval.goals,
    }
}
