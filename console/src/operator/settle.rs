//! The last few centimetres. The policy's actions are 0.3 m/s for a whole period, so it
//! brings a robot to within 0.1-0.2 m of its goal and then steps around it. Close to its goal
//! a robot is instead brought onto it by a proportional controller at low speed, so robots
//! told spots a line apart stand where they were told.

/// Within this of its goal a robot settles, metres.
pub const SETTLE_WITHIN: f64 = 0.3;
/// Velocity per metre of error, 1/s (times the 1 s period: 60 % of the error per decision).
const GAIN: f64 = 0.6;
/// The settling speed at most, m/s.
const MAX_SPEED: f64 = 0.12;
/// Closer than this a robot stands still, metres.
const DONE_WITHIN: f64 = 0.02;

/// The settling velocity of a robot at `p` with goal `goal`, or `None` when it is farther
/// than [`SETTLE_WITHIN`] (the policy drives it).
pub fn settle(p: [f64; 2], goal: [f64; 2]) -> Option<[f64; 2]> {
    let e = [goal[0] - p[0], goal[1] - p[1]];
    let d = e[0].hypot(e[1]);
    if d >= SETTLE_WITHIN {
        return None;
    }
    if d < DONE_WITHIN {
        return Some([0.0; 2]);
    }
    let speed = (GAIN * d).min(MAX_SPEED);
    Some([e[0] / d * speed, e[1] / d * speed])
}

/// Replace the velocity of every robot (with a state and a goal) that is close to its goal
/// by its settling one.
pub fn settle_all(
    v: &mut [[f64; 2]],
    states: &[Option<[f64; 4]>],
    goal: impl Fn(usize) -> Option<[f64; 2]>,
) {
    for (i, (v, s)) in v.iter_mut().zip(states).enumerate() {
        if let Some(slow) = s.zip(goal(i)).and_then(|(s, g)| settle([s[0], s[1]], g)) {
            *v = slow;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn near_the_goal_a_robot_creeps_onto_it_and_stops() {
        assert_eq!(settle([0.0, 0.0], [1.0, 0.0]), None, "far: the policy's");
        let v = settle([0.0, 0.0], [0.1, 0.0]).unwrap();
        assert!((v[0] - 0.06).abs() < 1e-12 && v[1] == 0.0, "{v:?}");
        let v = settle([0.0, 0.0], [0.0, -0.29]).unwrap();
        assert!((v[1] + 0.12).abs() < 1e-12, "capped: {v:?}");
        assert_eq!(settle([0.0, 0.0], [0.01, 0.0]), Some([0.0; 2]));
        // A simple 1 s loop converges.
        let mut p = [0.0, 0.0];
        for _ in 0..8 {
            let v = settle(p, [0.2, 0.1]).unwrap_or([0.0; 2]);
            p = [p[0] + v[0], p[1] + v[1]];
        }
        assert!((p[0] - 0.2).hypot(p[1] - 0.1) < DONE_WITHIN + 1e-9, "{p:?}");
    }
}
