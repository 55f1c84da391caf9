//! The plugin face of the model: `PolicyModel` for the host, through the policy-api shim.

use std::path::Path;

use murmur_policy_api::model::BoundObjective;
use murmur_policy_api::{PluginError, PolicyModel, TrainBatchView};

use crate::config::ModelConfig;
use crate::model::GraphQModel;

/// `graph-q` as the host sees it.
#[derive(Debug)]
pub struct GraphQPlugin(pub GraphQModel);

impl PolicyModel for GraphQPlugin {
    fn new(config: &str) -> Result<Self, PluginError> {
        Ok(Self(GraphQModel::new(ModelConfig::parse(config)?)?))
    }

    fn describe(&self) -> String {
        self.0.config().to_json().to_string()
    }

    fn train_step(
        &mut self,
        batch: TrainBatchView<'_>,
        objective: BoundObjective<'_>,
    ) -> Result<String, PluginError> {
        let m = self.0.train_step(&batch, &objective)?;
        serde_json::to_string(&m).map_err(PluginError::msg)
    }

    fn q_values(
        &mut self,
        obs: &[f32],
        tasks: &[f32],
        batch: usize,
        agents: usize,
        out: &mut [f32],
    ) -> Result<(), PluginError> {
        Ok(self.0.q_values(obs, tasks, batch, agents, out)?)
    }

    fn save(&self, dir: &str) -> Result<(), PluginError> {
        Ok(self.0.save(Path::new(dir))?)
    }

    fn load(&mut self, dir: &str) -> Result<(), PluginError> {
        Ok(self.0.load(Path::new(dir))?)
    }
}
