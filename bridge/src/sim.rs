//! Simulated Freyja robots over real DDS: one DDS participant with one ROS 2 node per robot
//! (`/robomaster_<i>/freyja_sim`), each publishing CurrentState and following ReferenceState
//! through the shared `murmur-robot-model`. Like Freyja, a robot holds its last reference
//! until a new one arrives: stopping it is the bridge's job.

use std::f64::consts::TAU;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, Instant};

use murmur_robot_model::{ModelError, Robot, RobotConfig, RobotState};
use ros2_client::{Publisher, Subscription};

use crate::core::ControlMode;
use crate::dds_thread::{DdsThread, StartError};
use crate::msg::{sv, CurrentState, Header, ReferenceState, Time};
use crate::names::{NameError, RobotId, CURRENT_STATE, REFERENCE_STATE};
use crate::numbers::{MAX_RATE_HZ, MAX_ROBOTS, MIN_RATE_HZ};
use crate::ros::{self, RosError};

/// Simulator settings.
#[derive(Debug, Clone)]
pub struct SimConfig {
    /// Number of robots.
    pub robots: usize,
    /// Index of the first robot (`robomaster_<first_index>`).
    pub first_index: usize,
    /// DDS domain.
    pub domain_id: u16,
    /// CurrentState rate, Hz (Freyja runs 50-100 Hz).
    pub rate_hz: f64,
    /// Which Freyja controller the robots run.
    pub mode: ControlMode,
    /// pos-vel controller gain on the position error, 1/s.
    pub position_gain: f64,
    /// Noise seed (robot i uses seed + i).
    pub seed: u64,
    /// The robot model.
    pub model: RobotConfig,
    /// Radius of the circle the robots start on, metres.
    pub start_radius: f64,
    /// Keep every published stamp (for the benchmark's loss count).
    pub record_stamps: bool,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            robots: 1,
            first_index: 1,
            domain_id: 0,
            rate_hz: 50.0,
            mode: ControlMode::VelOnly,
            position_gain: 1.0,
            seed: 0,
            model: RobotConfig::default(),
            start_radius: 1.0,
            record_stamps: false,
        }
    }
}

/// Why the simulator could not run.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// Bad settings.
    #[error("sim: {0}")]
    Invalid(String),
    /// The robot model refused its parameters.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// DDS.
    #[error(transparent)]
    Ros(#[from] RosError),
    /// Robot name.
    #[error(transparent)]
    Name(#[from] NameError),
}

/// What the simulator shows about one robot.
#[derive(Debug, Clone, PartialEq)]
pub struct SimRobotView {
    /// The robot.
    pub id: RobotId,
    /// Noiseless state.
    pub truth: RobotState,
    /// CurrentState messages published.
    pub published: u64,
    /// ReferenceState messages received.
    pub references: u64,
    /// ReferenceState payloads that failed to decode.
    pub malformed_references: u64,
    /// The reference being followed.
    pub last_reference: Option<ReferenceState>,
}

struct SimRobot {
    robot: Robot,
    writer: Publisher<CurrentState>,
    reader: Subscription<ReferenceState>,
}

/// A running simulator.
pub struct Sim {
    worker: DdsThread,
    views: Arc<Mutex<Vec<SimRobotView>>>,
    stamps: Arc<Mutex<Vec<Vec<f64>>>>,
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

impl Sim {
    /// Start the robots; returns once every node, reader and writer exists.
    pub fn start(cfg: SimConfig) -> Result<Self, SimError> {
        let rate_ok = (MIN_RATE_HZ..=MAX_RATE_HZ).contains(&cfg.rate_hz);
        if cfg.robots == 0 || cfg.robots > MAX_ROBOTS || !rate_ok {
            return Err(SimError::Invalid(format!(
                "need 1 to {MAX_ROBOTS} robots and a rate of {MIN_RATE_HZ} to {MAX_RATE_HZ} Hz \
                 (robots {}, rate {} Hz)",
                cfg.robots, cfg.rate_hz
            )));
        }
        cfg.model.validate()?;
        let ids = (0..cfg.robots)
            .map(|i| RobotId::new(&format!("robomaster_{}", cfg.first_index + i)))
            .collect::<Result<Vec<_>, _>>()?;
        let views = Arc::new(Mutex::new(
            ids.iter()
                .map(|id| SimRobotView {
                    id: id.clone(),
                    truth: RobotState::default(),
                    published: 0,
                    references: 0,
                    malformed_references: 0,
                    last_reference: None,
                })
                .collect(),
        ));
        let stamps = Arc::new(Mutex::new(vec![Vec::new(); cfg.robots]));
        let (v, s) = (views.clone(), stamps.clone());
        let run_cfg = cfg.clone();
        let worker = DdsThread::start(
            "freyja-sim",
            move || build(&cfg, &ids),
            move |(ctx, nodes, robots), stop| {
                run(&run_cfg, robots, &v, &s, stop);
                drop(nodes);
                drop(ctx);
            },
        )
        .map_err(|e| match e {
            StartError::Build(e) => e,
            StartError::Thread(why) => SimError::Invalid(why),
        })?;
        Ok(Self { worker, views, stamps })
    }

    /// Every robot's view.
    pub fn robots(&self) -> Vec<SimRobotView> {
        lock(&self.views).clone()
    }

    /// Stamps (seconds since the epoch) of every CurrentState robot `i` published, if
    /// recording was on.
    pub fn stamps(&self, i: usize) -> Vec<f64> {
        lock(&self.stamps).get(i).cloned().unwrap_or_default()
    }

    /// Stop publishing and close DDS.
    pub fn stop(mut self) {
        self.worker.halt();
    }
}

type Built = (ros2_client::Context, Vec<ros2_client::Node>, Vec<SimRobot>);

fn build(cfg: &SimConfig, ids: &[RobotId]) -> Result<Built, SimError> {
    let ctx = ros::open_context(cfg.domain_id)?;
    let mut nodes = Vec::new();
    let mut robots = Vec::new();
    for (i, id) in ids.iter().enumerate() {
        let mut node = ros::new_node(&ctx, &id.namespace(), "freyja_sim")?;
        let qos = ros::freyja_qos(1);
        let writer = ros::publisher::<CurrentState>(&mut node, id, CURRENT_STATE, qos.clone())?;
        let reader = ros::subscription::<ReferenceState>(&mut node, id, REFERENCE_STATE, qos)?;
        let angle = TAU * i as f64 / ids.len() as f64;
        let start = [cfg.start_radius * angle.cos(), cfg.start_radius * angle.sin()];
        let robot = Robot::new(cfg.model.clone(), start, cfg.seed.wrapping_add(i as u64))?;
        robots.push(SimRobot { robot, writer, reader });
        nodes.push(node);
    }
    Ok((ctx, nodes, robots))
}

fn run(
    cfg: &SimConfig,
    mut robots: Vec<SimRobot>,
    views: &Mutex<Vec<SimRobotView>>,
    stamps: &Mutex<Vec<Vec<f64>>>,
    stop: &AtomicBool,
) {
    let period = Duration::from_secs_f64(1.0 / cfg.rate_hz);
    let dt = period.as_secs_f64();
    let mut next = Instant::now();
    while !stop.load(Ordering::Relaxed) {
        for (i, r) in robots.iter_mut().enumerate() {
            let mut view = lock(views)[i].clone();
            follow_references(cfg, r, &mut view);
            r.robot.advance(dt);
            let m = r.robot.measure();
            let yaw = view.last_reference.as_ref().map_or(0.0, |x| x.yaw);
            let msg = state_message(m, yaw, dt);
            let stamp = msg.header.stamp.as_secs_f64();
            if r.writer.publish(msg).is_ok() {
                view.published += 1;
                if cfg.record_stamps {
                    lock(stamps)[i].push(stamp);
                }
            }
            view.truth = r.robot.truth();
            lock(views)[i] = view;
        }
        next += period;
        let now = Instant::now();
        if next > now {
            std::thread::sleep(next - now);
        } else {
            // Running late: do not burst to catch up.
            next = now;
        }
    }
}

fn follow_references(cfg: &SimConfig, r: &mut SimRobot, view: &mut SimRobotView) {
    loop {
        match r.reader.take() {
            Ok(Some((msg, _))) => {
                view.references += 1;
                view.last_reference = Some(msg);
            }
            Ok(None) => break,
            Err(_) => view.malformed_references += 1,
        }
    }
    // Freyja holds the last reference forever.
    if let Some(reference) = &view.last_reference {
        let v = match cfg.mode {
            ControlMode::VelOnly => reference.velocity(),
            ControlMode::PosVel => {
                let p = r.robot.truth().p;
                let k = cfg.position_gain;
                [reference.vn + k * (reference.pn - p[0]), reference.ve + k * (reference.pe - p[1])]
            }
        };
        r.robot.command(v);
    }
}

/// The CurrentState Freyja would publish for a measured state.
pub fn state_message(m: RobotState, yaw: f64, dt: f64) -> CurrentState {
    let mut s = CurrentState {
        header: Header { stamp: Time::now(), frame_id: "map".into() },
        state_valid: 1,
        ..CurrentState::default()
    };
    s.state_vector[sv::PN] = m.p[0];
    s.state_vector[sv::PE] = m.p[1];
    s.state_vector[sv::VN] = m.v[0];
    s.state_vector[sv::VE] = m.v[1];
    s.state_vector[sv::YAW] = yaw;
    s.state_vector[sv::DELTA_T] = dt;
    s
}
