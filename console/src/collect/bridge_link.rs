//! A real robot (or a simulated Freyja robot) behind murmur-bridge as a collection link: state
//! from `<ns>/current_state` over Zenoh, velocity to `<ns>/reference_state`, time is wall time.
//! While it waits it repeats the command, so the bridge's deadman never fires mid-step.

use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::Context;
use murmur_bridge::fleet::FleetRobot;
use murmur_bridge::{Fleet, FleetConfig, RobotId, RobotLink as _};

use super::{CollectLink, LinkState};

/// How to reach the robot.
#[derive(Debug, Clone)]
pub struct BridgeOptions {
    /// The console's Zenoh session and robot filter.
    pub fleet: FleetConfig,
    /// The robot's namespace, e.g. `robomaster_1`.
    pub robot: String,
    /// How long to wait for the robot's first state.
    pub first_state_timeout: Duration,
    /// A state older than this is refused (the robot or the link is gone).
    pub stale_after: Duration,
    /// How often the command is repeated while waiting.
    pub resend_every: Duration,
}

impl BridgeOptions {
    /// Defaults for `robot` reached through `fleet`.
    pub fn new(fleet: FleetConfig, robot: &str) -> Self {
        Self {
            fleet,
            robot: robot.into(),
            first_state_timeout: Duration::from_secs(10),
            stale_after: Duration::from_millis(500),
            resend_every: Duration::from_millis(100),
        }
    }
}

/// One robot of a Zenoh fleet.
pub struct BridgeLink {
    // Declared first so it drops before the runtime that drives its session.
    fleet: Arc<Fleet>,
    robot: FleetRobot,
    runtime: tokio::runtime::Runtime,
    opts: BridgeOptions,
    command: [f64; 2],
}

impl std::fmt::Debug for BridgeLink {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BridgeLink").field("robot", &self.opts.robot).finish_non_exhaustive()
    }
}

impl BridgeLink {
    /// Open the Zenoh session and wait for the robot's first state.
    pub fn open(opts: BridgeOptions) -> anyhow::Result<Self> {
        let id = RobotId::new(&opts.robot)
            .with_context(|| format!("--robot {:?} is not a ROS namespace", opts.robot))?;
        // zenoh needs a multi-threaded runtime; two workers are plenty for one robot.
        let runtime = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(2)
            .enable_all()
            .build()
            .context("starting the Zenoh runtime")?;
        let fleet = runtime
            .block_on(Fleet::open(opts.fleet.clone()))
            .context("opening the Zenoh session to the fleet")?;
        let robot = fleet.robot(id);
        let link = Self { fleet, robot, runtime, opts, command: [0.0; 2] };
        link.await_first_state()?;
        Ok(link)
    }

    fn await_first_state(&self) -> anyhow::Result<()> {
        let deadline = Instant::now() + self.opts.first_state_timeout;
        while self.robot.state().is_none() {
            if Instant::now() > deadline {
                let seen = self.fleet.robots();
                anyhow::bail!(
                    "no state from {} within {:.0} s (robots seen: {}); is murmur-bridge (or \
                     zenoh-bridge-ros2dds) running and reachable at {:?}? Try `murmur-bridge sim` \
                     plus `murmur-bridge run` for a simulated robot",
                    self.opts.robot,
                    self.opts.first_state_timeout.as_secs_f64(),
                    if seen.is_empty() {
                        "none".to_string()
                    } else {
                        seen.iter().map(|r| r.as_str()).collect::<Vec<_>>().join(", ")
                    },
                    self.opts.fleet.zenoh.connect.clone().unwrap_or_default()
                );
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        Ok(())
    }

    fn transmit(&self, v: [f64; 2]) -> anyhow::Result<()> {
        self.robot
            .send_velocity(v)
            .with_context(|| format!("commanding {} over Zenoh", self.opts.robot))
    }
}

impl CollectLink for BridgeLink {
    fn source(&self) -> String {
        format!("bridge:{}", self.opts.robot)
    }

    fn describe(&self) -> serde_json::Value {
        serde_json::json!({
            "namespace": self.opts.robot,
            "zenoh_connect": self.opts.fleet.zenoh.connect,
            "mode": self.opts.fleet.mode,
        })
    }

    fn state(&mut self) -> anyhow::Result<LinkState> {
        let s = self
            .robot
            .state()
            .ok_or_else(|| anyhow::anyhow!("no state from {}", self.opts.robot))?;
        let age = s.age();
        if age > self.opts.stale_after {
            anyhow::bail!(
                "the state of {} is {:.2} s old (limit {:.2} s): the robot or its link stopped; \
                 the robot was sent a zero velocity",
                self.opts.robot,
                age.as_secs_f64(),
                self.opts.stale_after.as_secs_f64()
            );
        }
        Ok([s.p[0], s.p[1], s.v[0], s.v[1]])
    }

    fn send(&mut self, v: [f64; 2]) -> anyhow::Result<[f64; 2]> {
        self.transmit(v)?;
        self.command = v;
        Ok(v)
    }

    fn wait(&mut self, seconds: f64) -> anyhow::Result<()> {
        let end = Instant::now() + Duration::from_secs_f64(seconds.max(0.0));
        loop {
            let left = end.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return Ok(());
            }
            std::thread::sleep(left.min(self.opts.resend_every));
            if Instant::now() < end {
                self.transmit(self.command)?;
            }
        }
    }

    fn stop(&mut self) -> anyhow::Result<()> {
        self.command = [0.0; 2];
        self.transmit(self.command)
    }
}

impl Drop for BridgeLink {
    fn drop(&mut self) {
        // Zero velocity and a clean session close, whatever ended the collection.
        let fleet = self.fleet.clone();
        self.runtime.block_on(async move { fleet.close().await });
    }
}
