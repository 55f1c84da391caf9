//! The summary of one split (train, test, or a user's task file).

use serde::Serialize;

use super::{EpisodeResult, EvalSettings, GoalDraw};

/// Scores over a split's episodes.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SplitReport {
    /// `train`, `test` or the task file's name.
    pub split: String,
    /// Tasks the episodes drew from.
    pub tasks: usize,
    /// Agents per episode.
    pub agents: usize,
    /// Episodes run.
    pub episodes: usize,
    /// Fraction of episodes whose final mean distance was below the success distance.
    pub success_rate: f64,
    /// Mean distance to goal over the episode, averaged over episodes, metres.
    pub mean_distance: f64,
    /// Final mean distance, averaged over episodes, metres.
    pub final_distance: f64,
    /// Colliding agent pairs summed over steps, per episode.
    pub collisions_per_episode: f64,
    /// Fraction of agents (over all episodes) ending within the success distance of their own
    /// goal: the per-robot count the paper's real-world table uses.
    pub agent_success_rate: f64,
    /// Episodes in which two goals were closer than the collision radius.
    pub shared_goal_episodes: usize,
    /// How tasks were drawn.
    pub goals: GoalDraw,
}

impl SplitReport {
    /// Summarise `episodes`.
    pub fn from_episodes(
        split: &str,
        tasks: usize,
        set: &EvalSettings,
        episodes: &[EpisodeResult],
    ) -> Self {
        let n = episodes.len().max(1) as f64;
        let avg = |f: &dyn Fn(&EpisodeResult) -> f64| episodes.iter().map(f).sum::<f64>() / n;
        Self {
            split: split.into(),
            tasks,
            agents: set.agents,
            episodes: episodes.len(),
            success_rate: avg(&|e| if e.success { 1.0 } else { 0.0 }),
            mean_distance: avg(&|e| e.mean_distance),
            final_distance: avg(&|e| e.final_distance),
            collisions_per_episode: avg(&|e| e.collisions as f64),
            agent_success_rate: avg(&|e| e.agents_at_goal as f64) / set.agents.max(1) as f64,
            shared_goal_episodes: episodes.iter().filter(|e| e.shared_goal).count(),
            goals: set.goals,
        }
    }

    /// One line for people.
    pub fn line(&self) -> String {
        format!(
            "{:<6} success {:>5.1}% (agents {:>5.1}%)  mean distance {:.3} m  final {:.3} m  collisions/episode {:.2}  ({} episodes x {} agents, {} tasks, {} with shared goals)",
            self.split,
            self.success_rate * 100.0,
            self.agent_success_rate * 100.0,
            self.mean_distance,
            self.final_distance,
            self.collisions_per_episode,
            self.episodes,
            self.agents,
            self.tasks,
            self.shared_goal_episodes
        )
    }
}
