//! The robot-side watchdog (`murmur-bridge watchdog`): one ROS 2 node per robot,
//! `/robomaster_<i>/murmur_watchdog`, beside Freyja. It reads the references the bridge
//! publishes to Freyja and, when a moving one goes unrepeated for longer than its timeout
//! (the bridge republishes every 0.1 s), publishes one stop reference itself: the last
//! reference with its velocity zeroed, so `pos-vel` holds where it was going and `vel-only`
//! stops. `murmur-bridge sim --watchdog` runs the same nodes beside the simulated robots.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, Instant};

use ros2_client::{Publisher, Subscription};

use crate::core::Watch;
use crate::dds_thread::{DdsThread, StartError};
use crate::msg::{Header, ReferenceState, Time};
use crate::names::{NameError, RobotId, REFERENCE_STATE};
use crate::ros::{self, RosError};

/// How often the watchdog looks, Hz.
const CHECK_HZ: f64 = 50.0;

/// Watchdog settings.
#[derive(Debug, Clone)]
pub struct WatchdogConfig {
    /// The robots watched.
    pub robots: Vec<RobotId>,
    /// DDS domain.
    pub domain_id: u16,
    /// A moving reference older than this is stopped, seconds.
    pub timeout: f64,
}

/// Why the watchdog could not start.
#[derive(Debug, thiserror::Error)]
pub enum WatchdogError {
    /// Bad settings.
    #[error("watchdog: {0}")]
    Invalid(String),
    /// DDS.
    #[error(transparent)]
    Ros(#[from] RosError),
    /// Robot name.
    #[error(transparent)]
    Name(#[from] NameError),
}

struct Watched {
    watch: Watch,
    last: Option<ReferenceState>,
    reader: Subscription<ReferenceState>,
    writer: Publisher<ReferenceState>,
}

/// Running watchdog nodes.
pub struct Watchdog {
    worker: DdsThread,
    stops: Arc<Mutex<Vec<u64>>>,
}

impl Watchdog {
    /// Start one node per robot; returns once every reader and writer exists.
    pub fn start(cfg: WatchdogConfig) -> Result<Self, WatchdogError> {
        if !(0.05..=60.0).contains(&cfg.timeout) || cfg.robots.is_empty() {
            return Err(WatchdogError::Invalid(format!(
                "need at least one robot and a timeout of 0.05 to 60 s (got {} s)",
                cfg.timeout
            )));
        }
        let stops = Arc::new(Mutex::new(vec![0; cfg.robots.len()]));
        let counts = stops.clone();
        let run_cfg = cfg.clone();
        let worker = DdsThread::start(
            "watchdog",
            move || build(&cfg),
            move |(ctx, nodes, watched), stop| {
                run(&run_cfg, watched, &counts, stop);
                drop(nodes);
                drop(ctx);
            },
        )
        .map_err(|e| match e {
            StartError::Build(e) => e,
            StartError::Thread(why) => WatchdogError::Invalid(why),
        })?;
        Ok(Self { worker, stops })
    }

    /// Stop references published, per robot.
    pub fn stops(&self) -> Vec<u64> {
        self.stops.lock().unwrap_or_else(PoisonError::into_inner).clone()
    }

    /// Stop watching and close DDS.
    pub fn stop(mut self) {
        self.worker.halt();
    }
}

type Built = (ros2_client::Context, Vec<ros2_client::Node>, Vec<Watched>);

fn build(cfg: &WatchdogConfig) -> Result<Built, WatchdogError> {
    let ctx = ros::open_context(cfg.domain_id)?;
    let (mut nodes, mut watched) = (Vec::new(), Vec::new());
    let timeout = Duration::from_secs_f64(cfg.timeout);
    for id in &cfg.robots {
        let mut node = ros::new_node(&ctx, &id.namespace(), "murmur_watchdog")?;
        let qos = ros::freyja_qos(1);
        let reader =
            ros::subscription::<ReferenceState>(&mut node, id, REFERENCE_STATE, qos.clone())?;
        let writer = ros::publisher::<ReferenceState>(&mut node, id, REFERENCE_STATE, qos)?;
        watched.push(Watched { watch: Watch::new(timeout), last: None, reader, writer });
        nodes.push(node);
    }
    Ok((ctx, nodes, watched))
}

fn run(
    cfg: &WatchdogConfig,
    mut watched: Vec<Watched>,
    stops: &Mutex<Vec<u64>>,
    stop: &AtomicBool,
) {
    let period = Duration::from_secs_f64(1.0 / CHECK_HZ);
    while !stop.load(Ordering::Relaxed) {
        let now = Instant::now();
        for (i, w) in watched.iter_mut().enumerate() {
            while let Ok(Some((msg, _))) = w.reader.take() {
                let v = msg.velocity();
                w.watch.reference(now, v[0].hypot(v[1]) > 1e-9);
                w.last = Some(msg);
            }
            if w.watch.due(now) {
                let held = stop_reference(w.last.as_ref());
                if w.writer.publish(held).is_ok() {
                    stops.lock().unwrap_or_else(PoisonError::into_inner)[i] += 1;
                    eprintln!(
                        "murmur-bridge watchdog: {}: no reference for {} s while moving: stop sent",
                        cfg.robots[i], cfg.timeout
                    );
                }
            }
        }
        std::thread::sleep(period);
    }
}

/// `last` with its velocity and feed-forward zeroed, stamped now.
pub fn stop_reference(last: Option<&ReferenceState>) -> ReferenceState {
    let mut r = last.cloned().unwrap_or_default();
    r.header = Header { stamp: Time::now(), frame_id: "map".into() };
    (r.vn, r.ve, r.vd, r.an, r.ae, r.ad) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_stop_keeps_the_place_and_heading_and_zeroes_the_motion() {
        let last = ReferenceState {
            pn: 0.4,
            pe: -0.2,
            vn: 0.3,
            ve: 0.1,
            yaw: 1.0,
            an: 0.5,
            ..ReferenceState::default()
        };
        let s = stop_reference(Some(&last));
        assert_eq!((s.pn, s.pe, s.yaw), (0.4, -0.2, 1.0));
        assert_eq!((s.vn, s.ve, s.vd, s.an, s.ae, s.ad), (0.0, 0.0, 0.0, 0.0, 0.0, 0.0));
        assert_eq!(stop_reference(None).velocity(), [0.0, 0.0]);
    }
}
