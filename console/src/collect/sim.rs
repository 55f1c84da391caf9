//! The simulated robot as a collection link: time is simulated, so collection is fast.

use murmur_robot_model::{Robot, RobotConfig};

use super::{CollectLink, LinkState};

/// A `murmur-robot-model` robot behind the [`CollectLink`] interface.
#[derive(Debug)]
pub struct SimLink {
    robot: Robot,
}

impl SimLink {
    /// A robot at rest at the arena centre.
    pub fn new(cfg: RobotConfig, seed: u64) -> anyhow::Result<Self> {
        Ok(Self { robot: Robot::new(cfg, [0.0, 0.0], seed)? })
    }
}

impl CollectLink for SimLink {
    fn source(&self) -> String {
        "sim".into()
    }

    fn describe(&self) -> serde_json::Value {
        serde_json::to_value(self.robot.config()).unwrap_or(serde_json::Value::Null)
    }

    fn state(&mut self) -> anyhow::Result<LinkState> {
        let s = self.robot.measure();
        Ok([s.p[0], s.p[1], s.v[0], s.v[1]])
    }

    fn send(&mut self, v: [f64; 2]) -> anyhow::Result<[f64; 2]> {
        self.robot.command(v);
        Ok(self.robot.current_command())
    }

    fn wait(&mut self, seconds: f64) -> anyhow::Result<()> {
        self.robot.advance(seconds);
        Ok(())
    }

    fn stop(&mut self) -> anyhow::Result<()> {
        self.robot.command([0.0, 0.0]);
        Ok(())
    }
}
