//! murmur's console library: plugin registry, task catalogue, data, training, evaluation and
//! the operator UI, shared by the `murmur` binary and the end-to-end tests.

pub mod commands;
pub mod plugins;
pub mod embedding;
pub mod tasks;
pub mod actions;
pub mod batch;
pub mod collect;
pub mod dataset;
pub mod evaluation;
pub mod files;
pub mod progress;
pub mod training;
pub mod probe;
