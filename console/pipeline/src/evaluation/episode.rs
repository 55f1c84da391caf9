//! Episodes: random non-overlapping starts, n distinct tasks, `steps` Boltzmann actions at the
//! policy rate; distance to goal after every step, collisions counted (not modelled).
//!
//! Tasks are drawn so that goals are distinct where the split allows it ([`GoalDraw`]): two
//! robots sent to one spot cannot both reach it (the collision radius, 0.4 m, exceeds twice
//! the success distance's usual slack), so such episodes score crowding, not understanding.

use rand::seq::index::sample;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::{Simulator, SplitReport};
use murmur_dataset::actions;
use murmur_language::TaskTable;

use crate::batch::colliding_pairs;
use crate::policy::{boltzmann, QPolicy};
use crate::shield::Shield;

/// How to evaluate (the paper: 5 episodes of 50 steps, tau 0.01, radius 0.4 m).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EvalSettings {
    /// Agents per episode.
    pub agents: usize,
    /// Episodes per split.
    pub episodes: usize,
    /// Steps per episode.
    pub steps: usize,
    /// Boltzmann temperature for acting.
    pub tau: f64,
    /// Centre-to-centre distance counted as a collision, metres.
    pub collision_radius: f64,
    /// Episode success: final mean distance to goal below this, metres.
    pub success_distance: f64,
    /// Starts are drawn with |north|, |east| at most this, metres.
    pub start_limit: f64,
    /// Seed of starts, task draws and action sampling.
    pub seed: u64,
    /// How agents' tasks are drawn.
    pub goals: GoalDraw,
    /// The safety layer between the policy and the robots, when on.
    pub shield: Option<Shield>,
}

/// How an episode's tasks are drawn from a split.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum GoalDraw {
    /// Distinct tasks whose goals are at least a collision radius apart, while the split has
    /// such goals left; then any distinct tasks (counted in `shared_goal_episodes`).
    #[default]
    Distinct,
    /// Distinct tasks, uniformly, whatever their goals (goals may coincide).
    Any,
    /// Goals drawn uniformly inside the arena, kept apart as `distinct` keeps them (`murmur
    /// eval` scores them as one split, "random"; a goal-output stage only).
    Random,
}

/// One episode's outcome.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EpisodeResult {
    /// Task index of each agent.
    pub tasks: Vec<usize>,
    /// Goal of each agent.
    pub goals: Vec<[f64; 2]>,
    /// Mean over steps and agents of the distance to goal, metres.
    pub mean_distance: f64,
    /// Mean over agents of the distance to goal after the last step, metres.
    pub final_distance: f64,
    /// Agent pairs within the collision radius, summed over steps.
    pub collisions: usize,
    /// `final_distance < success_distance`.
    pub success: bool,
    /// Agents whose own final distance is below the success distance.
    pub agents_at_goal: usize,
    /// Two agents' goals are closer than the collision radius.
    pub shared_goal: bool,
    /// Positions per agent, start included.
    pub trajectories: Vec<Vec<[f64; 2]>>,
}

/// Run one episode of `task_ids.len()` agents from `starts`.
pub fn run_episode(
    sim: &mut dyn Simulator,
    policy: &mut dyn QPolicy,
    tasks: &TaskTable,
    task_ids: &[usize],
    starts: &[[f64; 2]],
    set: &EvalSettings,
    rng: &mut ChaCha8Rng,
) -> anyhow::Result<EpisodeResult> {
    let n = task_ids.len();
    sim.reset(starts)?;
    let goals: Vec<[f64; 2]> = task_ids.iter().map(|t| tasks.goals[*t]).collect();
    let task_buf: Vec<f32> =
        task_ids.iter().flat_map(|t| tasks.vector(*t).iter().copied()).collect();
    let mut trajectories: Vec<Vec<[f64; 2]>> =
        sim.positions().into_iter().map(|p| vec![p]).collect();
    let mut q = vec![0.0f32; n * actions::COUNT];
    let (mut dist_sum, mut last, mut hits, mut at_goal) = (0.0, 0.0, 0, 0);
    for _ in 0..set.steps {
        let obs: Vec<f32> = sim.observe().iter().flat_map(|s| s.map(|x| x as f32)).collect();
        policy.q_values(&obs, &task_buf, n, &mut q)?;
        let mut acts: Vec<Option<usize>> =
            q.chunks(actions::COUNT).map(|row| Some(boltzmann(row, set.tau, rng))).collect();
        if let Some(shield) = &set.shield {
            let states = sim.observe();
            let rows: Vec<Option<&[f32]>> = q.chunks(actions::COUNT).map(Some).collect();
            shield.apply(&states, &rows, &mut acts);
        }
        let acts: Vec<usize> = acts.into_iter().map(|a| a.unwrap_or(0)).collect();
        sim.step(&acts);
        let p = sim.positions();
        last = mean_distance(&p, &goals);
        at_goal = within(&p, &goals, set.success_distance);
        dist_sum += last;
        hits += colliding_pairs(&p, set.collision_radius);
        for (traj, pi) in trajectories.iter_mut().zip(&p) {
            traj.push(*pi);
        }
    }
    Ok(EpisodeResult {
        tasks: task_ids.to_vec(),
        shared_goal: colliding_pairs(&goals, set.collision_radius) > 0,
        goals,
        mean_distance: dist_sum / set.steps.max(1) as f64,
        final_distance: last,
        collisions: hits,
        success: last < set.success_distance,
        agents_at_goal: at_goal,
        trajectories,
    })
}

/// Score `set.episodes` episodes on tasks drawn (without replacement per episode) from
/// `tasks`; returns the summary and every episode.
pub fn evaluate(
    sim: &mut dyn Simulator,
    policy: &mut dyn QPolicy,
    tasks: &TaskTable,
    split: &str,
    set: &EvalSettings,
) -> anyhow::Result<(SplitReport, Vec<EpisodeResult>)> {
    evaluate_with(sim, policy, tasks, split, set, &mut |_| {})
}

/// [`evaluate`], calling `done(n)` after each of its `n` episodes (for progress).
pub fn evaluate_with(
    sim: &mut dyn Simulator,
    policy: &mut dyn QPolicy,
    tasks: &TaskTable,
    split: &str,
    set: &EvalSettings,
    done: &mut dyn FnMut(usize),
) -> anyhow::Result<(SplitReport, Vec<EpisodeResult>)> {
    if tasks.len() < set.agents {
        anyhow::bail!(
            "{split} tasks: {} task(s) for {} agents; every agent needs its own task (use fewer --agents or more tasks)",
            tasks.len(),
            set.agents
        );
    }
    let mut rng = ChaCha8Rng::seed_from_u64(set.seed);
    let mut episodes = Vec::with_capacity(set.episodes);
    for _ in 0..set.episodes {
        let ids = draw_tasks(tasks, set, &mut rng);
        let starts = starts(set, &mut rng);
        episodes.push(run_episode(sim, policy, tasks, &ids, &starts, set, &mut rng)?);
        done(episodes.len());
    }
    Ok((SplitReport::from_episodes(split, tasks.len(), set, &episodes), episodes))
}

/// `set.agents` distinct task indices, goals kept apart as [`GoalDraw`] says.
fn draw_tasks(tasks: &TaskTable, set: &EvalSettings, rng: &mut ChaCha8Rng) -> Vec<usize> {
    let order = sample(rng, tasks.len(), tasks.len()).into_vec();
    if set.goals == GoalDraw::Any {
        return order[..set.agents].to_vec();
    }
    let mut picked: Vec<usize> = Vec::with_capacity(set.agents);
    for &t in &order {
        let g = tasks.goals[t];
        let apart = |o: &usize| distance(tasks.goals[*o], g) >= set.collision_radius;
        if picked.len() < set.agents && picked.iter().all(apart) {
            picked.push(t);
        }
    }
    for &t in &order {
        if picked.len() < set.agents && !picked.contains(&t) {
            picked.push(t);
        }
    }
    picked
}

fn distance(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

fn within(p: &[[f64; 2]], goals: &[[f64; 2]], d: f64) -> usize {
    p.iter().zip(goals).filter(|(a, g)| distance(**a, **g) < d).count()
}

fn mean_distance(p: &[[f64; 2]], goals: &[[f64; 2]]) -> f64 {
    let total: f64 = p.iter().zip(goals).map(|(a, g)| distance(*a, *g)).sum();
    total / p.len().max(1) as f64
}

/// Random starts at least a collision radius apart (best effort after many tries).
fn starts(set: &EvalSettings, rng: &mut ChaCha8Rng) -> Vec<[f64; 2]> {
    let l = set.start_limit;
    let mut out: Vec<[f64; 2]> = Vec::with_capacity(set.agents);
    for _ in 0..set.agents {
        let mut p = [0.0; 2];
        for _ in 0..1000 {
            p = [rng.gen_range(-l..=l), rng.gen_range(-l..=l)];
            if out.iter().all(|q| (p[0] - q[0]).hypot(p[1] - q[1]) > set.collision_radius * 1.5) {
                break;
            }
        }
        out.push(p);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings(goals: GoalDraw) -> EvalSettings {
        EvalSettings {
            agents: 3,
            episodes: 40,
            steps: 50,
            tau: 0.0,
            collision_radius: 0.4,
            success_distance: 0.25,
            start_limit: 1.55,
            seed: 7,
            goals,
            shield: None,
        }
    }

    fn corner_tasks() -> TaskTable {
        let goals: Vec<[f64; 2]> = [(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0), (0.0, 1.0)]
            .iter()
            .flat_map(|&(n, e)| [[n * 1.1, e * 1.1]; 3])
            .collect();
        let vectors: Vec<Vec<f32>> = goals.iter().map(|g| vec![g[0] as f32, g[1] as f32]).collect();
        TaskTable::new(&vectors, goals).unwrap()
    }

    #[test]
    fn any_draw_lets_goals_coincide_and_distinct_does_not() {
        let tasks = corner_tasks();
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let distinct = settings(GoalDraw::Distinct);
        let any = settings(GoalDraw::Any);
        let mut shared_any = 0;
        for _ in 0..200 {
            let d = draw_tasks(&tasks, &distinct, &mut rng);
            let g: Vec<[f64; 2]> = d.iter().map(|t| tasks.goals[*t]).collect();
            assert_eq!(colliding_pairs(&g, 0.4), 0, "{g:?}");
            let a = draw_tasks(&tasks, &any, &mut rng);
            let g: Vec<[f64; 2]> = a.iter().map(|t| tasks.goals[*t]).collect();
            shared_any += usize::from(colliding_pairs(&g, 0.4) > 0);
            let mut u = a.clone();
            u.sort_unstable();
            u.dedup();
            assert_eq!(u.len(), 3, "tasks are distinct either way");
        }
        assert!(shared_any > 20, "{shared_any}");
    }

    #[test]
    fn distinct_draw_falls_back_when_the_split_has_too_few_goals() {
        let goals = vec![[1.1, 1.1]; 4];
        let vectors = vec![vec![0.0f32; 2]; 4];
        let tasks = TaskTable::new(&vectors, goals).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let d = draw_tasks(&tasks, &settings(GoalDraw::Distinct), &mut rng);
        assert_eq!(d.len(), 3);
    }
}
