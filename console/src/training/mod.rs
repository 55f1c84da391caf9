//! `murmur train`'s machinery: the training config, task tables from the encoder, the update
//! loop with periodic evaluation, metrics JSONL, checkpoints and resume.

mod checkpoint;
mod config;
mod metrics;
mod run;
mod setup;
mod task_encoder;

pub use checkpoint::{
    latest_checkpoint, load_task_transform, load_transition, resolve_checkpoint, save_checkpoint,
    TrainState, TASK_TRANSFORM_FILE, TRAIN_STATE_FILE, TRANSITION_FILE,
};
pub use config::{
    BatchConfig, DataConfig, EvalConfig, ObjectiveConfig, ScheduleConfig, TasksConfig, TrainConfig,
};
pub use metrics::{read as read_metrics, MetricsLog};
pub use run::{train, TrainOptions, TrainSummary};
pub use setup::{
    catalogue, checkpoint_tasks, eval_settings, load_policy, robot_config_for,
    table as setup_table, task_tables, TaskTables,
};
pub use task_encoder::{Reading, TaskEncoder, REPRESENTATION_DIR};
