//! Sentence -> goal: what murmur understands a typed sentence as, before any robot moves.
//!
//! The task catalogue ([`catalogue`]), the sentence encoder behind an on-disk cache
//! ([`embedding`]), the task-representation stage that turns encoder vectors into what the
//! policy reads ([`representation`]), the latent-space probe and the confidence it is
//! calibrated with ([`probe`]), and [`SentenceReader`], which puts them together so that a
//! sentence means the same task vector in training, evaluation and the console. What a
//! sentence was understood as is [`understanding`]. No TUI and no network here: the console,
//! training and evaluation all take it from this crate.

#![forbid(unsafe_code)]

pub mod catalogue;
pub mod embedding;
pub mod files;
mod goal_tasks;
pub mod place_words;
pub mod plain;
pub mod probe;
mod reader;
pub mod relations;
pub mod representation;
pub mod sequence;
pub mod site;
mod site_names;
mod spelling;
mod standardise;
pub mod stated;
mod table;
mod tasks_config;
pub mod team_forms;
pub mod understanding;

pub use goal_tasks::{GoalTasks, GOAL_DIM};
pub use reader::{OtherReading, Reading, SentenceReader, REPRESENTATION_DIR};
pub use standardise::TaskTransform;
pub use table::TaskTable;
pub use tasks_config::{table, TasksConfig};
