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

/// Within this of its goal a follower tracks it, metres: farther, the policy drives.
pub const TRACK_WITHIN: f64 = 0.8;
/// A follower's tracking speed at most, m/s (the policy's own speed).
const TRACK_SPEED: f64 = murmur_dataset::actions::SPEED;
/// A follower never closes in on its leader nearer than this within a period, metres (the
/// collision radius, 0.4 m, and a margin).
const TRACK_CLEARANCE: f64 = 0.45;

/// The velocity of a follower at `p` tracking `goal` (a spot behind where its leader, state
/// `leader`, will be a period from now) over the next `period` s: onto the spot in one
/// period, at most [`TRACK_SPEED`]; zero instead when that would close in on the leader
/// nearer than [`TRACK_CLEARANCE`]. `None` farther than [`TRACK_WITHIN`] from
/// the goal (the policy drives). The policy, trained on goals that stand still, chases a
/// goal that moves every period a step behind; tracking keeps the follower where it was told.
pub fn track(p: [f64; 2], goal: [f64; 2], leader: [f64; 4], period: f64) -> Option<[f64; 2]> {
    let e = [goal[0] - p[0], goal[1] - p[1]];
    if e[0].hypot(e[1]) >= TRACK_WITHIN {
        return None;
    }
    let mut v = [e[0] / period, e[1] / period];
    let speed = v[0].hypot(v[1]);
    if speed > TRACK_SPEED {
        v = [v[0] / speed * TRACK_SPEED, v[1] / speed * TRACK_SPEED];
    }
    let gap = |t: f64| {
        let (me, l) = (
            [p[0] + v[0] * t, p[1] + v[1] * t],
            [leader[0] + leader[2] * t, leader[1] + leader[3] * t],
        );
        (me[0] - l[0]).hypot(me[1] - l[1])
    };
    let (now, next) = (gap(0.0), gap(period));
    if next < TRACK_CLEARANCE && next < now {
        return Some([0.0; 2]);
    }
    Some(v)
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

    #[test]
    fn a_follower_tracks_its_spot_behind_a_moving_leader_and_never_closes_in() {
        assert_eq!(track([0.0, 0.0], [1.0, 0.0], [1.5, 0.0, 0.0, 0.0], 1.0), None, "far");
        // The leader drives north at 0.2 m/s, the spot 0.5 m behind where it will be one
        // period later: the follower keeps pace.
        let (mut p, mut l) = ([0.0, 0.0], [0.9, 0.0]);
        for _ in 0..30 {
            let goal = [l[0] + 0.2 - 0.5, l[1]];
            let v = track(p, goal, [l[0], l[1], 0.2, 0.0], 1.0).unwrap();
            p = [p[0] + v[0], p[1] + v[1]];
            l = [l[0] + 0.2, l[1]];
        }
        let gap = (l[0] - p[0]).hypot(l[1] - p[1]);
        assert!((gap - 0.5).abs() < 0.05, "gap {gap}");
        // A leader backing into it: it does not drive on into the leader.
        let v = track([0.0, 0.0], [0.1, 0.0], [0.5, 0.0, -0.1, 0.0], 1.0).unwrap();
        assert_eq!(v, [0.0; 2]);
        let fast = track([0.0, 0.0], [0.79, 0.0], [2.0, 0.0, 1.0, 0.0], 1.0).unwrap();
        assert!((fast[0].hypot(fast[1]) - TRACK_SPEED).abs() < 1e-12, "{fast:?}");
    }
}
