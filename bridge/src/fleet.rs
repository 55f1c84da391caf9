//! The console side: a [`Fleet`] over a real Zenoh session that sees every robot's state and
//! sends velocity commands, using only the zenoh-bridge-ros2dds conventions (key
//! `<ns>/current_state` and `<ns>/reference_state`, CDR payload with the 4-byte header, no
//! attachment). It therefore works against murmur-bridge or the standard zenoh-bridge-ros2dds.
//!
//! [`RobotLink`] is what the console's data collection and control loop use: a robot is a
//! source of state and a sink of velocity.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};
use tokio::sync::watch;
use zenoh::Wait;

use crate::config::{ZenohConfig, ZenohMode};
use crate::core::ControlMode;
use crate::msg::{from_payload, to_payload, CurrentState, Header, ReferenceState, Time};
use crate::names::{NameError, RobotFilter, RobotId, CURRENT_STATE, REFERENCE_STATE};
use crate::zsession::{self, declare_err, ZenohError};

/// Liveliness key expression of console sessions; murmur-bridge treats a token that
/// disappears as a lost link and stops the robots commanded over Zenoh.
pub const CONSOLE_LIVELINESS_KEYEXPR: &str = "murmur/console/*";

/// One robot's latest state as the console sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotSample {
    /// Position `[north, east]`, metres.
    pub p: [f64; 2],
    /// Velocity `[north, east]`, m/s.
    pub v: [f64; 2],
    /// NED heading, radians.
    pub yaw: f64,
    /// The robot's own stamp.
    pub stamp: Time,
    /// When this process received it.
    pub received: Instant,
}

impl RobotSample {
    /// How old the sample is now.
    pub fn age(&self) -> Duration {
        self.received.elapsed()
    }
}

/// Every robot's latest state.
pub type FleetSnapshot = BTreeMap<RobotId, RobotSample>;

/// Why a command could not be sent.
#[derive(Debug, thiserror::Error)]
pub enum LinkError {
    /// The robot is outside the fleet's pattern / allow-list.
    #[error("robot {0} is not part of this fleet (namespace pattern / allow-list)")]
    NotAllowed(RobotId),
    /// NaN or infinite velocity.
    #[error("velocity {0:?} is not finite")]
    NotFinite([f64; 2]),
    /// Encoding or Zenoh failed.
    #[error("cannot send to {id}: {why}")]
    Send { id: RobotId, why: String },
}

/// A robot as a source of state and a sink of world-frame velocity.
pub trait RobotLink: Send + Sync {
    /// Which robot.
    fn id(&self) -> &RobotId;
    /// The latest state, if any has arrived (check [`RobotSample::age`]).
    fn state(&self) -> Option<RobotSample>;
    /// Command a `[north, east]` velocity, m/s. The bridge holds it until the next command or
    /// its deadman; send at least once per `command_timeout`.
    fn send_velocity(&self, v: [f64; 2]) -> Result<(), LinkError>;
}

/// Fleet settings (a `[fleet]` table in the console's config).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FleetConfig {
    /// The console's Zenoh session (default: peer, connect tcp/127.0.0.1:7447, no listen).
    pub zenoh: ZenohConfig,
    /// Namespaces that are robots (anchored regular expression).
    pub namespace_pattern: String,
    /// If not empty, only these robots.
    pub allow: Vec<String>,
    /// How the references are filled, for bridges that pass them straight to Freyja (the
    /// standard zenoh-bridge-ros2dds); murmur-bridge only reads vn/ve and applies its own mode.
    pub mode: ControlMode,
    /// pos-vel only: the reference position is the last position plus v times this, seconds.
    pub command_horizon: f64,
    /// Declare a liveliness token under `murmur/console/` so the bridge sees link loss.
    pub announce: bool,
}

impl Default for FleetConfig {
    fn default() -> Self {
        Self {
            zenoh: ZenohConfig {
                mode: Some(ZenohMode::Peer),
                listen: Some(Vec::new()),
                connect: Some(vec![zsession::DEFAULT_LISTEN.into()]),
                ..ZenohConfig::default()
            },
            namespace_pattern: r"robomaster_\d+".into(),
            allow: Vec::new(),
            mode: ControlMode::VelOnly,
            command_horizon: 1.0,
            announce: true,
        }
    }
}

/// Why the fleet could not open.
#[derive(Debug, thiserror::Error)]
pub enum FleetError {
    /// Zenoh side.
    #[error(transparent)]
    Zenoh(#[from] ZenohError),
    /// Pattern or allow-list.
    #[error("fleet config: {0}")]
    Name(#[from] NameError),
}

struct Shared {
    states: Mutex<FleetSnapshot>,
    malformed: AtomicU64,
    tx: watch::Sender<FleetSnapshot>,
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

/// The console's handle on every robot reachable over Zenoh.
pub struct Fleet {
    session: zenoh::Session,
    shared: Arc<Shared>,
    filter: RobotFilter,
    cfg: FleetConfig,
    _token: Option<zenoh::liveliness::LivelinessToken>,
}

impl Fleet {
    /// Open the session, subscribe to every robot's state, announce the console.
    /// Needs a multi-threaded tokio runtime (zenoh's).
    pub async fn open(cfg: FleetConfig) -> Result<Arc<Self>, FleetError> {
        let allow = cfg.allow.iter().map(|s| RobotId::new(s)).collect::<Result<_, _>>()?;
        let filter = RobotFilter::new(&cfg.namespace_pattern, allow)?;
        let session = zsession::open(&cfg.zenoh).await?;
        let (tx, _) = watch::channel(FleetSnapshot::new());
        let shared =
            Arc::new(Shared { states: Mutex::new(FleetSnapshot::new()), malformed: 0.into(), tx });
        let (sub_shared, sub_filter) = (shared.clone(), filter.clone());
        // `robomaster_*/current_state` is not a valid key expression: take every
        // `*/current_state` and filter by the namespace pattern.
        let key = format!("*/{CURRENT_STATE}");
        session
            .declare_subscriber(&key)
            .callback(move |sample| {
                let Some((id, _)) = RobotId::from_key(sample.key_expr().as_str()) else { return };
                if !sub_filter.admits(&id) {
                    return;
                }
                on_state(&sub_shared, id, &sample.payload().to_bytes());
            })
            .background()
            .await
            .map_err(declare_err(format!("subscriber {key}")))?;
        let token = if cfg.announce {
            let key = format!("murmur/console/{}", session.zid());
            Some(
                session
                    .liveliness()
                    .declare_token(&key)
                    .await
                    .map_err(declare_err(format!("liveliness token {key}")))?,
            )
        } else {
            None
        };
        Ok(Arc::new(Self { session, shared, filter, cfg, _token: token }))
    }

    /// Robots that have reported state, sorted.
    pub fn robots(&self) -> Vec<RobotId> {
        lock(&self.shared.states).keys().cloned().collect()
    }

    /// Every robot's latest state.
    pub fn snapshot(&self) -> FleetSnapshot {
        lock(&self.shared.states).clone()
    }

    /// A watch that changes on every state sample.
    pub fn watch(&self) -> watch::Receiver<FleetSnapshot> {
        self.shared.tx.subscribe()
    }

    /// One robot's latest state.
    pub fn state(&self, id: &RobotId) -> Option<RobotSample> {
        lock(&self.shared.states).get(id).copied()
    }

    /// State payloads that were not valid CurrentState CDR (counted, dropped).
    pub fn malformed(&self) -> u64 {
        self.shared.malformed.load(Ordering::Relaxed)
    }

    /// Command one robot. Non-blocking (a Zenoh put with the default drop-on-congestion).
    pub fn send_velocity(&self, id: &RobotId, v: [f64; 2]) -> Result<(), LinkError> {
        if !self.filter.admits(id) {
            return Err(LinkError::NotAllowed(id.clone()));
        }
        if !v.iter().all(|c| c.is_finite()) {
            return Err(LinkError::NotFinite(v));
        }
        let msg = command_reference(&self.cfg, v, self.state(id).as_ref());
        let send_err = |why: String| LinkError::Send { id: id.clone(), why };
        let payload = to_payload(&msg).map_err(|e| send_err(e.to_string()))?;
        self.session
            .put(id.key(REFERENCE_STATE), payload)
            .wait()
            .map_err(|e| send_err(e.to_string()))
    }

    /// Zero velocity to every robot seen.
    pub fn stop_all(&self) -> Result<(), LinkError> {
        self.robots().iter().try_for_each(|id| self.send_velocity(id, [0.0; 2]))
    }

    /// A [`RobotLink`] for one robot.
    pub fn robot(self: &Arc<Self>, id: RobotId) -> FleetRobot {
        FleetRobot { fleet: self.clone(), id }
    }

    /// Stop every robot and close the session.
    pub async fn close(&self) {
        let _ = self.stop_all();
        let _ = self.session.close().await;
    }
}

fn on_state(shared: &Shared, id: RobotId, bytes: &[u8]) {
    match from_payload::<CurrentState>(bytes) {
        Ok(s) if s.is_finite() => {
            let sample = RobotSample {
                p: s.position(),
                v: s.velocity(),
                yaw: s.yaw(),
                stamp: s.header.stamp,
                received: Instant::now(),
            };
            let snapshot = {
                let mut states = lock(&shared.states);
                states.insert(id, sample);
                states.clone()
            };
            shared.tx.send_replace(snapshot);
        }
        _ => {
            shared.malformed.fetch_add(1, Ordering::Relaxed);
        }
    }
}

/// The reference a console sends for velocity `v`: vn/ve always; yaw held at the last heading;
/// in pos-vel the position is advanced from the last known position.
pub fn command_reference(
    cfg: &FleetConfig,
    v: [f64; 2],
    last: Option<&RobotSample>,
) -> ReferenceState {
    let yaw = last.map_or(0.0, |s| s.yaw);
    let (pn, pe) = match (cfg.mode, last) {
        (ControlMode::PosVel, Some(s)) => {
            (s.p[0] + v[0] * cfg.command_horizon, s.p[1] + v[1] * cfg.command_horizon)
        }
        _ => (0.0, 0.0),
    };
    ReferenceState {
        header: Header { stamp: Time::now(), frame_id: "map".into() },
        pn,
        pe,
        vn: v[0],
        ve: v[1],
        yaw,
        ..ReferenceState::default()
    }
}

/// One robot of a [`Fleet`].
#[derive(Clone)]
pub struct FleetRobot {
    fleet: Arc<Fleet>,
    id: RobotId,
}

impl RobotLink for FleetRobot {
    fn id(&self) -> &RobotId {
        &self.id
    }

    fn state(&self) -> Option<RobotSample> {
        self.fleet.state(&self.id)
    }

    fn send_velocity(&self, v: [f64; 2]) -> Result<(), LinkError> {
        self.fleet.send_velocity(&self.id, v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn references_follow_the_mode() {
        let last = RobotSample {
            p: [1.0, 2.0],
            v: [0.0; 2],
            yaw: 0.3,
            stamp: Time::default(),
            received: Instant::now(),
        };
        let cfg = FleetConfig::default();
        let r = command_reference(&cfg, [0.2, -0.1], Some(&last));
        assert_eq!((r.pn, r.pe, r.vn, r.ve, r.yaw), (0.0, 0.0, 0.2, -0.1, 0.3));
        let cfg = FleetConfig { mode: ControlMode::PosVel, ..FleetConfig::default() };
        let r = command_reference(&cfg, [0.2, -0.1], Some(&last));
        assert!((r.pn - 1.2).abs() < 1e-12 && (r.pe - 1.9).abs() < 1e-12);
        assert_eq!((r.an, r.ae, r.ad), (0.0, 0.0, 0.0));
    }

    #[test]
    fn states_are_decoded_and_bad_payloads_counted() {
        let (tx, rx) = watch::channel(FleetSnapshot::new());
        let shared = Shared { states: Mutex::new(FleetSnapshot::new()), malformed: 0.into(), tx };
        let id = RobotId::new("robomaster_1").unwrap();
        let mut s = CurrentState::default();
        s.state_vector[0] = 0.5;
        on_state(&shared, id.clone(), &to_payload(&s).unwrap());
        on_state(&shared, id.clone(), &[0, 1, 0, 0, 9]);
        assert_eq!(shared.malformed.load(Ordering::Relaxed), 1);
        assert_eq!(rx.borrow().get(&id).unwrap().p, [0.5, 0.0]);
    }
}
