//! Scoring a decoder on a set of tasks: goal error per task and per member (seed), the
//! spread over seeds, and the ensemble's own error.

use serde::Serialize;

use super::decoder::{combine, distance, GoalDecoder, GoalEstimate};
use super::ProbeError;
use crate::catalogue::Task;

/// One task's result.
#[derive(Debug, Clone, Serialize)]
pub struct TaskScore {
    /// The sentence.
    pub command: String,
    /// Its true goal.
    pub goal: [f64; 2],
    /// Mean over members of each member's goal error, metres.
    pub mean_error_m: f64,
    /// The ensemble's estimate.
    pub estimate: GoalEstimate,
    /// Error of the ensemble's estimate, metres.
    pub ensemble_error_m: f64,
}

/// A split's result.
#[derive(Debug, Clone, Serialize)]
pub struct SplitScore {
    /// `train`, `test`, or the task file's name.
    pub name: String,
    /// Each member's mean goal error over the tasks, in seed order.
    pub per_seed_mean_m: Vec<f64>,
    /// Mean of `per_seed_mean_m`.
    pub mean_m: f64,
    /// Standard deviation of `per_seed_mean_m` (0 for one seed).
    pub std_m: f64,
    /// Mean error of the ensemble estimate.
    pub ensemble_mean_m: f64,
    /// Per task.
    pub per_task: Vec<TaskScore>,
}

/// Score `decoder` on `tasks`, whose vectors are the rows of `x`.
pub fn score(
    name: &str,
    decoder: &mut GoalDecoder,
    tasks: &[Task],
    x: &[f32],
) -> Result<SplitScore, ProbeError> {
    let members = decoder.member_goals(x)?;
    if members.iter().any(|m| m.len() != tasks.len()) {
        return Err(ProbeError::Invalid(format!(
            "{name}: {} tasks but vectors for another count",
            tasks.len()
        )));
    }
    let estimates = combine(&members);
    let per_seed_mean_m: Vec<f64> = members
        .iter()
        .map(|m| mean(m.iter().zip(tasks).map(|(g, t)| distance(*g, t.goal))))
        .collect();
    let per_task: Vec<TaskScore> = tasks
        .iter()
        .enumerate()
        .map(|(i, t)| TaskScore {
            command: t.command.clone(),
            goal: t.goal,
            mean_error_m: mean(members.iter().map(|m| distance(m[i], t.goal))),
            estimate: estimates[i],
            ensemble_error_m: distance(estimates[i].goal, t.goal),
        })
        .collect();
    let m = mean(per_seed_mean_m.iter().copied());
    let std_m = mean(per_seed_mean_m.iter().map(|v| (v - m).powi(2))).sqrt();
    Ok(SplitScore {
        name: name.to_string(),
        mean_m: m,
        std_m,
        ensemble_mean_m: mean(per_task.iter().map(|t| t.ensemble_error_m)),
        per_seed_mean_m,
        per_task,
    })
}

/// Arithmetic mean (0 for nothing).
pub fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    if n == 0 {
        0.0
    } else {
        s / n as f64
    }
}
