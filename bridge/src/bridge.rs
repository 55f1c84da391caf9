//! The running bridge: ROS 2 <-> Zenoh relay with a command gate per robot.
//!
//! One control task owns the DDS node, every robot's reference writer and command gate; it
//! ticks at the republish rate, scans the DDS graph for new robots, and applies commands that
//! arrive from Zenoh or from the in-process [`BridgeHandle`]. Each robot's state reader runs in
//! its own task and puts every valid state on Zenoh as soon as it arrives.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, Instant};

use futures::StreamExt;
use ros2_client::{Context, Node, Publisher};
use tokio::sync::{mpsc, oneshot};
use tokio::task::JoinHandle;
use zenoh::qos::CongestionControl;
use zenoh::sample::SampleKind;

use crate::config::{BridgeConfig, ConfigError};
use crate::core::{CommandGate, Reference, Relay, StateRelay, Why};
use crate::msg::{from_payload, CurrentState, Header, ReferenceState, Time};
use crate::names::{RobotFilter, RobotId, CURRENT_STATE, REFERENCE_STATE};
use crate::ros::{self, RosError};
use crate::status::{CommandPathCounters, RefCounters, RobotStatus, StatusReport};
use crate::zsession::{self, declare_err, ZenohError};

/// Why the bridge could not start or a command could not be delivered.
#[derive(Debug, thiserror::Error)]
pub enum BridgeError {
    /// Bad configuration.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// DDS side.
    #[error(transparent)]
    Ros(#[from] RosError),
    /// Zenoh side.
    #[error(transparent)]
    Zenoh(#[from] ZenohError),
    /// The bridge has stopped.
    #[error("the bridge is not running")]
    Stopped,
}

/// Where a command came from (link loss only stops robots commanded over Zenoh).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    /// A Zenoh `<ns>/reference_state` sample.
    Zenoh,
    /// The in-process API.
    InProcess,
}

enum Ctl {
    Command { id: RobotId, v: [f64; 2], source: Source },
    LinkLost(String),
    Shutdown(oneshot::Sender<()>),
}

#[derive(Default)]
struct PathCounters {
    received: AtomicU64,
    malformed: AtomicU64,
    not_allowed: AtomicU64,
    link_losses: AtomicU64,
}

impl PathCounters {
    fn snapshot(&self) -> CommandPathCounters {
        CommandPathCounters {
            received: self.received.load(Ordering::Relaxed),
            malformed: self.malformed.load(Ordering::Relaxed),
            not_allowed: self.not_allowed.load(Ordering::Relaxed),
            link_losses: self.link_losses.load(Ordering::Relaxed),
        }
    }
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    // A panicked holder leaves plain counters behind: still safe to read and update.
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

/// A cheap, cloneable handle to a running bridge: status, and in-process commands.
#[derive(Clone)]
pub struct BridgeHandle {
    tx: mpsc::UnboundedSender<Ctl>,
    status: Arc<Mutex<StatusReport>>,
    counters: Arc<PathCounters>,
}

impl BridgeHandle {
    /// Command a world-frame `[north, east]` velocity, as a console in the same process would.
    pub fn send_velocity(&self, id: &RobotId, v: [f64; 2]) -> Result<(), BridgeError> {
        self.tx
            .send(Ctl::Command { id: id.clone(), v, source: Source::InProcess })
            .map_err(|_| BridgeError::Stopped)
    }

    /// The latest status.
    pub fn status(&self) -> StatusReport {
        let mut s = lock(&self.status).clone();
        s.commands = self.counters.snapshot();
        s
    }
}

/// A running bridge. Call [`Bridge::shutdown`] to stop it with a zero to every robot.
pub struct Bridge {
    handle: BridgeHandle,
    control: JoinHandle<()>,
    session: zenoh::Session,
}

impl Bridge {
    /// Validate the configuration, open DDS and Zenoh, and start relaying. Needs a
    /// multi-threaded tokio runtime (zenoh blocks in place for some queries).
    pub async fn start(cfg: BridgeConfig) -> Result<Self, BridgeError> {
        cfg.validate()?;
        let filter = cfg.robot_filter()?;
        let session = zsession::open(&cfg.zenoh).await?;
        let ctx = ros::open_context(cfg.ros.domain_id)?;
        let node = ros::new_node(&ctx, "/", "murmur_bridge")?;
        let (tx, rx) = mpsc::unbounded_channel();
        let counters = Arc::new(PathCounters::default());
        let status = Arc::new(Mutex::new(StatusReport::default()));
        declare_command_path(&session, &filter, &tx, &counters).await?;
        declare_link_watch(&session, &cfg.zenoh.console_liveliness, &tx).await?;
        let grace = Duration::from_secs_f64(cfg.command.shutdown_grace);
        let mut control = Control {
            robots: BTreeMap::new(),
            cfg,
            filter,
            ctx,
            node,
            session: session.clone(),
            status: status.clone(),
            counters: counters.clone(),
            had_link: false,
            grace,
        };
        for id in control.cfg.listed_robots()? {
            control.add_robot(&id).await?;
        }
        let control = tokio::spawn(control.run(rx));
        Ok(Self { handle: BridgeHandle { tx, status, counters }, control, session })
    }

    /// A handle for status and in-process commands.
    pub fn handle(&self) -> BridgeHandle {
        self.handle.clone()
    }

    /// Send one zero reference to every robot, wait the grace period so reliable delivery can
    /// finish, then close DDS and Zenoh.
    pub async fn shutdown(self) {
        let (ack, done) = oneshot::channel();
        if self.handle.tx.send(Ctl::Shutdown(ack)).is_ok() {
            let _ = done.await;
        }
        let _ = self.control.await;
        let _ = self.session.close().await;
    }
}

async fn declare_command_path(
    session: &zenoh::Session,
    filter: &RobotFilter,
    tx: &mpsc::UnboundedSender<Ctl>,
    counters: &Arc<PathCounters>,
) -> Result<(), ZenohError> {
    let (filter, tx, counters) = (filter.clone(), tx.clone(), counters.clone());
    let key = format!("*/{REFERENCE_STATE}");
    session
        .declare_subscriber(&key)
        .callback(move |sample| {
            let Some((id, _)) = RobotId::from_key(sample.key_expr().as_str()) else {
                counters.not_allowed.fetch_add(1, Ordering::Relaxed);
                return;
            };
            if !filter.admits(&id) {
                counters.not_allowed.fetch_add(1, Ordering::Relaxed);
                return;
            }
            match from_payload::<ReferenceState>(&sample.payload().to_bytes()) {
                Ok(r) => {
                    counters.received.fetch_add(1, Ordering::Relaxed);
                    let _ = tx.send(Ctl::Command { id, v: r.velocity(), source: Source::Zenoh });
                }
                Err(_) => {
                    counters.malformed.fetch_add(1, Ordering::Relaxed);
                }
            }
        })
        .background()
        .await
        .map_err(declare_err(format!("subscriber {key}")))
}

async fn declare_link_watch(
    session: &zenoh::Session,
    keyexpr: &str,
    tx: &mpsc::UnboundedSender<Ctl>,
) -> Result<(), ZenohError> {
    if keyexpr.is_empty() {
        return Ok(());
    }
    let tx = tx.clone();
    session
        .liveliness()
        .declare_subscriber(keyexpr)
        .callback(move |sample| {
            if sample.kind() == SampleKind::Delete {
                let why = format!("console token {} gone", sample.key_expr());
                let _ = tx.send(Ctl::LinkLost(why));
            }
        })
        .background()
        .await
        .map_err(declare_err(format!("liveliness subscriber {keyexpr}")))
}

struct RobotEntry {
    gate: CommandGate,
    writer: Publisher<ReferenceState>,
    relay: Arc<Mutex<StateRelay>>,
    reader: JoinHandle<()>,
    source: Option<Source>,
    refs: RefCounters,
    last_why: Option<Why>,
    rate_window: (Instant, u64, f64),
}

struct Control {
    robots: BTreeMap<RobotId, RobotEntry>,
    cfg: BridgeConfig,
    filter: RobotFilter,
    ctx: Context,
    node: Node,
    session: zenoh::Session,
    status: Arc<Mutex<StatusReport>>,
    counters: Arc<PathCounters>,
    had_link: bool,
    grace: Duration,
}

impl Control {
    async fn run(mut self, mut rx: mpsc::UnboundedReceiver<Ctl>) {
        let mut tick = tokio::time::interval(self.cfg.command_period());
        tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
        let scan_every = Duration::from_secs_f64(self.cfg.ros.discovery_interval);
        let mut last_scan: Option<Instant> = None;
        loop {
            tokio::select! {
                _ = tick.tick() => {
                    if self.cfg.ros.discover && last_scan.is_none_or(|t| t.elapsed() >= scan_every) {
                        last_scan = Some(Instant::now());
                        self.discover().await;
                    }
                    self.check_transports().await;
                    self.tick_all();
                    self.publish_status();
                }
                msg = rx.recv() => match msg {
                    Some(Ctl::Command { id, v, source }) => {
                        self.command(id, v, source).await;
                        self.publish_status();
                    }
                    Some(Ctl::LinkLost(why)) => {
                        self.link_lost(&why);
                        self.publish_status();
                    }
                    Some(Ctl::Shutdown(ack)) => {
                        self.shutdown_all();
                        // Keep the writers alive while the reliable zeros are delivered:
                        // dropping a DDS writer discards what it has not sent yet.
                        tokio::time::sleep(self.grace).await;
                        let _ = ack.send(());
                        break;
                    }
                    None => {
                        self.shutdown_all();
                        break;
                    }
                },
            }
        }
        self.publish_status();
        for r in self.robots.values() {
            r.reader.abort();
        }
    }

    async fn discover(&mut self) {
        for id in ros::discovered_robots(&self.ctx) {
            if !self.robots.contains_key(&id) && self.filter.admits(&id) {
                if let Err(e) = self.add_robot(&id).await {
                    eprintln!("murmur-bridge: cannot bridge {id}: {e}");
                }
            }
        }
    }

    async fn add_robot(&mut self, id: &RobotId) -> Result<(), BridgeError> {
        if !self.filter.allow_listed(id) {
            return Ok(());
        }
        let qos = ros::freyja_qos(1);
        let writer = ros::publisher::<ReferenceState>(&mut self.node, id, REFERENCE_STATE, qos)?;
        let reader_qos = ros::freyja_qos(self.cfg.ros.state_depth);
        let sub = ros::subscription::<CurrentState>(&mut self.node, id, CURRENT_STATE, reader_qos)?;
        let key = id.key(CURRENT_STATE);
        let zpub = self
            .session
            .declare_publisher(key.clone())
            .congestion_control(CongestionControl::Block)
            .await
            .map_err(declare_err(format!("publisher {key}")))?;
        let relay = Arc::new(Mutex::new(StateRelay::new()));
        let task_relay = relay.clone();
        let reader = tokio::spawn(async move {
            let stream = sub.async_stream();
            futures::pin_mut!(stream);
            while let Some(sample) = stream.next().await {
                let now = Instant::now();
                let decision = lock(&task_relay).on_sample(now, sample.as_ref().map(|(m, _)| m));
                if let Relay::Forward { payload } = decision {
                    let ok = zpub.put(payload).await.is_ok();
                    lock(&task_relay).on_sent(ok);
                }
            }
        });
        let entry = RobotEntry {
            gate: CommandGate::new(self.cfg.gate_for(id)),
            writer,
            relay,
            reader,
            source: None,
            refs: RefCounters::default(),
            last_why: None,
            rate_window: (Instant::now(), 0, 0.0),
        };
        self.robots.insert(id.clone(), entry);
        eprintln!("murmur-bridge: bridging {}", id.namespace());
        Ok(())
    }

    async fn command(&mut self, id: RobotId, v: [f64; 2], source: Source) {
        if !self.filter.admits(&id) {
            self.counters.not_allowed.fetch_add(1, Ordering::Relaxed);
            return;
        }
        if !self.robots.contains_key(&id) {
            if let Err(e) = self.add_robot(&id).await {
                eprintln!("murmur-bridge: cannot bridge {id}: {e}");
                return;
            }
        }
        let Some(r) = self.robots.get_mut(&id) else { return };
        let now = Instant::now();
        let state = lock(&r.relay).latest();
        match r.gate.command(now, v, state.as_ref()) {
            Ok(()) => {
                r.source = Some(source);
                // Publish at once rather than at the next tick: the command is the latency path.
                // A flood is published at the gate's rate; the republish carries the latest.
                if !r.gate.publish_now(now) {
                    r.refs.throttled += 1;
                } else if let Some(reference) = r.gate.tick(now, state.as_ref()) {
                    publish(r, &reference);
                }
            }
            Err(_) => r.refs.refused += 1,
        }
    }

    fn tick_all(&mut self) {
        let now = Instant::now();
        for r in self.robots.values_mut() {
            let state = lock(&r.relay).latest();
            if let Some(reference) = r.gate.tick(now, state.as_ref()) {
                publish(r, &reference);
            }
        }
    }

    /// Every Zenoh transport gone (no peer, no router) counts as a lost link.
    async fn check_transports(&mut self) {
        let info = self.session.info();
        let n = info.peers_zid().await.count() + info.routers_zid().await.count();
        if n > 0 {
            self.had_link = true;
        } else if self.had_link {
            self.had_link = false;
            self.link_lost("no Zenoh peer or router connected");
        }
    }

    fn link_lost(&mut self, why: &str) {
        eprintln!("murmur-bridge: link lost ({why}): stopping robots commanded over Zenoh");
        self.counters.link_losses.fetch_add(1, Ordering::Relaxed);
        for r in self.robots.values_mut() {
            if r.source == Some(Source::Zenoh) {
                if let Some(reference) = r.gate.link_lost() {
                    publish(r, &reference);
                }
            }
        }
    }

    fn shutdown_all(&mut self) {
        for r in self.robots.values_mut() {
            if let Some(reference) = r.gate.shutdown() {
                publish(r, &reference);
            }
        }
    }

    fn publish_status(&mut self) {
        let now = Instant::now();
        let robots = self
            .robots
            .iter_mut()
            .map(|(id, r)| {
                let relay = lock(&r.relay);
                let counters = relay.counters();
                let (since, count, rate) = &mut r.rate_window;
                let elapsed = now.duration_since(*since).as_secs_f64();
                if elapsed >= 1.0 {
                    *rate = (counters.received - *count) as f64 / elapsed;
                    *since = now;
                    *count = counters.received;
                }
                RobotStatus {
                    id: id.clone(),
                    state: counters,
                    state_rate_hz: *rate,
                    state_age: relay.latest().map(|s| now.saturating_duration_since(s.at)),
                    refs: r.refs,
                    active: r.gate.is_active(),
                    last_why: r.last_why,
                }
            })
            .collect();
        lock(&self.status).robots = robots;
    }
}

/// The Freyja message for a gate reference.
pub fn reference_message(r: &Reference) -> ReferenceState {
    ReferenceState {
        header: Header { stamp: Time::now(), frame_id: "map".into() },
        pn: r.p[0],
        pe: r.p[1],
        vn: r.v[0],
        ve: r.v[1],
        yaw: r.yaw,
        ..ReferenceState::default()
    }
}

fn publish(r: &mut RobotEntry, reference: &Reference) {
    let ok = r.writer.publish(reference_message(reference)).is_ok();
    r.refs.published += 1;
    r.refs.publish_failed += u64::from(!ok);
    r.refs.zeros += u64::from(reference.why != Why::Command);
    r.refs.clamped += u64::from(reference.clamped);
    r.last_why = Some(reference.why);
}
