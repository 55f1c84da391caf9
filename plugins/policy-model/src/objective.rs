//! The objective as a training step sees it: next-state values and an optional regulariser.
//! Through the plugin contract it is the host's objective plugin (`BoundObjective`); the
//! crate's own tests can also pass an objective implementation directly (`Native`).

use murmur_policy_api::model::BoundObjective;
use murmur_policy_api::{Objective, PluginError, QView};

/// What a training step asks of its objective.
pub trait StepObjective {
    /// `V(s')` per row of next-state Q values.
    fn next_value(&self, q_next: QView<'_>, out: &mut [f32]) -> Result<(), PluginError>;
    /// Whether there is a regulariser.
    fn has_regularizer(&self) -> bool;
    /// Regulariser value and its gradient with respect to `q`.
    fn regularizer(
        &self,
        q: QView<'_>,
        data_actions: &[u32],
        grad: &mut [f32],
    ) -> Result<f32, PluginError>;
}

impl StepObjective for BoundObjective<'_> {
    fn next_value(&self, q_next: QView<'_>, out: &mut [f32]) -> Result<(), PluginError> {
        BoundObjective::next_value(self, q_next, out)
    }

    fn has_regularizer(&self) -> bool {
        BoundObjective::has_regularizer(self)
    }

    fn regularizer(
        &self,
        q: QView<'_>,
        data_actions: &[u32],
        grad: &mut [f32],
    ) -> Result<f32, PluginError> {
        BoundObjective::regularizer(self, q, data_actions, grad)
    }
}

/// An objective implementation called in-process.
#[derive(Debug)]
pub struct Native<T>(pub T);

impl<T: Objective> StepObjective for Native<T> {
    fn next_value(&self, q_next: QView<'_>, out: &mut [f32]) -> Result<(), PluginError> {
        self.0.next_value(q_next, out)
    }

    fn has_regularizer(&self) -> bool {
        self.0.has_regularizer()
    }

    fn regularizer(
        &self,
        q: QView<'_>,
        data_actions: &[u32],
        grad: &mut [f32],
    ) -> Result<f32, PluginError> {
        self.0.regularizer(q, data_actions, grad)
    }
}
