//! The simulated robot's parameters from a TOML file (`configs/robot.toml` documents them).

use std::path::Path;

use anyhow::Context;
use murmur_robot_model::RobotConfig;

/// Read and validate a robot config; `None` gives the built-in defaults (a RoboMaster S1).
pub fn load_robot_config(path: Option<&Path>) -> anyhow::Result<RobotConfig> {
    let Some(path) = path else { return Ok(RobotConfig::default()) };
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("robot config {}", path.display()))?;
    let cfg: RobotConfig = toml::from_str(&text)
        .map_err(|e| anyhow::anyhow!("robot config {}: {e}", path.display()))?;
    cfg.validate().with_context(|| format!("robot config {}", path.display()))?;
    Ok(cfg)
}
