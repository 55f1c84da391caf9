//! `catalogue.toml`: the prefix, the goal offset and which files hold the templates,
//! locations and the two splits.

use serde::Deserialize;

use super::parse::NamedText;
use super::CatalogueError;

/// The settings file of a catalogue directory.
pub const CATALOGUE_FILE: &str = "catalogue.toml";

/// `catalogue.toml`, every key optional (defaults = the built-in catalogue's layout).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub(crate) struct CatalogueConfig {
    pub prefix: String,
    pub goal_offset: f64,
    pub templates: String,
    pub locations: String,
    pub train: String,
    pub test: String,
}

impl Default for CatalogueConfig {
    fn default() -> Self {
        Self {
            prefix: "Agent, ".into(),
            goal_offset: 1.1,
            templates: "templates.txt".into(),
            locations: "locations.tsv".into(),
            train: "train.txt".into(),
            test: "test.txt".into(),
        }
    }
}

impl CatalogueConfig {
    pub fn parse(file: &NamedText) -> Result<Self, CatalogueError> {
        let cfg: Self = toml::from_str(&file.text)
            .map_err(|e| CatalogueError::File { file: file.name.clone(), msg: e.to_string() })?;
        check_goal_offset(cfg.goal_offset, &file.name)?;
        Ok(cfg)
    }
}

/// The goal offset must be a positive distance.
pub(crate) fn check_goal_offset(k: f64, file: &str) -> Result<(), CatalogueError> {
    if k.is_finite() && k > 0.0 {
        Ok(())
    } else {
        Err(CatalogueError::File {
            file: file.to_string(),
            msg: format!("goal_offset {k} must be a positive number of metres (default 1.1)"),
        })
    }
}
