//! Speed limit and arena geofence, applied to every velocity before it becomes a reference.

use murmur_robot_model::Arena;

/// Limits for one robot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Largest commanded speed, m/s (the direction is kept when scaling down).
    pub max_speed: f64,
    /// The arena the robot must stay inside.
    pub arena: Arena,
    /// Robot body radius, metres: the fence keeps the whole body inside.
    pub radius: f64,
    /// How far ahead the fence looks, seconds: a velocity that would cross the fence within
    /// this time is cut to the speed that just reaches it.
    pub lookahead: f64,
}

/// A limited velocity and what limited it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limited {
    /// The velocity to send, `[north, east]`.
    pub v: [f64; 2],
    /// The speed limit scaled it down.
    pub speed_clamped: bool,
    /// The geofence cut at least one axis.
    pub fence_clamped: bool,
}

impl Limits {
    /// Scale to the speed limit, then cut any axis that would carry the body out of the arena
    /// within `lookahead` from position `p`. Inward motion is never cut, so a robot outside
    /// the fence can always be driven back in.
    pub fn apply(&self, v: [f64; 2], p: [f64; 2]) -> Limited {
        let v = if v.iter().all(|c| c.is_finite()) { v } else { [0.0; 2] };
        let speed = v[0].hypot(v[1]);
        let speed_clamped = speed > self.max_speed;
        let scale = if speed_clamped { self.max_speed / speed } else { 1.0 };
        let mut out = [v[0] * scale, v[1] * scale];
        let lim = (self.arena.half() - self.radius).max(0.0);
        let mut fence_clamped = false;
        for i in 0..2 {
            let room_pos = ((lim - p[i]) / self.lookahead).max(0.0);
            let room_neg = ((-lim - p[i]) / self.lookahead).min(0.0);
            let cut = out[i].clamp(room_neg, room_pos);
            if cut != out[i] {
                fence_clamped = true;
                out[i] = cut;
            }
        }
        Limited { v: out, speed_clamped, fence_clamped }
    }

    /// Clamp a reference position into the arena (for `pos-vel` references).
    pub fn clamp_position(&self, p: [f64; 2]) -> [f64; 2] {
        self.arena.clamp(p, self.radius)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limits() -> Limits {
        Limits { max_speed: 0.5, arena: Arena { size: 4.0 }, radius: 0.25, lookahead: 0.5 }
    }

    #[test]
    fn speed_is_scaled_with_direction_kept() {
        let l = limits().apply([0.6, 0.8], [0.0, 0.0]);
        assert!(l.speed_clamped && !l.fence_clamped);
        assert!((l.v[0] - 0.3).abs() < 1e-12 && (l.v[1] - 0.4).abs() < 1e-12);
        let l = limits().apply([0.1, -0.2], [0.0, 0.0]);
        assert_eq!(l.v, [0.1, -0.2]);
        assert!(!l.speed_clamped && !l.fence_clamped);
    }

    #[test]
    fn fence_cuts_outward_motion_only() {
        // 0.1 m from the body limit (1.75), lookahead 0.5 s: at most 0.2 m/s outward.
        let l = limits().apply([0.4, 0.0], [1.65, 0.0]);
        assert!(l.fence_clamped);
        assert!((l.v[0] - 0.2).abs() < 1e-9, "{:?}", l.v);
        // Inward is untouched.
        assert_eq!(limits().apply([-0.4, 0.0], [1.65, 0.0]).v, [-0.4, 0.0]);
        // Outside already: outward is zero, inward allowed; the other axis is unaffected.
        let l = limits().apply([0.3, -0.3], [2.5, -1.0]);
        assert_eq!(l.v, [0.0, -0.3]);
        let l = limits().apply([-0.3, 0.0], [-1.9, 0.0]);
        assert_eq!(l.v, [0.0, 0.0]);
    }

    #[test]
    fn non_finite_is_zero_and_positions_clamp() {
        assert_eq!(limits().apply([f64::NAN, 0.1], [0.0, 0.0]).v, [0.0, 0.0]);
        assert_eq!(limits().clamp_position([3.0, -3.0]), [1.75, -1.75]);
    }
}
