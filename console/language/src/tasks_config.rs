//! `[tasks]`: which catalogue the policy trains and is evaluated on, the sentence encoder,
//! the standardisation and the representation stage; and the two things every user of the
//! section needs from it (the catalogue it names, a table of encoded tasks).

use std::path::PathBuf;

use anyhow::Context;
use serde::{Deserialize, Serialize};

use crate::catalogue::{Catalogue, Task};
use crate::embedding::Embedder;
use crate::representation::RepresentationConfig;
use crate::TaskTable;

/// `[tasks]`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TasksConfig {
    /// A task catalogue directory (default: the built-in one from configs/tasks).
    pub catalogue: Option<PathBuf>,
    /// Goal offset k in metres (default: the catalogue's, 1.1).
    pub goal_offset: Option<f64>,
    /// Sentence-encoder model directory (default: $MURMUR_MODEL_DIR or the setup's MiniLM).
    pub model_dir: Option<PathBuf>,
    /// Centre and scale task vectors by the training tasks' statistics (see
    /// `crate::TaskTransform`); default true.
    pub standardize: Option<bool>,
    /// The task-representation stage between encoder and policy (encoder settings,
    /// catalogue augmentation, post-processing, vector or decoded-goal output; see
    /// `representation::RepresentationConfig` and docs/language.md). Unset: the
    /// encoder's sentence vector as it is.
    pub representation: Option<RepresentationConfig>,
}

impl TasksConfig {
    /// The catalogue this section names, with its goal offset.
    pub fn load_catalogue(&self) -> anyhow::Result<Catalogue> {
        let mut cat = match &self.catalogue {
            Some(dir) => Catalogue::from_dir(dir)?,
            None => Catalogue::builtin(),
        };
        if let Some(k) = self.goal_offset {
            cat = cat.with_goal_offset(k)?;
        }
        Ok(cat)
    }
}

/// Embed `tasks` into a table (and their sentences).
pub fn table(embedder: &mut Embedder, tasks: &[Task]) -> anyhow::Result<(TaskTable, Vec<String>)> {
    let texts: Vec<&str> = tasks.iter().map(|t| t.command.as_str()).collect();
    let vectors = embedder.embed(&texts).context("embedding the tasks")?;
    let goals = tasks.iter().map(|t| t.goal).collect();
    Ok((TaskTable::new(&vectors, goals)?, texts.iter().map(|s| s.to_string()).collect()))
}
