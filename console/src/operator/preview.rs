//! The plan before anything moves: the same policy rolled forward, greedily, in the robot
//! model from the robots' current states, so the operator sees where each robot will go, when
//! it arrives and whether two robots will come close, before saying yes.

use murmur_robot_model::{Robot, RobotConfig};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::control::{act, borrowed};
use super::fleet::State;
use murmur_pipeline::policy::{boltzmann, QPolicy};
use murmur_pipeline::shield::Shield;

/// How far ahead and how finely a plan looks.
#[derive(Debug, Clone, Copy)]
pub struct PlanSettings {
    /// The policy's period, seconds.
    pub period: f64,
    /// Look this far ahead at most, seconds.
    pub horizon: f64,
    /// A robot this close to its goal has arrived, metres.
    pub arrive_distance: f64,
    /// Centres closer than this are a near-collision, metres.
    pub near_distance: f64,
    /// Rollouts in the noisy robot model, with the console's acting, whose mean last
    /// positions are the plan's [`Plan::ends`] (0: the noiseless rollout's).
    pub samples: usize,
    /// The console's acting temperature, for those rollouts.
    pub tau: f64,
    /// The safety layer the console acts through, when on.
    pub shield: Option<Shield>,
}

/// Two robots predicted to come close.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NearMiss {
    /// The robots (0-based, `a < b`).
    pub a: usize,
    /// The other.
    pub b: usize,
    /// When, seconds from now.
    pub at: f64,
    /// How close their centres come, metres.
    pub distance: f64,
}

/// A predicted future.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Plan {
    /// Each robot's predicted positions, one per period from now (empty for one without a
    /// state).
    pub paths: Vec<Vec<[f64; 2]>>,
    /// When each robot with a goal is predicted to arrive, seconds from now (`None`: not
    /// within the horizon, or no goal).
    pub arrival: Vec<Option<f64>>,
    /// The first near-collision, if any.
    pub near_miss: Option<NearMiss>,
    /// Where each robot is expected to come to rest: the mean last position of the noisy
    /// rollouts (the noiseless path's end without them).
    pub ends: Vec<Option<[f64; 2]>>,
}

impl Plan {
    /// Each robot's last position on the noiseless path.
    fn finals(&self) -> Vec<Option<[f64; 2]>> {
        self.paths.iter().map(|p| p.last().copied()).collect()
    }
}

/// Roll `policy` forward from `states` with `tasks` (a task vector and goal per robot;
/// `None`: it stands still): once greedily in a noiseless copy of `robot` (the paths, arrival
/// times and near-collision shown), then `set.samples` times in the noisy model with the
/// console's acting (where the robots come to rest). Each rollout stops when every robot with
/// a goal has arrived or at the horizon.
pub fn plan(
    states: &[Option<State>],
    tasks: &[Option<(Vec<f32>, [f64; 2])>],
    policy: &mut dyn QPolicy,
    robot: &RobotConfig,
    set: PlanSettings,
) -> anyhow::Result<Plan> {
    let quiet = RobotConfig {
        process_noise: 0.0,
        position_noise: 0.0,
        velocity_noise: 0.0,
        ..robot.clone()
    };
    let mut out = rollout(states, tasks, policy, &quiet, set, None)?;
    out.ends = out.finals();
    if set.samples == 0 {
        return Ok(out);
    }
    let mut sums: Vec<Option<[f64; 2]>> = vec![None; states.len()];
    for seed in 0..set.samples as u64 {
        let noisy = rollout(states, tasks, policy, robot, set, Some(seed))?;
        for (sum, end) in sums.iter_mut().zip(noisy.finals()) {
            *sum = end.map(|e| sum.map_or(e, |s| [s[0] + e[0], s[1] + e[1]]));
        }
    }
    let k = set.samples as f64;
    out.ends = sums.iter().map(|s| s.map(|s| [s[0] / k, s[1] / k])).collect();
    Ok(out)
}

/// One rollout: noiseless and greedy without a `seed`, else the model's noise and the
/// console's acting (measured states, Boltzmann at `set.tau`), seeded.
fn rollout(
    states: &[Option<State>],
    tasks: &[Option<(Vec<f32>, [f64; 2])>],
    policy: &mut dyn QPolicy,
    robot: &RobotConfig,
    set: PlanSettings,
    seed: Option<u64>,
) -> anyhow::Result<Plan> {
    let noise = seed.unwrap_or(0);
    let mut robots: Vec<Option<Robot>> = states
        .iter()
        .enumerate()
        .map(|(i, s)| {
            s.map(|s| Robot::new(robot.clone(), [s[0], s[1]], noise * 1000 + i as u64)).transpose()
        })
        .collect::<Result<_, _>>()?;
    let tau = if seed.is_some() { set.tau } else { 0.0 };
    let borrowed = borrowed(tasks);
    let goal = |i: usize| tasks.get(i).and_then(|t| t.as_ref().map(|(_, g)| *g));
    let n = states.len();
    let mut out = Plan {
        paths: vec![Vec::new(); n],
        arrival: vec![None; n],
        near_miss: None,
        ends: vec![None; n],
    };
    let mut now: Vec<Option<State>> = states.to_vec();
    let mut rng = ChaCha8Rng::seed_from_u64(noise);
    let steps = (set.horizon / set.period).ceil().max(1.0) as usize;
    for step in 1..=steps {
        // The policy keeps acting on an arrived robot, as the console's control does.
        let v = act(&borrowed, &now, policy, |q| boltzmann(q, tau, &mut rng), set.shield.as_ref())?;
        for (i, r) in robots.iter_mut().enumerate() {
            let Some(r) = r else { continue };
            r.command(v[i]);
            r.advance(set.period);
            // The policy sees what the console would: measured states when noisy.
            let seen = if seed.is_some() { r.measure() } else { r.truth() };
            now[i] = Some([seen.p[0], seen.p[1], seen.v[0], seen.v[1]]);
            out.paths[i].push(r.truth().p);
        }
        let at = step as f64 * set.period;
        for i in 0..n {
            let (Some(g), Some(p)) = (goal(i), out.paths[i].last()) else { continue };
            if out.arrival[i].is_none() && (p[0] - g[0]).hypot(p[1] - g[1]) < set.arrive_distance {
                out.arrival[i] = Some(at);
            }
        }
        if out.near_miss.is_none() {
            out.near_miss = closest_pair(&out.paths, step - 1, set.near_distance)
                .map(|(a, b, distance)| NearMiss { a, b, at, distance });
        }
        if (0..n).all(|i| goal(i).is_none() || out.arrival[i].is_some()) {
            break;
        }
    }
    Ok(out)
}

/// The closest pair of robots at path index `k` nearer than `limit`.
fn closest_pair(paths: &[Vec<[f64; 2]>], k: usize, limit: f64) -> Option<(usize, usize, f64)> {
    let mut best: Option<(usize, usize, f64)> = None;
    for a in 0..paths.len() {
        for b in a + 1..paths.len() {
            let (Some(p), Some(q)) = (paths[a].get(k), paths[b].get(k)) else { continue };
            let d = (p[0] - q[0]).hypot(p[1] - q[1]);
            if d < limit && best.is_none_or(|x| d < x.2) {
                best = Some((a, b, d));
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use murmur_pipeline::policy::testing::Towards;

    fn set() -> PlanSettings {
        PlanSettings {
            period: 1.0,
            horizon: 30.0,
            arrive_distance: 0.25,
            near_distance: 0.4,
            samples: 0,
            tau: 0.01,
            shield: None,
        }
    }

    fn task(g: [f64; 2]) -> Option<(Vec<f32>, [f64; 2])> {
        Some((vec![g[0] as f32, g[1] as f32], g))
    }

    #[test]
    fn a_robot_sent_north_is_predicted_to_arrive_and_an_idle_one_stays() {
        let states = [Some([0.0, 0.0, 0.0, 0.0]), Some([-1.0, 1.0, 0.0, 0.0])];
        let tasks = [task([1.1, 0.0]), None];
        let p = plan(&states, &tasks, &mut Towards, &RobotConfig::default(), set()).unwrap();
        let t = p.arrival[0].expect("arrives");
        assert!((2.0..10.0).contains(&t), "1.1 m at 0.3 m/s: {t} s");
        let end = p.ends[0].unwrap();
        assert!((end[0] - 1.1).abs() < 0.25 && end[1].abs() < 0.1, "{end:?}");
        let still = p.ends[1].unwrap();
        assert!((still[0] + 1.0).abs() < 0.01 && (still[1] - 1.0).abs() < 0.01, "{still:?}");
        assert_eq!(p.arrival[1], None);
        assert_eq!(p.near_miss, None);
    }

    #[test]
    fn two_robots_sent_through_each_other_are_a_near_miss() {
        let states = [Some([0.0, -1.0, 0.0, 0.0]), Some([0.0, 1.0, 0.0, 0.0])];
        let tasks = [task([0.0, 1.1]), task([0.0, -1.1])];
        let p = plan(&states, &tasks, &mut Towards, &RobotConfig::default(), set()).unwrap();
        let m = p.near_miss.expect("they meet in the middle");
        assert_eq!((m.a, m.b), (0, 1));
        assert!(m.distance < 0.4 && m.at > 1.0 && m.at < 6.0, "{m:?}");
    }

    #[test]
    fn noisy_rollouts_average_to_where_the_robots_come_to_rest() {
        let states = [Some([0.0, 0.0, 0.0, 0.0])];
        let tasks = [task([1.1, 0.0])];
        let set = PlanSettings { samples: 8, ..set() };
        let p = plan(&states, &tasks, &mut Towards, &RobotConfig::default(), set).unwrap();
        let end = p.ends[0].unwrap();
        assert!((end[0] - 1.1).abs() < 0.25 && end[1].abs() < 0.1, "{end:?}");
        assert_eq!(p, plan(&states, &tasks, &mut Towards, &RobotConfig::default(), set).unwrap());
    }

    #[test]
    fn a_robot_without_state_has_no_path() {
        let p = plan(&[None], &[task([1.0, 0.0])], &mut Towards, &RobotConfig::default(), set())
            .unwrap();
        assert!(p.paths[0].is_empty() && p.arrival[0].is_none());
    }
}
