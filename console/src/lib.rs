//! murmur's console library: plugin registry, task catalogue, data, training, evaluation and
//! the operator UI, shared by the `murmur` binary and the end-to-end tests.

pub mod actions;
pub mod batch;
pub mod collect;
pub mod commands;
pub mod dataset;
pub mod embedding;
pub mod evaluation;
pub mod files;
pub mod operator;
pub mod plugins;
pub mod probe;
pub mod progress;
pub mod representation;
pub mod tasks;
pub mod training;
