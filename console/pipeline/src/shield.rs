//! The safety layer between the policy and the robots: before a period's actions are sent,
//! each robot's position one period ahead is predicted (the robot's first-order velocity lag
//! from its reported velocity to the commanded one), and a robot whose action would bring it
//! within the clearance of another robot's predicted position takes instead its best-valued
//! action that keeps clear, or, when none does, the one that keeps farthest. A pair already
//! closer than the clearance may still move apart. Robots the policy does not move (idle,
//! stopped) are obstacles that hold their course.
//!
//! The policy was trained to avoid collisions with a penalty; the shield makes it a rule, and
//! keeps the policy's choice whenever that choice is clear, so goals are reached as before.

use murmur_dataset::actions;
use serde::{Deserialize, Serialize};

/// How the shield predicts and how much room it keeps.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Shield {
    /// Predicted centres are kept at least this far apart, metres.
    pub clearance: f64,
    /// One decision period, seconds.
    pub period: f64,
    /// The robot's velocity time constant, seconds.
    pub time_constant: f64,
}

/// Passes over the robots: a robot that changes its action can make an earlier one's
/// choice unsafe, and a second pass catches that.
const PASSES: usize = 2;

impl Shield {
    /// Where a robot at `state` (`[p_north, p_east, v_north, v_east]`) is after one period
    /// with velocity command `u`.
    fn ahead(&self, state: &[f64; 4], u: [f64; 2]) -> [f64; 2] {
        let (t, tau) = (self.period, self.time_constant.max(1e-6));
        let lag = tau * (1.0 - (-t / tau).exp());
        let step = |p: f64, v: f64, u: f64| p + u * t + (v - u) * lag;
        [step(state[0], state[2], u[0]), step(state[1], state[3], u[1])]
    }

    /// Change `chosen` (one action per robot; `None`: a robot the policy does not move) so
    /// that no robot's predicted position comes within the clearance of another's, keeping
    /// each choice that is clear. `q[i]` ranks robot `i`'s alternatives. Returns how many
    /// actions were changed.
    pub fn apply(
        &self,
        states: &[[f64; 4]],
        q: &[Option<&[f32]>],
        chosen: &mut [Option<usize>],
    ) -> usize {
        let vel = |a: usize| actions::velocity(a).unwrap_or([0.0; 2]);
        let mut ahead: Vec<[f64; 2]> = states
            .iter()
            .zip(chosen.iter())
            .map(|(s, c)| self.ahead(s, c.map_or([s[2], s[3]], vel)))
            .collect();
        let original: Vec<Option<usize>> = chosen.to_vec();
        for _ in 0..PASSES {
            for i in 0..states.len() {
                let (Some(current), Some(row)) = (chosen[i], q.get(i).copied().flatten()) else {
                    continue;
                };
                let pick = self.pick(i, current, row, states, &ahead);
                chosen[i] = Some(pick);
                ahead[i] = self.ahead(&states[i], vel(pick));
            }
        }
        chosen.iter().zip(&original).filter(|(a, b)| a != b).count()
    }

    /// Robot `i`'s action: `current` when clear, else the best-valued clear one, else the one
    /// whose nearest predicted neighbour is farthest.
    fn pick(
        &self,
        i: usize,
        current: usize,
        row: &[f32],
        states: &[[f64; 4]],
        ahead: &[[f64; 2]],
    ) -> usize {
        let now = [states[i][0], states[i][1]];
        let clear = |a: usize| {
            let p = self.ahead(&states[i], actions::velocity(a).unwrap_or([0.0; 2]));
            (0..ahead.len()).filter(|&j| j != i).all(|j| {
                let d = dist(p, ahead[j]);
                d >= self.clearance || d > dist(now, [states[j][0], states[j][1]]) + 1e-9
            })
        };
        if clear(current) {
            return current;
        }
        let mut order: Vec<usize> = (0..actions::COUNT.min(row.len())).collect();
        order.sort_by(|a, b| row[*b].total_cmp(&row[*a]));
        if let Some(a) = order.iter().copied().find(|a| clear(*a)) {
            return a;
        }
        let room = |a: usize| {
            let p = self.ahead(&states[i], actions::velocity(a).unwrap_or([0.0; 2]));
            (0..ahead.len())
                .filter(|&j| j != i)
                .map(|j| dist(p, ahead[j]))
                .fold(f64::INFINITY, f64::min)
        };
        order.into_iter().max_by(|a, b| room(*a).total_cmp(&room(*b))).unwrap_or(0)
    }
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

#[cfg(test)]
mod tests {
    use super::*;

    const SHIELD: Shield = Shield { clearance: 0.45, period: 1.0, time_constant: 0.3 };

    /// Q rows that prefer `best`, then the others by index.
    fn prefer(best: usize) -> Vec<f32> {
        (0..actions::COUNT).map(|a| if a == best { 1.0 } else { -(a as f32) * 0.01 }).collect()
    }

    #[test]
    fn a_clear_choice_is_kept() {
        let states = [[0.0, 0.0, 0.0, 0.0], [0.0, 2.0, 0.0, 0.0]];
        let rows = [prefer(1), prefer(5)];
        let q: Vec<Option<&[f32]>> = rows.iter().map(|r| Some(r.as_slice())).collect();
        let mut chosen = [Some(1), Some(5)];
        assert_eq!(SHIELD.apply(&states, &q, &mut chosen), 0);
        assert_eq!(chosen, [Some(1), Some(5)]);
    }

    #[test]
    fn two_robots_driving_at_each_other_are_kept_apart() {
        // 0.8 m apart on an east-west line, robot 0 driving east, robot 1 west: both moving
        // would close to about 0.2 m.
        let states = [[0.0, 0.0, 0.0, 0.3], [0.0, 0.8, 0.0, -0.3]];
        let rows = [prefer(3), prefer(7)];
        let q: Vec<Option<&[f32]>> = rows.iter().map(|r| Some(r.as_slice())).collect();
        let mut chosen = [Some(3), Some(7)];
        assert!(SHIELD.apply(&states, &q, &mut chosen) >= 1);
        let vel = |a: Option<usize>| actions::velocity(a.unwrap()).unwrap();
        let a = SHIELD.ahead(&states[0], vel(chosen[0]));
        let b = SHIELD.ahead(&states[1], vel(chosen[1]));
        assert!(dist(a, b) >= SHIELD.clearance - 1e-9, "{chosen:?}: {a:?} {b:?}");
    }

    #[test]
    fn a_standing_robot_is_an_obstacle_and_a_close_pair_may_part() {
        // Robot 1 is idle (None) right in robot 0's way.
        let states = [[0.0, 0.0, 0.0, 0.0], [0.0, 0.5, 0.0, 0.0]];
        let row = prefer(3);
        let q = [Some(row.as_slice()), None];
        let mut chosen = [Some(3), None];
        SHIELD.apply(&states, &q, &mut chosen);
        assert_ne!(chosen[0], Some(3), "not into the standing robot");
        assert_eq!(chosen[1], None, "the idle robot is not driven");
        // Already 0.3 m apart: driving away (west) is allowed although still close.
        let states = [[0.0, 0.0, 0.0, 0.0], [0.0, 0.3, 0.0, 0.0]];
        let row = prefer(7);
        let mut chosen = [Some(7), None];
        assert_eq!(SHIELD.apply(&states, &[Some(row.as_slice()), None], &mut chosen), 0);
    }

    #[test]
    fn the_lag_is_in_the_prediction() {
        // Moving east at 0.3 m/s, told to stop: it still covers tau * 0.3 * (1 - e^-T/tau).
        let p = SHIELD.ahead(&[0.0, 0.0, 0.0, 0.3], [0.0, 0.0]);
        assert!((p[1] - 0.3 * 0.3 * (1.0 - (-1.0f64 / 0.3).exp())).abs() < 1e-12, "{p:?}");
        let p = SHIELD.ahead(&[0.0, 0.0, 0.0, 0.0], [0.3, 0.0]);
        assert!(p[0] > 0.2 && p[0] < 0.3, "{p:?}");
    }
}
