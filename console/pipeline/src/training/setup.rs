//! What training, evaluation and the console share: task tables (sentences through the
//! [`SentenceReader`]), a checkpoint's policy, the robot model for evaluation and the evaluation settings.

use std::path::Path;

use anyhow::Context;
use murmur_policy_api::host::ModelInstance;
use murmur_policy_api::PluginKind;
use murmur_robot_model::RobotConfig;

use super::{
    load_task_transform, EvalConfig, RandomGoals, TrainConfig, TrainState, TASK_TRANSFORM_FILE,
};
use crate::evaluation::EvalSettings;
use crate::load_robot_config;
use crate::shield::Shield;
use murmur_dataset::Dataset;
use murmur_language::{GoalTasks, TaskTable, TaskTransform};
use murmur_language::{SentenceReader, TasksConfig, REPRESENTATION_DIR};
use murmur_policy_api::host::Registry;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Train and test tasks with their vectors.
#[derive(Debug)]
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
    /// What turns any further sentence into a task vector the same way.
    pub encoder: SentenceReader,
}

/// Encode the catalogue's train and test tasks; a representation stage is loaded from
/// `saved` (a checkpoint's directory) when it holds one, else fitted.
pub fn task_tables(
    registry: &Registry,
    cfg: &TasksConfig,
    saved: Option<&Path>,
) -> anyhow::Result<TaskTables> {
    let cat = cfg.load_catalogue()?;
    let stage_dir = saved.map(|d| d.join(REPRESENTATION_DIR));
    let mut encoder = SentenceReader::open(registry, cfg, &cat, stage_dir.as_deref())?;
    let (mut train, train_commands) = encoder.table(cat.train())?;
    let (mut test, test_commands) = encoder.table(cat.test())?;
    // A checkpoint's own standardisation, else one fitted on the training tasks.
    let saved_transform = saved.filter(|d| d.join(TASK_TRANSFORM_FILE).is_file());
    let transform = match saved_transform {
        Some(dir) => load_task_transform(dir)?,
        None if cfg.standardize.unwrap_or(true) => TaskTransform::fit(&train),
        None => TaskTransform::identity(train.dim),
    };
    transform.apply_table(&mut train);
    transform.apply_table(&mut test);
    let encoder_id = encoder.model_id().to_string();
    Ok(TaskTables { train, train_commands, test, test_commands, encoder_id, transform, encoder })
}

/// The policy of checkpoint `dir` (trained with `cfg`): its model plugin, rebuilt and loaded.
pub fn load_policy(
    registry: &Registry,
    cfg: &TrainConfig,
    dir: &Path,
) -> anyhow::Result<ModelInstance> {
    let lib = registry.load(PluginKind::PolicyModel, &cfg.model_plugin)?;
    let mut model = ModelInstance::create(&lib, &cfg.model_toml()?)
        .with_context(|| format!("rebuilding the model of {}", dir.display()))?;
    let d = dir.to_str().ok_or_else(|| anyhow::anyhow!("{} is not UTF-8", dir.display()))?;
    model.load(d).with_context(|| format!("loading checkpoint {}", dir.display()))?;
    Ok(model)
}

/// The task tables of checkpoint `dir` (its own stage and standardisation); refused when this
/// machine's encoder is not the one the checkpoint was trained with.
pub fn checkpoint_tasks(
    registry: &Registry,
    cfg: &TrainConfig,
    state: &TrainState,
    dir: &Path,
) -> anyhow::Result<TaskTables> {
    let t = task_tables(registry, &cfg.tasks, Some(dir))?;
    if t.encoder_id != state.encoder_id {
        anyhow::bail!(
            "the checkpoint was trained with another sentence encoder (id {}), this one is {}",
            state.encoder_id,
            t.encoder_id
        );
    }
    Ok(t)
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

/// Evaluation settings from `[eval]` and the robot (starts keep a body's clearance), for a
/// policy acting every `period` seconds.
pub fn eval_settings(
    eval: &EvalConfig,
    robot: &RobotConfig,
    collision_radius: f64,
    period: f64,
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
        shield: shield(eval.shield, robot, period),
    }
}

/// The safety layer for a robot acting every `period` seconds (`None`: clearance 0, off).
pub fn shield(clearance: f64, robot: &RobotConfig, period: f64) -> Option<Shield> {
    (clearance > 0.0).then_some(Shield { clearance, period, time_constant: robot.time_constant })
}

/// The "random" split: `count` goals drawn uniformly inside the arena, at least the margin of
/// `[batch] random_goals` (else [`RandomGoals::DEFAULT_MARGIN`]) inside the walls, seeded.
/// `None` for a policy that reads sentence vectors: a random point has no sentence.
pub fn random_split(
    cfg: &TrainConfig,
    tables: &TaskTables,
    robot: &RobotConfig,
    count: usize,
    seed: u64,
) -> Option<(TaskTable, Vec<String>)> {
    let goals = GoalTasks::of(&tables.transform, &tables.train)?;
    let margin = cfg.batch.random_goals.map_or(RandomGoals::DEFAULT_MARGIN, |r| r.margin);
    let limit = (robot.arena.half() - margin).max(0.0);
    Some(goals.random_table(count, limit, &mut ChaCha8Rng::seed_from_u64(seed)))
}
