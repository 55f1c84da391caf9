//! # `graph-q`: murmur's policy model plugin
//!
//! The graph Q network of "Language-Conditioned Offline RL for Multi-Robot Navigation" in
//! candle: a graph layer over the fully connected team graph, two blocks, a dueling head; an
//! ensemble reduced by min; Polyak-averaged targets; AdamW with linear warm-up. The pairwise
//! layer is computed from per-agent products by fused CPU kernels (exact, and several times
//! cheaper than the literal concatenation); task products are cached for acting.
//! See `docs/model.md`.

pub mod act;
pub mod adamw;
pub mod checkpoint;
pub mod composed;
pub mod config;
pub mod error;
pub mod fused;
pub mod init;
pub mod ln_leaky;
pub mod loss;
pub mod matvec;
pub mod matvec_bf16;
pub mod model;
pub mod network;
pub mod objective;
pub mod plugin;
pub mod target;
pub mod task_rows;

pub use config::ModelConfig;
pub use error::ModelError;
pub use model::{GraphQModel, StepMetrics};
pub use plugin::GraphQPlugin;

murmur_policy_api::export_model!(
    GraphQPlugin,
    name = "graph-q",
    description = "Graph Q network (candle): pairwise graph layer, dueling head, min-ensemble, Polyak targets, AdamW"
);
