//! Drawing batches: transitions uniformly with replacement, tasks without replacement per row.

use murmur_policy_api::TrainBatchView;
use rand::seq::index::sample;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

use murmur_language::TaskTable;

use super::{reward_row, RewardSettings};
use murmur_dataset::Transition;

/// Observation width: `[p_north, p_east, v_north, v_east]`.
pub const OBS_DIM: usize = 4;

/// Reusable batch buffers, laid out as the plugin contract's `TrainBatchView`.
#[derive(Debug, Clone, Default)]
pub struct Batch {
    /// Rows.
    pub batch: usize,
    /// Agents per row.
    pub agents: usize,
    /// Task vector width.
    pub task_dim: usize,
    /// `[batch, agents, 4]`.
    pub obs: Vec<f32>,
    /// `[batch, agents, 4]`.
    pub next_obs: Vec<f32>,
    /// `[batch, agents, task_dim]`.
    pub tasks: Vec<f32>,
    /// `[batch, agents]`.
    pub actions: Vec<u32>,
    /// `[batch, agents]`.
    pub rewards: Vec<f32>,
    /// `[batch, agents]`.
    pub dones: Vec<f32>,
    /// `[batch, agents]`: which task each agent got (for tests and diagnostics).
    pub task_ids: Vec<usize>,
}

impl Batch {
    /// The view a model plugin's `train_step` takes.
    pub fn view(&self) -> TrainBatchView<'_> {
        TrainBatchView {
            batch: self.batch,
            agents: self.agents,
            obs_dim: OBS_DIM,
            task_dim: self.task_dim,
            obs: &self.obs,
            next_obs: &self.next_obs,
            tasks: &self.tasks,
            actions: &self.actions,
            rewards: &self.rewards,
            dones: &self.dones,
        }
    }
}

/// Makes batches from a dataset and a task table.
#[derive(Debug)]
pub struct Sampler {
    rows: Vec<Transition>,
    tasks: TaskTable,
    agents: usize,
    batch: usize,
    reward: RewardSettings,
}

impl Sampler {
    /// A sampler of `batch` rows of `agents` agents. Fails when there are fewer tasks than
    /// agents (tasks are drawn without replacement) or no transitions.
    pub fn new(
        rows: Vec<Transition>,
        tasks: TaskTable,
        agents: usize,
        batch: usize,
        reward: RewardSettings,
    ) -> anyhow::Result<Self> {
        if rows.is_empty() {
            anyhow::bail!("no transitions to sample from");
        }
        if agents == 0 || batch == 0 {
            anyhow::bail!(
                "batch size and agents must be at least 1 (got {batch} rows of {agents})"
            );
        }
        if tasks.len() < agents {
            anyhow::bail!(
                "{agents} agents need at least {agents} distinct tasks, got {}",
                tasks.len()
            );
        }
        Ok(Self { rows, tasks, agents, batch, reward })
    }

    /// Fill `out` with a fresh batch drawn with `rng`.
    pub fn fill(&self, rng: &mut ChaCha8Rng, out: &mut Batch) {
        let (b, n, d) = (self.batch, self.agents, self.tasks.dim);
        out.batch = b;
        out.agents = n;
        out.task_dim = d;
        out.obs.clear();
        out.next_obs.clear();
        out.tasks.clear();
        out.actions.clear();
        out.task_ids.clear();
        out.rewards.resize(b * n, 0.0);
        out.dones.resize(b * n, 0.0);
        let mut s = vec![[0.0; 4]; n];
        let mut next = vec![[0.0; 4]; n];
        let mut goals = vec![[0.0; 2]; n];
        for row in 0..b {
            let picked = sample(rng, self.tasks.len(), n);
            for (i, task) in picked.iter().enumerate() {
                let t = &self.rows[rng.gen_range(0..self.rows.len())];
                s[i] = t.s;
                next[i] = t.next;
                goals[i] = self.tasks.goals[task];
                out.obs.extend(t.s.iter().map(|x| *x as f32));
                out.next_obs.extend(t.next.iter().map(|x| *x as f32));
                out.tasks.extend_from_slice(self.tasks.vector(task));
                out.actions.push(u32::from(t.a));
                out.task_ids.push(task);
            }
            let span = row * n..(row + 1) * n;
            reward_row(
                &s,
                &next,
                &goals,
                &self.reward,
                &mut out.rewards[span.clone()],
                &mut out.dones[span],
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn rows() -> Vec<Transition> {
        (0..50)
            .map(|i| {
                let x = i as f64 * 0.05 - 1.2;
                Transition {
                    t: i as f64,
                    s: [x, 0.0, 0.0, 0.0],
                    a: (i % 9) as u8,
                    next: [x + 0.1, 0.0, 0.1, 0.0],
                }
            })
            .collect()
    }

    #[test]
    fn tasks_are_without_replacement_and_shapes_match_the_contract() {
        let vectors: Vec<Vec<f32>> = (0..5).map(|i| vec![i as f32; 3]).collect();
        let goals = (0..5).map(|i| [i as f64, 0.0]).collect();
        let tasks = TaskTable::new(&vectors, goals).unwrap();
        let data = rows();
        let s =
            Sampler::new(data.clone(), tasks.clone(), 5, 64, RewardSettings::default()).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let mut b = Batch::default();
        s.fill(&mut rng, &mut b);
        b.view().validate().unwrap();
        for row in b.task_ids.chunks(5) {
            let mut r = row.to_vec();
            r.sort_unstable();
            assert_eq!(r, vec![0, 1, 2, 3, 4], "every task exactly once when n = tasks");
        }
        // Agent i's task vector is task i's.
        for (k, id) in b.task_ids.iter().enumerate() {
            assert_eq!(b.tasks[k * 3], *id as f32);
        }
        // Transitions are drawn with replacement: with 64 x 5 draws from 50 rows some repeat.
        let mut firsts: Vec<i64> =
            b.obs.chunks(4).map(|o| (o[0] * 1000.0).round() as i64).collect();
        firsts.sort_unstable();
        firsts.dedup();
        assert!(firsts.len() < 64 * 5);
        assert!(Sampler::new(data.clone(), tasks.clone(), 6, 1, RewardSettings::default()).is_err());
    }

    #[test]
    fn same_seed_same_batch() {
        let vectors: Vec<Vec<f32>> = (0..8).map(|i| vec![i as f32; 2]).collect();
        let tasks = TaskTable::new(&vectors, vec![[0.0, 0.0]; 8]).unwrap();
        let data = rows();
        let s =
            Sampler::new(data.clone(), tasks.clone(), 3, 16, RewardSettings::default()).unwrap();
        let draw = |seed| {
            let mut b = Batch::default();
            s.fill(&mut ChaCha8Rng::seed_from_u64(seed), &mut b);
            (b.obs, b.task_ids, b.rewards)
        };
        assert_eq!(draw(3), draw(3));
        assert_ne!(draw(3), draw(4));
    }
}
