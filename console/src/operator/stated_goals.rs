//! Goals stated outright (`murmur_language::stated`) made concrete for each robot told: a
//! point, a move from where it is, where its last task started, or a spot next to another
//! robot. A follower's goal is made again at every decision from where both robots are.

use murmur_language::stated::StatedGoal;

/// A follower's goal, and where `go to robot N` stops, this far from the other robot's
/// centre, metres: clear of the collision radius (0.4 m) with room for the policy's settle.
pub const KEEP_DISTANCE: f64 = 0.5;

/// One robot's order from a stated goal.
#[derive(Debug, Clone, PartialEq)]
pub struct Order {
    /// The robot (0-based).
    pub robot: usize,
    /// Its goal, `[north, east]` metres.
    pub goal: [f64; 2],
    /// How the goal was found, for the operator.
    pub what: String,
    /// The robot it follows (0-based), whose moves make its goal again.
    pub follow: Option<usize>,
}

/// What a stated goal is resolved against.
#[derive(Debug, Clone, Copy)]
pub struct Fleet<'a> {
    /// Each robot's position, when it has a fresh state.
    pub positions: &'a [Option<[f64; 2]>],
    /// Where each robot's last task started.
    pub origins: &'a [Option<[f64; 2]>],
    /// Goals lie within |north|, |east| <= this, metres.
    pub limit: f64,
}

impl Fleet<'_> {
    fn position(&self, i: usize) -> Result<[f64; 2], String> {
        self.positions
            .get(i)
            .copied()
            .flatten()
            .ok_or_else(|| format!("robot {} has no position yet (no fresh state from it)", i + 1))
    }

    /// The 0-based robot `n` names for robot `i`, or why not.
    fn other(&self, n: usize, i: usize) -> Result<usize, String> {
        let len = self.positions.len();
        if n == 0 || n > len {
            return Err(format!(
                "there is no robot {n}: the fleet has {len} (numbered 1 to {len})"
            ));
        }
        if n - 1 == i {
            return Err(format!("robot {n} cannot go to or follow itself"));
        }
        Ok(n - 1)
    }
}

/// `Ok` when goal `g` lies within |north|, |east| <= `limit` (where a robot's centre can be),
/// else why not.
pub fn inside(g: [f64; 2], limit: f64) -> Result<(), String> {
    if g.iter().all(|x| x.is_finite() && x.abs() <= limit + 1e-9) {
        return Ok(());
    }
    Err(format!(
        "({:+.2} N, {:+.2} E) is outside the arena: goals lie within +-{limit:.2} m north and east",
        g[0], g[1]
    ))
}

/// The orders `goal` gives robots `idx`, or why it cannot (nothing is then changed).
pub fn resolve(goal: StatedGoal, idx: &[usize], fleet: &Fleet<'_>) -> Result<Vec<Order>, String> {
    let mut orders = Vec::with_capacity(idx.len());
    for &robot in idx {
        let (g, what, follow) = match goal {
            StatedGoal::At(g) => (g, "as typed".to_string(), None),
            StatedGoal::Offset(d) => {
                let p = fleet.position(robot)?;
                ([p[0] + d[0], p[1] + d[1]], format!("{goal} of where it was"), None)
            }
            StatedGoal::Back => {
                let o = fleet.origins.get(robot).copied().flatten().ok_or_else(|| {
                    format!("robot {} has had no task to come back from", robot + 1)
                })?;
                (o, "where its last task started".to_string(), None)
            }
            StatedGoal::ToRobot(n) | StatedGoal::Follow(n) => {
                let other = fleet.other(n, robot)?;
                let at = behind(fleet.position(other)?, fleet.position(robot)?, KEEP_DISTANCE);
                let what = match goal {
                    StatedGoal::Follow(_) => {
                        format!("following robot {n}, {KEEP_DISTANCE} m behind")
                    }
                    _ => format!("{KEEP_DISTANCE} m short of robot {n}"),
                };
                (
                    clamp(at, fleet.limit),
                    what,
                    matches!(goal, StatedGoal::Follow(_)).then_some(other),
                )
            }
        };
        inside(g, fleet.limit)?;
        orders.push(Order { robot, goal: g, what, follow });
    }
    Ok(orders)
}

/// The point `keep` from `leader` on the side `follower` is on (straight south of the
/// leader when both stand on one spot): the follower gets there without crossing it.
pub fn behind(leader: [f64; 2], follower: [f64; 2], keep: f64) -> [f64; 2] {
    let (dn, de) = (follower[0] - leader[0], follower[1] - leader[1]);
    let d = dn.hypot(de);
    if d < 1e-9 {
        return [leader[0] - keep, leader[1]];
    }
    [leader[0] + dn / d * keep, leader[1] + de / d * keep]
}

/// `g` moved inside |north|, |east| <= `limit` (a leader by the wall puts the spot behind it
/// past the wall).
pub fn clamp(g: [f64; 2], limit: f64) -> [f64; 2] {
    [g[0].clamp(-limit, limit), g[1].clamp(-limit, limit)]
}

#[cfg(test)]
mod tests {
    use super::*;

    const POS: [Option<[f64; 2]>; 3] = [Some([0.0, 0.0]), Some([1.0, 0.0]), None];

    fn fleet<'a>(origins: &'a [Option<[f64; 2]>]) -> Fleet<'a> {
        Fleet { positions: &POS, origins, limit: 1.7 }
    }

    #[test]
    fn points_and_moves_are_per_robot() {
        let f = fleet(&[None; 3]);
        let o = resolve(StatedGoal::Offset([0.5, 0.0]), &[0, 1], &f).unwrap();
        assert_eq!((o[0].goal, o[1].goal), ([0.5, 0.0], [1.5, 0.0]));
        assert_eq!(o[0].what, "0.50 m north of where it was");
        let o = resolve(StatedGoal::At([0.5, -0.3]), &[0, 1, 2], &f).unwrap();
        assert!(o.iter().all(|o| o.goal == [0.5, -0.3] && o.follow.is_none()));
    }

    #[test]
    fn other_robots_are_approached_from_the_near_side() {
        let f = fleet(&[None; 3]);
        let o = resolve(StatedGoal::ToRobot(2), &[0], &f).unwrap();
        assert!((o[0].goal[0] - 0.5).abs() < 1e-12 && o[0].follow.is_none(), "{o:?}");
        let o = resolve(StatedGoal::Follow(1), &[1], &f).unwrap();
        assert_eq!((o[0].goal, o[0].follow), ([0.5, 0.0], Some(0)));
        assert_eq!(behind([1.0, 1.0], [1.0, 1.0], 0.5), [0.5, 1.0]);
        // By the wall the spot is kept inside.
        let near_wall = [Some([1.6, 0.0]), Some([1.0, 0.0])];
        let f = Fleet { positions: &near_wall, origins: &[None; 2], limit: 1.7 };
        let o = resolve(StatedGoal::ToRobot(2), &[0], &f).unwrap();
        assert!(o[0].goal[0] <= 1.7, "{o:?}");
    }

    #[test]
    fn what_cannot_be_done_is_refused_with_the_reason() {
        let f = fleet(&[None; 3]);
        let err = |g, idx: &[usize]| resolve(g, idx, &f).unwrap_err();
        assert!(err(StatedGoal::At([2.5, 0.0]), &[0]).contains("outside the arena"));
        assert!(err(StatedGoal::At([0.0, f64::NAN]), &[0]).contains("outside the arena"));
        assert!(err(StatedGoal::Offset([0.0, 2.0]), &[1]).contains("+-1.70 m"));
        assert!(err(StatedGoal::Follow(1), &[0]).contains("cannot go to or follow itself"));
        assert!(err(StatedGoal::Follow(7), &[0]).contains("there is no robot 7"));
        assert!(err(StatedGoal::ToRobot(3), &[0]).contains("robot 3 has no position"));
        assert!(err(StatedGoal::Offset([0.1, 0.0]), &[2]).contains("robot 3 has no position"));
        assert!(err(StatedGoal::Back, &[0]).contains("no task to come back from"));
        let f = fleet(&[Some([0.2, 0.3]), None, None]);
        assert_eq!(resolve(StatedGoal::Back, &[0], &f).unwrap()[0].goal, [0.2, 0.3]);
    }
}
