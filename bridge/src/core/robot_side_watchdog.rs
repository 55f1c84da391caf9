//! Route on the robot, direction: the bridge's references to Freyja, watched. Freyja holds its
//! last reference forever, so a bridge that dies (SIGKILL, power, a crash) while a robot moves
//! would leave it driving. The bridge republishes a moving reference at its command rate; the
//! watchdog, running beside Freyja, gives ONE stop reference when a moving one is older than
//! its timeout, then stays silent until references come again.

use std::time::{Duration, Instant};

/// What the watchdog knows of one robot's references.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Watch {
    timeout: Duration,
    last: Option<Instant>,
    moving: bool,
    tripped: bool,
}

impl Watch {
    /// A watch that trips when a moving reference is older than `timeout`.
    pub fn new(timeout: Duration) -> Self {
        Self { timeout, last: None, moving: false, tripped: false }
    }

    /// A reference arrived at `now`; `moving`: it commands a non-zero velocity.
    pub fn reference(&mut self, now: Instant, moving: bool) {
        self.last = Some(now);
        self.moving = moving;
        self.tripped = false;
    }

    /// Whether to publish the stop now (true once per silence).
    pub fn due(&mut self, now: Instant) -> bool {
        let Some(last) = self.last else { return false };
        if !self.moving || self.tripped || now.saturating_duration_since(last) <= self.timeout {
            return false;
        }
        self.tripped = true;
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_moving_reference_gone_silent_trips_once() {
        let t0 = Instant::now();
        let ms = |n| t0 + Duration::from_millis(n);
        let mut w = Watch::new(Duration::from_millis(500));
        assert!(!w.due(ms(10_000)), "nothing heard: nothing to stop");
        w.reference(t0, true);
        assert!(!w.due(ms(400)));
        w.reference(ms(400), true);
        assert!(!w.due(ms(800)), "republished in time");
        assert!(w.due(ms(901)));
        assert!(!w.due(ms(2000)), "once");
        // References again: watched again.
        w.reference(ms(3000), true);
        assert!(w.due(ms(3600)));
    }

    #[test]
    fn a_stopped_robot_is_left_alone() {
        let t0 = Instant::now();
        let mut w = Watch::new(Duration::from_millis(500));
        w.reference(t0, false);
        assert!(!w.due(t0 + Duration::from_secs(10)));
    }
}
