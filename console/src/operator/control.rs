//! The control loop's core: which robot has which task, the e-stop, and one policy step for
//! every robot that has a task and a fresh state. Everything else is commanded to stand
//! still, so a robot never keeps an old velocity because the console lost track of it.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::fleet::State;
use super::settle::{settle_all, track};
use super::stated_goals::{behind, clamp, KEEP_DISTANCE};
use murmur_dataset::actions;
use murmur_language::understanding::Understood;
use murmur_language::GoalTasks;
use murmur_pipeline::policy::{boltzmann, QPolicy};
use murmur_pipeline::shield::Shield;

/// A robot's task.
#[derive(Debug, Clone, PartialEq)]
pub struct Assignment {
    /// What the operator typed after the address.
    pub instruction: String,
    /// What it was understood as.
    pub understood: Understood,
    /// The robot it follows (0-based): its goal is made again from both robots' positions.
    pub follow: Option<usize>,
}

/// Why a control request was refused (nothing changed).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ControlError {
    /// Tasks are refused while the e-stop is engaged.
    #[error(
        "the e-stop is engaged: type `release` first (robots stay stopped until given a task)"
    )]
    EStopped,
}

/// Tasks per robot and the e-stop.
#[derive(Debug)]
pub struct Controller {
    tasks: Vec<Option<Assignment>>,
    estop: bool,
    tau: f64,
    rng: ChaCha8Rng,
    shield: Option<Shield>,
    /// Seconds between decisions.
    period: f64,
}

impl Controller {
    /// `n` idle robots, acting with Boltzmann temperature `tau` (seeded), deciding every
    /// `period` seconds.
    pub fn new(n: usize, tau: f64, seed: u64, period: f64) -> Self {
        let rng = ChaCha8Rng::seed_from_u64(seed);
        Self { tasks: vec![None; n], estop: false, tau, rng, shield: None, period }
    }

    /// Keep robots apart with `shield` between the policy and the robots (`None`: off).
    pub fn with_shield(mut self, shield: Option<Shield>) -> Self {
        self.shield = shield;
        self
    }

    /// The safety layer, when on.
    pub fn shield(&self) -> Option<Shield> {
        self.shield
    }

    /// Give robots `idx` (0-based, in range) the task `a`.
    pub fn assign(&mut self, idx: &[usize], a: &Assignment) -> Result<(), ControlError> {
        if self.estop {
            return Err(ControlError::EStopped);
        }
        for &i in idx {
            if let Some(t) = self.tasks.get_mut(i) {
                *t = Some(a.clone());
            }
        }
        Ok(())
    }

    /// Drop the tasks of robots `idx` (they stand still).
    pub fn stop(&mut self, idx: &[usize]) {
        for &i in idx {
            if let Some(t) = self.tasks.get_mut(i) {
                *t = None;
            }
        }
    }

    /// Engage the e-stop: every task dropped, tasks refused until [`Self::release`].
    pub fn estop(&mut self) {
        self.estop = true;
        self.tasks.iter_mut().for_each(|t| *t = None);
    }

    /// Release the e-stop (robots stay idle).
    pub fn release(&mut self) {
        self.estop = false;
    }

    /// The acting temperature.
    pub fn tau(&self) -> f64 {
        self.tau
    }

    /// Whether the e-stop is engaged.
    pub fn engaged(&self) -> bool {
        self.estop
    }

    /// Every robot's task (for `undo`).
    pub fn all_tasks(&self) -> Vec<Option<Assignment>> {
        self.tasks.clone()
    }

    /// Put back tasks from [`Self::all_tasks`] (refused while the e-stop is engaged).
    pub fn restore(&mut self, tasks: Vec<Option<Assignment>>) {
        if !self.estop && tasks.len() == self.tasks.len() {
            self.tasks = tasks;
        }
    }

    /// Robot `i`'s task.
    pub fn task(&self, i: usize) -> Option<&Assignment> {
        self.tasks.get(i).and_then(Option::as_ref)
    }

    /// One velocity per robot: a policy action for each robot with a task and a state, zero
    /// for the rest. The policy sees only the robots it is moving (the others stand still).
    pub fn decide(
        &mut self,
        states: &[Option<State>],
        policy: &mut dyn QPolicy,
    ) -> anyhow::Result<Vec<[f64; 2]>> {
        if self.estop {
            return Ok(vec![[0.0; 2]; self.tasks.len()]);
        }
        let tasks: Vec<Option<Task>> = self
            .tasks
            .iter()
            .map(|t| t.as_ref().map(|a| (a.understood.vector.as_slice(), a.understood.goal)))
            .collect();
        let (tau, rng) = (self.tau, &mut self.rng);
        let mut v = act(&tasks, states, policy, |q| boltzmann(q, tau, rng), self.shield.as_ref())?;
        self.track_followers(states, &mut v);
        Ok(v)
    }

    /// A follower near its spot tracks it ([`track`]) instead of the policy's step.
    fn track_followers(&self, states: &[Option<State>], v: &mut [[f64; 2]]) {
        for (i, task) in self.tasks.iter().enumerate() {
            let Some((a, (l, me))) = task.as_ref().and_then(|a| Some((a, pair(a, i, states)?)))
            else {
                continue;
            };
            if let Some(t) = track([me[0], me[1]], a.understood.goal, l, self.period) {
                v[i] = t;
            }
        }
    }

    /// Move each follower's goal to [`KEEP_DISTANCE`] behind where its leader will be a period
    /// from now at its reported velocity, but not past the leader's own goal (the
    /// goal is made once per decision, so a goal behind where the leader is now would trail
    /// it by a period, and one past where it stops would put the follower on it), kept inside
    /// |north|, |east| <= `limit`. A follower whose leader or own state is missing keeps its
    /// last goal.
    pub fn retarget_followers(&mut self, states: &[Option<State>], goals: &GoalTasks, limit: f64) {
        let leader_goals: Vec<Option<[f64; 2]>> =
            self.tasks.iter().map(|t| t.as_ref().map(|a| a.understood.goal)).collect();
        let period = self.period;
        for (i, task) in self.tasks.iter_mut().enumerate() {
            let Some(a) = task.as_mut() else { continue };
            let Some((l, me)) = pair(a, i, states) else { continue };
            let leader_goal = a.follow.and_then(|k| leader_goals.get(k).copied().flatten());
            let ahead = ahead(l, period, leader_goal);
            let goal = clamp(behind(ahead, [me[0], me[1]], KEEP_DISTANCE), limit);
            a.understood.goal = goal;
            a.understood.vector = goals.stated(goal);
        }
    }

    /// Each robot's task vector and goal (`None`: idle), as a plan rolls them forward.
    pub fn goals(&self) -> Vec<Option<(Vec<f32>, [f64; 2])>> {
        self.tasks
            .iter()
            .map(|t| t.as_ref().map(|a| (a.understood.vector.clone(), a.understood.goal)))
            .collect()
    }
}

/// The states of `a`'s leader and of robot `i` itself, when `a` follows a robot and both have
/// a state.
fn pair(a: &Assignment, i: usize, states: &[Option<State>]) -> Option<(State, State)> {
    let leader = states.get(a.follow?).copied().flatten()?;
    Some((leader, states.get(i).copied().flatten()?))
}

/// Where a robot in state `l` will be `lead` seconds from now at its velocity, stopping at
/// `goal` (its task's) when it would reach it sooner.
fn ahead(l: State, lead: f64, goal: Option<[f64; 2]>) -> [f64; 2] {
    let step = [l[2] * lead, l[3] * lead];
    let travel = step[0].hypot(step[1]);
    match goal {
        Some(g) if (g[0] - l[0]).hypot(g[1] - l[1]) <= travel => g,
        _ => [l[0] + step[0], l[1] + step[1]],
    }
}

/// A robot's task as the policy step takes it: its task vector and its goal.
pub type Task<'a> = (&'a [f32], [f64; 2]);

/// `tasks` (owned vectors) as [`act`] takes them.
pub fn borrowed(tasks: &[Option<(Vec<f32>, [f64; 2])>]) -> Vec<Option<Task<'_>>> {
    tasks.iter().map(|t| t.as_ref().map(|(v, g)| (v.as_slice(), *g))).collect()
}

/// The console's policy step. One velocity per robot: for each robot with a task and a
/// state, the action `pick` chooses from its Q-values, kept clear of every other robot with
/// a state by `shield` when on, and a slow settling velocity instead once it is close to its
/// goal ([`settle_all`]); zero for the rest. The control loop, the plan and the benchmarks
/// all act through this.
pub fn act(
    tasks: &[Option<Task>],
    states: &[Option<State>],
    policy: &mut dyn QPolicy,
    mut pick: impl FnMut(&[f32]) -> usize,
    shield: Option<&Shield>,
) -> anyhow::Result<Vec<[f64; 2]>> {
    let mut out = vec![[0.0; 2]; tasks.len()];
    let active: Vec<(usize, State, &[f32])> = tasks
        .iter()
        .zip(states)
        .enumerate()
        .filter_map(|(i, (t, s))| Some((i, (*s)?, t.as_ref()?.0)))
        .collect();
    if active.is_empty() {
        return Ok(out);
    }
    let obs: Vec<f32> = active.iter().flat_map(|(_, s, _)| s.map(|x| x as f32)).collect();
    let vectors: Vec<f32> = active.iter().flat_map(|(_, _, v)| v.iter().copied()).collect();
    let mut q = vec![0.0f32; active.len() * actions::COUNT];
    policy.q_values(&obs, &vectors, active.len(), &mut q)?;
    let mut chosen: Vec<Option<usize>> = vec![None; tasks.len()];
    let mut rows: Vec<Option<&[f32]>> = vec![None; tasks.len()];
    for ((i, _, _), row) in active.iter().zip(q.chunks(actions::COUNT)) {
        chosen[*i] = Some(pick(row));
        rows[*i] = Some(row);
    }
    if let Some(shield) = shield {
        keep_clear(shield, states, &rows, &mut chosen);
    }
    for (o, c) in out.iter_mut().zip(&chosen) {
        *o = c.and_then(actions::velocity).unwrap_or([0.0; 2]);
    }
    settle_all(&mut out, states, |i| tasks[i].map(|t| t.1));
    Ok(out)
}

/// [`Shield::apply`] over the robots that have a state (a robot without one cannot be
/// avoided where it is not known to be).
fn keep_clear(
    shield: &Shield,
    states: &[Option<State>],
    rows: &[Option<&[f32]>],
    chosen: &mut [Option<usize>],
) {
    let known: Vec<usize> = (0..states.len()).filter(|&i| states[i].is_some()).collect();
    let s: Vec<[f64; 4]> = known.iter().filter_map(|&i| states[i]).collect();
    let r: Vec<Option<&[f32]>> = known.iter().map(|&i| rows[i]).collect();
    let mut c: Vec<Option<usize>> = known.iter().map(|&i| chosen[i]).collect();
    shield.apply(&s, &r, &mut c);
    for (k, &i) in known.iter().enumerate() {
        chosen[i] = c[k];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use murmur_language::understanding::Basis;
    use murmur_pipeline::policy::testing::Towards;

    #[test]
    fn a_leader_is_predicted_to_stop_at_its_goal() {
        let l = [0.0, 0.0, 0.3, 0.0];
        assert_eq!(ahead(l, 1.0, None), [0.3, 0.0]);
        assert_eq!(ahead(l, 1.0, Some([2.0, 0.0])), [0.3, 0.0], "far from its goal");
        assert_eq!(ahead(l, 1.0, Some([0.1, 0.05])), [0.1, 0.05], "it stops there");
    }

    fn task(goal: [f32; 2]) -> Assignment {
        Assignment {
            instruction: "go".into(),
            understood: Understood {
                sentence: "Agent, go".into(),
                vector: goal.to_vec(),
                goal: [f64::from(goal[0]), f64::from(goal[1])],
                basis: Basis::Decoded { spread: 0.0 },
                unsure: None,
                refused: None,
                set_aside: vec![],
            },
            follow: None,
        }
    }

    #[test]
    fn only_robots_with_a_task_and_a_state_move() {
        let mut c = Controller::new(3, 0.0, 0, 1.0);
        c.assign(&[0], &task([1.0, 0.0])).unwrap();
        c.assign(&[2], &task([0.0, -1.0])).unwrap();
        let states = [Some([0.0; 4]), Some([0.0; 4]), Some([0.0; 4])];
        let v = c.decide(&states, &mut Towards).unwrap();
        assert_eq!(v[0], actions::velocity(1).unwrap(), "north");
        assert_eq!(v[1], [0.0; 2], "no task");
        assert_eq!(v[2], actions::velocity(7).unwrap(), "west");
        // A robot without a fresh state is held.
        let v = c.decide(&[None, Some([0.0; 4]), Some([0.0; 4])], &mut Towards).unwrap();
        assert_eq!(v[0], [0.0; 2]);
        c.stop(&[2]);
        assert!(c.task(2).is_none());
        assert_eq!(c.decide(&states, &mut Towards).unwrap()[2], [0.0; 2]);
    }

    #[test]
    fn a_follower_goal_is_made_again_behind_its_leader() {
        let raw = vec![vec![1.1, 0.0, 0.02], vec![-1.1, 0.0, 0.04]];
        let mut train =
            murmur_language::TaskTable::new(&raw, vec![[1.1, 0.0], [-1.1, 0.0]]).unwrap();
        let transform = murmur_language::TaskTransform::fit(&train);
        transform.apply_table(&mut train);
        let goals = GoalTasks::of(&transform, &train).unwrap();
        let mut c = Controller::new(3, 0.0, 0, 1.0);
        let mut follower = task([0.0, 0.0]);
        follower.follow = Some(0);
        c.assign(&[1], &follower).unwrap();
        c.assign(&[2], &task([0.3, 0.3])).unwrap();
        let at = |n: f64, e: f64| Some([n, e, 0.0, 0.0]);
        c.retarget_followers(&[at(1.0, 0.0), at(0.0, 0.0), at(0.0, 1.0)], &goals, 1.7);
        let t = c.task(1).unwrap();
        assert!((t.understood.goal[0] - 0.5).abs() < 1e-12 && t.understood.goal[1].abs() < 1e-12);
        assert_eq!(t.understood.vector, goals.stated([0.5, 0.0]));
        assert_eq!(c.task(2).unwrap().understood.goal, [f64::from(0.3f32); 2], "not a follower");
        // A leader driving east at 0.3 m/s: the goal is behind where it will be in 1 s.
        c.retarget_followers(&[Some([1.0, 0.0, 0.0, 0.3]), at(0.0, 0.3), None], &goals, 1.7);
        let g = c.task(1).unwrap().understood.goal;
        assert!((g[0] - 0.5).abs() < 1e-12 && (g[1] - 0.3).abs() < 1e-12, "{g:?}");
        // The leader by the north wall: the spot behind it stays inside; no leader state: kept.
        c.retarget_followers(&[at(1.7, 0.0), at(1.7, 0.0), None], &goals, 1.7);
        assert_eq!(c.task(1).unwrap().understood.goal, [1.2, 0.0]);
        c.retarget_followers(&[None, at(0.0, 0.0), None], &goals, 1.7);
        assert_eq!(c.task(1).unwrap().understood.goal, [1.2, 0.0]);
    }

    #[test]
    fn the_estop_stops_everything_and_refuses_tasks_until_released() {
        let mut c = Controller::new(2, 0.0, 0, 1.0);
        c.assign(&[0, 1], &task([1.0, 1.0])).unwrap();
        c.estop();
        let states = [Some([0.0; 4]), Some([0.0; 4])];
        assert_eq!(c.decide(&states, &mut Towards).unwrap(), vec![[0.0; 2]; 2]);
        assert_eq!(c.assign(&[0], &task([1.0, 0.0])), Err(ControlError::EStopped));
        c.release();
        assert!(c.task(0).is_none() && c.task(1).is_none(), "released robots stay idle");
        assert_eq!(c.decide(&states, &mut Towards).unwrap(), vec![[0.0; 2]; 2]);
        c.assign(&[1], &task([1.0, 0.0])).unwrap();
        assert_ne!(c.decide(&states, &mut Towards).unwrap()[1], [0.0; 2]);
    }
}
