//! Drawing batches: transitions uniformly with replacement, tasks without replacement per row.

use murmur_policy_api::TrainBatchView;
use rand::seq::index::sample;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

use murmur_language::{GoalTasks, TaskTable};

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
    /// `[batch, agents]`: which task each agent got ([`RANDOM_GOAL`] for a random goal).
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

/// The task id of an agent given a random goal instead of a catalogue task.
pub const RANDOM_GOAL: usize = usize::MAX;

/// Goals drawn anywhere inside the arena for a share of the agents.
#[derive(Debug, Clone)]
pub struct GoalDraws {
    /// How a goal becomes a task vector.
    pub goals: GoalTasks,
    /// Share of agents given a random goal, 0..1.
    pub share: f64,
    /// Goals are drawn with |north|, |east| at most this, metres.
    pub limit: f64,
}

/// Makes batches from a dataset and a task table.
#[derive(Debug)]
pub struct Sampler {
    rows: Vec<Transition>,
    tasks: TaskTable,
    agents: usize,
    batch: usize,
    reward: RewardSettings,
    random: Option<GoalDraws>,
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
        Ok(Self { rows, tasks, agents, batch, reward, random: None })
    }

    /// Give a share of the agents random goals (the same width as the task table's vectors).
    pub fn with_random_goals(mut self, random: GoalDraws) -> anyhow::Result<Self> {
        if self.tasks.dim != murmur_language::GOAL_DIM {
            anyhow::bail!("random goals need goal task vectors, these are {}-d", self.tasks.dim);
        }
        self.random = Some(random);
        Ok(self)
    }

    /// An agent's task id and goal, its vector appended to `vectors`: its catalogue task's,
    /// or a random goal's.
    fn task(&self, task: usize, rng: &mut ChaCha8Rng, vectors: &mut Vec<f32>) -> (usize, [f64; 2]) {
        match &self.random {
            Some(r) if rng.gen_bool(r.share) => {
                let (goal, v) = r.goals.draw(r.limit, rng);
                vectors.extend_from_slice(&v);
                (RANDOM_GOAL, goal)
            }
            _ => {
                vectors.extend_from_slice(self.tasks.vector(task));
                (task, self.tasks.goals[task])
            }
        }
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
                let (id, goal) = self.task(task, rng, &mut out.tasks);
                s[i] = t.s;
                next[i] = t.next;
                goals[i] = goal;
                out.obs.extend(t.s.iter().map(|x| *x as f32));
                out.next_obs.extend(t.next.iter().map(|x| *x as f32));
                out.actions.push(u32::from(t.a));
                out.task_ids.push(id);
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
    fn a_share_of_agents_get_random_goals_rewarded_as_their_own() {
        let vectors: Vec<Vec<f32>> =
            (0..4).map(|i| vec![1.1 * (i % 2) as f32, -1.1 * (i / 2) as f32, 0.02]).collect();
        let goals: Vec<[f64; 2]> = vectors.iter().map(|v| [v[0].into(), v[1].into()]).collect();
        let mut tasks = TaskTable::new(&vectors, goals).unwrap();
        let transform = murmur_language::TaskTransform::fit(&tasks);
        transform.apply_table(&mut tasks);
        let goals = GoalTasks::of(&transform, &tasks).unwrap();
        let draws = GoalDraws { goals: goals.clone(), share: 0.5, limit: 1.6 };
        let s = Sampler::new(rows(), tasks, 2, 400, RewardSettings::default())
            .unwrap()
            .with_random_goals(draws)
            .unwrap();
        let mut b = Batch::default();
        s.fill(&mut ChaCha8Rng::seed_from_u64(2), &mut b);
        b.view().validate().unwrap();
        let random: Vec<usize> = (0..800).filter(|k| b.task_ids[*k] == RANDOM_GOAL).collect();
        assert!((300..500).contains(&random.len()), "about half: {}", random.len());
        // A random agent's vector is its goal's, and its reward is progress toward that goal.
        for &k in &random {
            let v = &b.tasks[k * 3..k * 3 + 3];
            let raw: Vec<f32> =
                v.iter().zip(&transform.mean).map(|(x, m)| x * transform.scale + m).collect();
            assert!(raw[0].abs() <= 1.6 + 1e-4 && raw[1].abs() <= 1.6 + 1e-4, "{raw:?}");
            let (p, p2) =
                ([b.obs[k * 4], b.obs[k * 4 + 1]], [b.next_obs[k * 4], b.next_obs[k * 4 + 1]]);
            let d = |p: [f32; 2]| (p[0] - raw[0]).hypot(p[1] - raw[1]);
            if b.dones[k] == 0.0 && (d(p) - d(p2)).abs() > 1e-3 {
                assert_eq!((d(p) - d(p2)).signum(), b.rewards[k].signum(), "agent {k}");
            }
        }
        let plain = Sampler::new(
            rows(),
            TaskTable::new(&vec![vec![0.0; 5]; 3], vec![[0.0; 2]; 3]).unwrap(),
            2,
            1,
            RewardSettings::default(),
        )
        .unwrap();
        assert!(plain.with_random_goals(GoalDraws { goals, share: 0.5, limit: 1.6 }).is_err());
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
