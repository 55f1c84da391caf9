//! Goals as task vectors. A stage whose output is a goal hands the policy
//! `[north, east, spread]`, standardised; so any point of the arena is a task the policy can
//! be given, not only a catalogue place. Training draws such goals (random goals inside the
//! arena), evaluation scores them (`murmur eval --goals random`) and the console sends them
//! for goals the operator states (coordinates, relative moves, other robots). All three build
//! the vector here, the way the stage's own decodes are built.

use rand::Rng;

use crate::{TaskTable, TaskTransform};

/// Width of a goal-output stage's vector: north, east, spread.
pub const GOAL_DIM: usize = 3;

/// Turns goals into the policy's task vectors, with spreads like the training tasks' own.
#[derive(Debug, Clone, PartialEq)]
pub struct GoalTasks {
    transform: TaskTransform,
    /// The training tasks' decoded spreads, metres (before standardisation), ascending.
    spreads: Vec<f32>,
}

impl GoalTasks {
    /// From a checkpoint's standardisation and its standardised training tasks; `None` when
    /// the tasks are not goals (a policy that reads sentence vectors).
    pub fn of(transform: &TaskTransform, train: &TaskTable) -> Option<Self> {
        if train.dim != GOAL_DIM || transform.mean.len() != GOAL_DIM || train.is_empty() {
            return None;
        }
        let mut spreads: Vec<f32> = (0..train.len())
            .map(|i| train.vector(i)[2] * transform.scale + transform.mean[2])
            .collect();
        spreads.sort_by(f32::total_cmp);
        Some(Self { transform: transform.clone(), spreads })
    }

    /// The task vector of `goal` decoded with `spread`.
    pub fn vector(&self, goal: [f64; 2], spread: f32) -> Vec<f32> {
        let mut v = vec![goal[0] as f32, goal[1] as f32, spread];
        self.transform.apply(&mut v);
        v
    }

    /// The median training spread: a stated goal is as certain as a well understood sentence.
    pub fn typical_spread(&self) -> f32 {
        self.spreads[self.spreads.len() / 2]
    }

    /// The task vector of a goal stated outright (coordinates, another robot).
    pub fn stated(&self, goal: [f64; 2]) -> Vec<f32> {
        self.vector(goal, self.typical_spread())
    }

    /// A goal drawn uniformly with |north|, |east| <= `limit`, with the spread of a random
    /// training task.
    pub fn draw(&self, limit: f64, rng: &mut impl Rng) -> ([f64; 2], Vec<f32>) {
        let goal = [rng.gen_range(-limit..=limit), rng.gen_range(-limit..=limit)];
        let spread = self.spreads[rng.gen_range(0..self.spreads.len())];
        (goal, self.vector(goal, spread))
    }

    /// A table of `count` goals drawn as [`Self::draw`] does, named by their coordinates.
    pub fn random_table(
        &self,
        count: usize,
        limit: f64,
        rng: &mut impl Rng,
    ) -> (TaskTable, Vec<String>) {
        let (mut vectors, mut goals, mut names) = (Vec::new(), Vec::new(), Vec::new());
        for _ in 0..count {
            let (g, v) = self.draw(limit, rng);
            names.push(format!("go to {:.2}, {:.2}", g[0], g[1]));
            goals.push(g);
            vectors.push(v);
        }
        let dim = GOAL_DIM;
        let table = TaskTable { dim, vectors: vectors.concat(), goals };
        (table, names)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn tasks() -> (TaskTransform, TaskTable) {
        let raw = vec![vec![1.1, 0.0, 0.02], vec![-1.1, 0.0, 0.04], vec![0.0, 1.1, 0.03]];
        let goals = vec![[1.1, 0.0], [-1.1, 0.0], [0.0, 1.1]];
        let mut t = TaskTable::new(&raw, goals).unwrap();
        let tr = TaskTransform::fit(&t);
        tr.apply_table(&mut t);
        (tr, t)
    }

    #[test]
    fn a_goal_is_standardised_like_a_decoded_training_task() {
        let (tr, train) = tasks();
        let g = GoalTasks::of(&tr, &train).unwrap();
        // The training task's own goal and spread give back its own vector.
        let v = g.vector([-1.1, 0.0], 0.04);
        for (a, b) in v.iter().zip(train.vector(1)) {
            assert!((a - b).abs() < 1e-5, "{v:?} vs {:?}", train.vector(1));
        }
        assert!((g.typical_spread() - 0.03).abs() < 1e-6);
        assert_eq!(g.stated([0.5, -0.5]), g.vector([0.5, -0.5], 0.03));
    }

    #[test]
    fn random_goals_stay_inside_the_limit_and_repeat_with_the_seed() {
        let (tr, train) = tasks();
        let g = GoalTasks::of(&tr, &train).unwrap();
        let draw = |seed| g.random_table(200, 1.6, &mut ChaCha8Rng::seed_from_u64(seed));
        let (t, names) = draw(1);
        assert_eq!((t.len(), t.dim, names.len()), (200, 3, 200));
        assert!(t.goals.iter().flatten().all(|x| x.abs() <= 1.6));
        assert!(t.goals.iter().any(|x| x[0] > 1.2) && t.goals.iter().any(|x| x[1] < -1.2));
        assert_eq!(draw(1).0, t);
        assert_ne!(draw(2).0, t);
    }

    #[test]
    fn sentence_vectors_are_not_goals() {
        let raw = vec![vec![0.1; 384], vec![0.2; 384]];
        let t = TaskTable::new(&raw, vec![[0.0; 2]; 2]).unwrap();
        assert!(GoalTasks::of(&TaskTransform::fit(&t), &t).is_none());
    }
}
