//! Route ROS 2 -> Zenoh, direction: robot state to the fleet. The pure per-robot state relay:
//! decides whether a received CurrentState is forwarded, and keeps the counters the status
//! output shows.

use std::time::Instant;

use crate::msg::{to_payload, CurrentState};

use super::zenoh_to_ros_command::StateView;

/// Counters for one robot's state stream.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct StateCounters {
    /// Valid states received from ROS 2.
    pub received: u64,
    /// States put on Zenoh.
    pub relayed: u64,
    /// Samples that were not a valid CurrentState (bad CDR): counted and dropped.
    pub malformed: u64,
    /// Decoded but unusable (a NaN or infinite number): counted and dropped.
    pub invalid: u64,
    /// Zenoh refused the put.
    pub send_failed: u64,
}

/// What to do with one received sample.
#[derive(Debug, Clone, PartialEq)]
pub enum Relay {
    /// Put these bytes on the robot's Zenoh state key.
    Forward {
        /// CDR payload with the 4-byte header.
        payload: Vec<u8>,
    },
    /// Dropped (already counted).
    Drop,
}

/// One robot's state relay.
#[derive(Debug, Clone, Default)]
pub struct StateRelay {
    counters: StateCounters,
    latest: Option<StateView>,
}

impl StateRelay {
    /// A relay that has seen nothing.
    pub fn new() -> Self {
        Self::default()
    }

    /// A sample arrived at `now`: `Err` is a deserialisation failure from the DDS reader.
    pub fn on_sample<E>(&mut self, now: Instant, sample: Result<&CurrentState, E>) -> Relay {
        let Ok(state) = sample else {
            self.counters.malformed += 1;
            return Relay::Drop;
        };
        if !state.is_finite() {
            self.counters.invalid += 1;
            return Relay::Drop;
        }
        self.counters.received += 1;
        self.latest = Some(StateView { p: state.position(), yaw: state.yaw(), at: now });
        match to_payload(state) {
            Ok(payload) => Relay::Forward { payload },
            Err(_) => {
                // Encoding a decoded value cannot fail for these types; count it if it does.
                self.counters.send_failed += 1;
                Relay::Drop
            }
        }
    }

    /// The Zenoh put finished.
    pub fn on_sent(&mut self, ok: bool) {
        if ok {
            self.counters.relayed += 1;
        } else {
            self.counters.send_failed += 1;
        }
    }

    /// The latest valid state.
    pub fn latest(&self) -> Option<StateView> {
        self.latest
    }

    /// The counters.
    pub fn counters(&self) -> StateCounters {
        self.counters
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msg::from_payload;

    #[test]
    fn valid_states_are_forwarded_and_bad_ones_counted() {
        let mut r = StateRelay::new();
        let t = Instant::now();
        let mut s = CurrentState::default();
        s.state_vector[0] = 1.5;
        s.state_vector[8] = 0.2;
        let Relay::Forward { payload } = r.on_sample::<()>(t, Ok(&s)) else {
            panic!("a valid state must be forwarded")
        };
        assert_eq!(from_payload::<CurrentState>(&payload).unwrap(), s);
        r.on_sent(true);
        assert_eq!(r.latest().unwrap().p, [1.5, 0.0]);
        assert_eq!(r.on_sample(t, Err("bad cdr")), Relay::Drop);
        s.state_vector[3] = f64::NAN;
        assert_eq!(r.on_sample::<()>(t, Ok(&s)), Relay::Drop);
        r.on_sent(false);
        let c = r.counters();
        assert_eq!((c.received, c.relayed, c.malformed, c.invalid, c.send_failed), (1, 1, 1, 1, 1));
        // The NaN state did not replace the last good one.
        assert_eq!(r.latest().unwrap().p, [1.5, 0.0]);
    }
}
