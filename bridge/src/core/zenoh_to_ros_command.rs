//! Route Zenoh/console -> ROS 2, direction: commands to a robot. The pure per-robot command
//! gate: a velocity command becomes a Freyja reference only while the command is fresh, the
//! robot's state is fresh and the link is up; on the first failure it gives ONE zero reference,
//! then silence until a new command arrives.

use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

use super::limits::Limits;

/// How velocity commands are expressed to Freyja.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum ControlMode {
    /// Freyja's `vel-only` controller (what the lab runs): vn, ve, yaw; everything else 0.
    #[default]
    #[serde(rename = "vel-only")]
    VelOnly,
    /// Freyja's default `pos-vel` controller: the reference position is the current position
    /// advanced by the commanded velocity over one reference period.
    #[serde(rename = "pos-vel")]
    PosVel,
}

/// Gate settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GateConfig {
    /// vel-only or pos-vel.
    pub mode: ControlMode,
    /// No new command for this long: stop.
    pub command_timeout: Duration,
    /// Robot state older than this: stop.
    pub state_timeout: Duration,
    /// Republish period of the current command (1 / rate).
    pub period: Duration,
    /// A new command is published at once at most this often; more frequent ones only
    /// replace the command the next republish carries (a flood reaches DDS at this rate).
    pub min_publish_gap: Duration,
    /// Speed and fence.
    pub limits: Limits,
}

/// The latest robot state the gate knows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StateView {
    /// Position `[north, east]`.
    pub p: [f64; 2],
    /// NED heading.
    pub yaw: f64,
    /// When it was received.
    pub at: Instant,
}

/// Why a reference was produced.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Why {
    /// Following a fresh command.
    Command,
    /// The deadman: no command within `command_timeout`.
    CommandTimeout,
    /// The robot's state is older than `state_timeout` (or none has arrived).
    StaleState,
    /// The link the command came over was lost.
    LinkLost,
    /// The bridge is shutting down.
    Shutdown,
}

/// A reference to publish, in horizontal NED terms (the ROS adapter fills the message).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reference {
    /// Reference position `[north, east]` (`pos-vel` only; zero in `vel-only`).
    pub p: [f64; 2],
    /// Reference velocity `[north, east]`.
    pub v: [f64; 2],
    /// NED heading to hold.
    pub yaw: f64,
    /// Why it was produced.
    pub why: Why,
    /// The speed limit or fence changed the commanded velocity.
    pub clamped: bool,
}

/// Why a command was not accepted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum Refusal {
    /// NaN or infinite velocity.
    #[error("velocity is not finite")]
    NotFinite,
    /// No fresh state: the bridge does not know where the robot is, so it will not move it.
    #[error("no fresh state from the robot: refusing to move it")]
    NoFreshState,
}

#[derive(Debug, Clone, Copy)]
struct Active {
    v: [f64; 2],
    at: Instant,
    yaw_hold: f64,
}

/// One robot's command gate.
#[derive(Debug, Clone)]
pub struct CommandGate {
    cfg: GateConfig,
    active: Option<Active>,
    /// When a command was last published at once.
    last_immediate: Option<Instant>,
    /// Last position and heading seen, kept even when stale, for zero references.
    last_pose: Option<([f64; 2], f64)>,
}

impl CommandGate {
    /// An idle gate (publishes nothing until a command arrives).
    pub fn new(cfg: GateConfig) -> Self {
        Self { cfg, active: None, last_immediate: None, last_pose: None }
    }

    /// True while a command is being followed.
    pub fn is_active(&self) -> bool {
        self.active.is_some()
    }

    /// The settings.
    pub fn config(&self) -> &GateConfig {
        &self.cfg
    }

    /// A new velocity command at `now`. Accepted only with fresh state; the first accepted
    /// command after silence latches the robot's current heading.
    pub fn command(
        &mut self,
        now: Instant,
        v: [f64; 2],
        state: Option<&StateView>,
    ) -> Result<(), Refusal> {
        if !v.iter().all(|c| c.is_finite()) {
            return Err(Refusal::NotFinite);
        }
        let s = state.filter(|s| self.fresh(now, s)).ok_or(Refusal::NoFreshState)?;
        self.last_pose = Some((s.p, s.yaw));
        let yaw_hold = self.active.map_or(s.yaw, |a| a.yaw_hold);
        self.active = Some(Active { v, at: now, yaw_hold });
        Ok(())
    }

    /// Whether an accepted command may be published at once (`false`: the next republish
    /// carries it), at most once per `min_publish_gap`.
    pub fn publish_now(&mut self, now: Instant) -> bool {
        let due = self
            .last_immediate
            .is_none_or(|t| now.saturating_duration_since(t) >= self.cfg.min_publish_gap);
        if due {
            self.last_immediate = Some(now);
        }
        due
    }

    /// The periodic step: the reference to publish now, if any.
    pub fn tick(&mut self, now: Instant, state: Option<&StateView>) -> Option<Reference> {
        if let Some(s) = state {
            self.last_pose = Some((s.p, s.yaw));
        }
        let active = self.active?;
        if now.saturating_duration_since(active.at) > self.cfg.command_timeout {
            return self.stop(Why::CommandTimeout);
        }
        let Some(s) = state.filter(|s| self.fresh(now, s)) else {
            return self.stop(Why::StaleState);
        };
        let limited = self.cfg.limits.apply(active.v, s.p);
        let p = match self.cfg.mode {
            ControlMode::VelOnly => [0.0; 2],
            ControlMode::PosVel => {
                let dt = self.cfg.period.as_secs_f64();
                let ahead = [s.p[0] + limited.v[0] * dt, s.p[1] + limited.v[1] * dt];
                self.cfg.limits.clamp_position(ahead)
            }
        };
        Some(Reference {
            p,
            v: limited.v,
            yaw: active.yaw_hold,
            why: Why::Command,
            clamped: limited.speed_clamped || limited.fence_clamped,
        })
    }

    /// The link that carried the commands is gone: one zero if moving, else nothing.
    pub fn link_lost(&mut self) -> Option<Reference> {
        self.active?;
        self.stop(Why::LinkLost)
    }

    /// Shutdown: a zero for every robot whose pose is known, moving or not.
    pub fn shutdown(&mut self) -> Option<Reference> {
        self.active = None;
        self.zero(Why::Shutdown)
    }

    fn fresh(&self, now: Instant, s: &StateView) -> bool {
        now.saturating_duration_since(s.at) <= self.cfg.state_timeout
    }

    fn stop(&mut self, why: Why) -> Option<Reference> {
        let yaw = self.active.map(|a| a.yaw_hold);
        self.active = None;
        let mut r = self.zero(why)?;
        if let Some(y) = yaw {
            r.yaw = y;
        }
        Some(r)
    }

    /// A zero-velocity reference. In pos-vel it holds the last known position: a zero position
    /// would pull the robot to the origin. Without any known pose there is nothing safe to say.
    fn zero(&self, why: Why) -> Option<Reference> {
        let (pose, yaw) = match (self.cfg.mode, self.last_pose) {
            (ControlMode::VelOnly, pose) => ([0.0; 2], pose.map_or(0.0, |p| p.1)),
            (ControlMode::PosVel, Some((p, yaw))) => (self.cfg.limits.clamp_position(p), yaw),
            (ControlMode::PosVel, None) => return None,
        };
        Some(Reference { p: pose, v: [0.0; 2], yaw, why, clamped: false })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use murmur_robot_model::Arena;

    fn cfg(mode: ControlMode) -> GateConfig {
        GateConfig {
            mode,
            command_timeout: Duration::from_millis(1500),
            state_timeout: Duration::from_millis(500),
            period: Duration::from_millis(100),
            min_publish_gap: Duration::from_millis(20),
            limits: Limits {
                max_speed: 0.5,
                arena: Arena { size: 3.8 },
                radius: 0.25,
                lookahead: 0.5,
            },
        }
    }

    fn state(at: Instant, p: [f64; 2]) -> StateView {
        StateView { p, yaw: 0.7, at }
    }

    fn ms(t0: Instant, m: u64) -> Instant {
        t0 + Duration::from_millis(m)
    }

    #[test]
    fn a_command_flood_reaches_dds_at_the_publish_rate() {
        let mut g = CommandGate::new(cfg(ControlMode::VelOnly));
        let t0 = Instant::now();
        // 1000 commands in 100 ms (10 kHz): at most one every 20 ms goes out at once.
        let now: Vec<usize> = (0..1000)
            .filter(|k| g.publish_now(t0 + Duration::from_micros(100 * *k as u64)))
            .collect();
        assert_eq!(now, vec![0, 200, 400, 600, 800]);
    }

    #[test]
    fn idle_gate_is_silent() {
        let t0 = Instant::now();
        let mut g = CommandGate::new(cfg(ControlMode::VelOnly));
        assert_eq!(g.tick(t0, Some(&state(t0, [0.0; 2]))), None);
        assert_eq!(g.link_lost(), None);
    }

    #[test]
    fn command_timeout_gives_one_zero_then_silence() {
        let t0 = Instant::now();
        let mut g = CommandGate::new(cfg(ControlMode::VelOnly));
        g.command(t0, [0.3, 0.0], Some(&state(t0, [0.0; 2]))).unwrap();
        let r = g.tick(ms(t0, 100), Some(&state(ms(t0, 90), [0.0; 2]))).unwrap();
        assert_eq!((r.v, r.why, r.yaw), ([0.3, 0.0], Why::Command, 0.7));
        let s = state(ms(t0, 1590), [0.1, 0.0]);
        let r = g.tick(ms(t0, 1600), Some(&s)).unwrap();
        assert_eq!((r.v, r.why), ([0.0, 0.0], Why::CommandTimeout));
        assert_eq!(g.tick(ms(t0, 1700), Some(&s)), None);
        // A new command wakes it up again.
        g.command(ms(t0, 1700), [0.0, 0.2], Some(&s)).unwrap();
        assert_eq!(g.tick(ms(t0, 1750), Some(&s)).unwrap().v, [0.0, 0.2]);
    }

    #[test]
    fn stale_state_gives_one_zero_and_refuses_commands() {
        let t0 = Instant::now();
        let mut g = CommandGate::new(cfg(ControlMode::VelOnly));
        let s = state(t0, [0.0; 2]);
        g.command(t0, [0.3, 0.0], Some(&s)).unwrap();
        let r = g.tick(ms(t0, 600), Some(&s)).unwrap();
        assert_eq!((r.v, r.why), ([0.0, 0.0], Why::StaleState));
        assert_eq!(g.tick(ms(t0, 700), Some(&s)), None);
        assert_eq!(g.command(ms(t0, 700), [0.1, 0.0], Some(&s)), Err(Refusal::NoFreshState));
        assert_eq!(g.command(ms(t0, 700), [0.1, 0.0], None), Err(Refusal::NoFreshState));
        assert_eq!(g.tick(ms(t0, 800), None), None);
    }

    #[test]
    fn never_started_without_state_and_nan_refused() {
        let t0 = Instant::now();
        let mut g = CommandGate::new(cfg(ControlMode::VelOnly));
        assert_eq!(g.command(t0, [0.1, 0.0], None), Err(Refusal::NoFreshState));
        let s = state(t0, [0.0; 2]);
        assert_eq!(g.command(t0, [f64::NAN, 0.0], Some(&s)), Err(Refusal::NotFinite));
        assert!(!g.is_active());
    }

    #[test]
    fn link_loss_gives_one_zero() {
        let t0 = Instant::now();
        let mut g = CommandGate::new(cfg(ControlMode::VelOnly));
        let s = state(t0, [0.0; 2]);
        g.command(t0, [0.3, 0.0], Some(&s)).unwrap();
        assert_eq!(g.link_lost().unwrap().why, Why::LinkLost);
        assert_eq!(g.link_lost(), None);
        assert_eq!(g.tick(ms(t0, 100), Some(&s)), None);
    }

    #[test]
    fn pos_vel_advances_from_current_position_and_zero_holds_it() {
        let t0 = Instant::now();
        let mut g = CommandGate::new(cfg(ControlMode::PosVel));
        let s = state(t0, [1.0, -0.5]);
        g.command(t0, [0.3, 0.2], Some(&s)).unwrap();
        let r = g.tick(ms(t0, 50), Some(&s)).unwrap();
        assert!((r.p[0] - 1.03).abs() < 1e-12 && (r.p[1] + 0.48).abs() < 1e-12, "{:?}", r.p);
        let r = g.shutdown().unwrap();
        assert_eq!((r.p, r.v, r.why), ([1.0, -0.5], [0.0, 0.0], Why::Shutdown));
        // pos-vel with no known pose cannot say "stop here": it says nothing.
        let mut fresh = CommandGate::new(cfg(ControlMode::PosVel));
        assert_eq!(fresh.shutdown(), None);
    }

    #[test]
    fn limits_apply_before_publishing() {
        let t0 = Instant::now();
        let mut g = CommandGate::new(cfg(ControlMode::VelOnly));
        let s = state(t0, [1.6, 0.0]);
        g.command(t0, [2.0, 0.0], Some(&s)).unwrap();
        let r = g.tick(ms(t0, 10), Some(&s)).unwrap();
        assert!(r.clamped);
        // Speed 0.5, then the fence: (1.65 - 1.6) / 0.5 = 0.1 m/s.
        assert!((r.v[0] - 0.1).abs() < 1e-9, "{:?}", r.v);
    }
}
