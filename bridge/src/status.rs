//! What the bridge reports about itself: per robot (state rate, last state age, counters) and
//! for the Zenoh command path, plus the one-line-per-robot text the binary prints.

use std::fmt::Write as _;
use std::time::Duration;

use crate::core::{StateCounters, Why};
use crate::names::RobotId;

/// Counters of the references published to one robot.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RefCounters {
    /// References published (commands and zeros).
    pub published: u64,
    /// Zero references published by the deadman, link loss or shutdown.
    pub zeros: u64,
    /// References the speed limit or geofence changed.
    pub clamped: u64,
    /// Commands refused (no fresh state, not finite).
    pub refused: u64,
    /// Commands not published at once (faster than `command.max_publish_hz`): the next
    /// republish carried the latest.
    pub throttled: u64,
    /// DDS writes that failed.
    pub publish_failed: u64,
}

/// One robot's status.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotStatus {
    /// The robot.
    pub id: RobotId,
    /// State stream counters.
    pub state: StateCounters,
    /// States per second over the last status window.
    pub state_rate_hz: f64,
    /// Age of the last valid state (None: never seen).
    pub state_age: Option<Duration>,
    /// Reference counters.
    pub refs: RefCounters,
    /// A command is being followed.
    pub active: bool,
    /// Why the last reference was sent.
    pub last_why: Option<Why>,
}

/// Counters of the Zenoh command path.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct CommandPathCounters {
    /// Commands decoded and handed to a robot's gate.
    pub received: u64,
    /// Payloads that were not a valid ReferenceState (bad CDR): counted and dropped.
    pub malformed: u64,
    /// Commands for robots outside the pattern / allow-list: dropped.
    pub not_allowed: u64,
    /// Times the Zenoh link (console token or every transport) was lost.
    pub link_losses: u64,
}

/// A snapshot of the whole bridge.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StatusReport {
    /// Robots, sorted by id.
    pub robots: Vec<RobotStatus>,
    /// Zenoh command path.
    pub commands: CommandPathCounters,
}

impl StatusReport {
    /// One robot's status.
    pub fn robot(&self, id: &RobotId) -> Option<&RobotStatus> {
        self.robots.iter().find(|r| &r.id == id)
    }

    /// Human-readable status, one line per robot.
    pub fn render(&self) -> String {
        let c = self.commands;
        let mut s = format!(
            "murmur-bridge: {} robots | zenoh commands {} malformed {} not-allowed {} \
             link-losses {}\n",
            self.robots.len(),
            c.received,
            c.malformed,
            c.not_allowed,
            c.link_losses
        );
        for r in &self.robots {
            let age =
                r.state_age.map_or("never".to_string(), |a| format!("{:.2}s", a.as_secs_f64()));
            let why = r.last_why.map_or("-".to_string(), |w| format!("{w:?}"));
            let _ = writeln!(
                s,
                "  {:<16} state {:>6.1} Hz age {:>7} relayed {} malformed {} invalid {} \
                 send-failed {} | refs {} zeros {} clamped {} refused {} throttled {} {} last {}",
                r.id.as_str(),
                r.state_rate_hz,
                age,
                r.state.relayed,
                r.state.malformed,
                r.state.invalid,
                r.state.send_failed,
                r.refs.published,
                r.refs.zeros,
                r.refs.clamped,
                r.refs.refused,
                r.refs.throttled,
                if r.active { "ACTIVE" } else { "idle" },
                why
            );
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn render_names_every_robot_and_counter() {
        let id = RobotId::new("robomaster_3").unwrap();
        let report = StatusReport {
            robots: vec![RobotStatus {
                id: id.clone(),
                state: StateCounters { malformed: 2, ..Default::default() },
                state_rate_hz: 50.0,
                state_age: Some(Duration::from_millis(20)),
                refs: RefCounters { zeros: 1, ..Default::default() },
                active: false,
                last_why: Some(Why::CommandTimeout),
            }],
            commands: CommandPathCounters { malformed: 4, ..Default::default() },
        };
        let text = report.render();
        assert!(text.contains("robomaster_3") && text.contains("50.0 Hz"), "{text}");
        assert!(text.contains("malformed 2") && text.contains("malformed 4"), "{text}");
        assert!(text.contains("CommandTimeout"), "{text}");
        assert!(report.robot(&id).is_some());
    }
}
