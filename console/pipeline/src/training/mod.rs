//! `murmur train`'s machinery: the training config, task tables from the encoder, the update
//! loop with periodic evaluation, metrics JSONL, checkpoints and resume.

mod checkpoint;
mod config;
mod metrics;
mod run;
mod setup;

pub use checkpoint::{
    latest_checkpoint, load_task_transform, load_transition, resolve_checkpoint, save_checkpoint,
    TrainState, TASK_TRANSFORM_FILE, TRAIN_STATE_FILE, TRANSITION_FILE,
};
pub use config::{
    BatchConfig, DataConfig, EvalConfig, ObjectiveConfig, RandomGoals, ScheduleConfig, TrainConfig,
};
pub use metrics::{read as read_metrics, MetricsLog};
pub use run::{train, TrainOptions, TrainSummary};
pub use setup::{
    checkpoint_tasks, eval_settings, load_policy, random_split, robot_config_for, shield,
    task_tables, TaskTables,
};
