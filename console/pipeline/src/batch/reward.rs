//! Reward and termination (DESIGN section 1): for agent i with goal r_i,
//! R_i = (|p_i - r_i| - |p'_i - r_i|) * (1 + |v'_i| + |v_i|) - penalty * c_i, done_i = c_i,
//! c_i = 1 when p'_i is within the collision radius of another agent's p'_j or outside the arena.

use serde::{Deserialize, Serialize};

/// Reward settings (the `[batch]` table of a training config holds them).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RewardSettings {
    /// Agents closer than this (centre to centre, metres) have collided (the paper: 0.4).
    pub collision_radius: f64,
    /// Scale of the collision / arena-exit penalty (the paper: 1).
    pub collision_penalty: f64,
    /// Side of the square arena centred on the origin, metres.
    pub arena_size: f64,
}

impl Default for RewardSettings {
    fn default() -> Self {
        Self { collision_radius: 0.4, collision_penalty: 1.0, arena_size: 3.8 }
    }
}

/// Per agent: whether its position is within `radius` of any other agent's position.
pub fn collisions(p: &[[f64; 2]], radius: f64) -> Vec<bool> {
    (0..p.len()).map(|i| (0..p.len()).any(|j| j != i && dist(p[i], p[j]) < radius)).collect()
}

/// Number of agent pairs closer than `radius`.
pub fn colliding_pairs(p: &[[f64; 2]], radius: f64) -> usize {
    (0..p.len()).map(|i| (i + 1..p.len()).filter(|&j| dist(p[i], p[j]) < radius).count()).sum()
}

/// Rewards and dones of one batch row. States are `[p_north, p_east, v_north, v_east]`.
pub fn reward_row(
    s: &[[f64; 4]],
    next: &[[f64; 4]],
    goals: &[[f64; 2]],
    set: &RewardSettings,
    rewards: &mut [f32],
    dones: &mut [f32],
) {
    let p_next: Vec<[f64; 2]> = next.iter().map(|x| [x[0], x[1]]).collect();
    let hit = collisions(&p_next, set.collision_radius);
    let half = set.arena_size / 2.0;
    for i in 0..s.len() {
        let (p, p2) = ([s[i][0], s[i][1]], p_next[i]);
        let outside = p2[0].abs() > half || p2[1].abs() > half;
        let c = if hit[i] || outside { 1.0 } else { 0.0 };
        let progress = dist(p, goals[i]) - dist(p2, goals[i]);
        let speed = s[i][2].hypot(s[i][3]) + next[i][2].hypot(next[i][3]);
        rewards[i] = (progress * (1.0 + speed) - set.collision_penalty * c) as f32;
        dones[i] = c as f32;
    }
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(s: &[[f64; 4]], next: &[[f64; 4]], goals: &[[f64; 2]]) -> (Vec<f32>, Vec<f32>) {
        let mut r = vec![0.0; s.len()];
        let mut d = vec![0.0; s.len()];
        reward_row(s, next, goals, &RewardSettings::default(), &mut r, &mut d);
        (r, d)
    }

    #[test]
    fn progress_toward_the_goal_is_positive_and_away_negative() {
        let goal = [[1.0, 0.0]];
        let (r, d) = row(&[[0.0, 0.0, 0.0, 0.0]], &[[0.3, 0.0, 0.3, 0.0]], &goal);
        // 0.3 m closer, speed term 1 + 0.3 + 0.
        assert!((r[0] - 0.39).abs() < 1e-6, "{r:?}");
        assert_eq!(d[0], 0.0);
        let (r, _) = row(&[[0.0, 0.0, 0.3, 0.0]], &[[-0.3, 0.0, -0.3, 0.0]], &goal);
        assert!(r[0] < 0.0, "{r:?}");
        let (r, _) = row(&[[0.0, 0.0, 0.0, 0.0]], &[[0.0, 0.0, 0.0, 0.0]], &goal);
        assert_eq!(r[0], 0.0);
    }

    #[test]
    fn collisions_terminate_both_agents_with_a_penalty() {
        let s = [[0.0, 0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0], [-1.5, -1.5, 0.0, 0.0]];
        let next = [[0.0, 0.0, 0.0, 0.0], [0.3, 0.0, 0.0, 0.0], [-1.5, -1.5, 0.0, 0.0]];
        let goals = [[0.0, 0.0], [0.0, 0.0], [-1.5, -1.5]];
        let (r, d) = row(&s, &next, &goals);
        assert_eq!(d, vec![1.0, 1.0, 0.0]);
        assert!((r[0] + 1.0).abs() < 1e-6, "{r:?}");
        // Agent 1 made 0.7 m of progress but collided.
        assert!((r[1] - (0.7 - 1.0)).abs() < 1e-6, "{r:?}");
        assert_eq!(r[2], 0.0);
        // Just outside the radius is no collision.
        assert_eq!(collisions(&[[0.0, 0.0], [0.41, 0.0]], 0.4), vec![false, false]);
        assert_eq!(colliding_pairs(&[[0.0, 0.0], [0.1, 0.0], [0.0, 0.1], [1.0, 1.0]], 0.4), 3);
    }

    #[test]
    fn leaving_the_arena_terminates() {
        let (r, d) = row(&[[1.8, 0.0, 0.0, 0.0]], &[[1.95, 0.0, 0.0, 0.0]], &[[0.0, 0.0]]);
        assert_eq!(d[0], 1.0);
        assert!(r[0] < -1.0, "{r:?}");
        let (_, d) = row(&[[1.8, 0.0, 0.0, 0.0]], &[[1.9, -1.9, 0.0, 0.0]], &[[0.0, 0.0]]);
        assert_eq!(d[0], 0.0, "the boundary is inside");
    }
}
