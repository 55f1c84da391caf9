//! Robot model parameters: a TOML table so a user can match their own robot.

use serde::{Deserialize, Serialize};

use crate::Arena;

/// Why a robot configuration was refused.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ModelError {
    /// A parameter is outside the range where the model is meaningful.
    #[error("robot model: `{name}` = {value} is invalid: {why}")]
    Invalid { name: &'static str, value: f64, why: &'static str },
}

/// Parameters of the simulated robot. Defaults approximate a RoboMaster S1 under Freyja.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobotConfig {
    /// The arena the geofence enforces.
    pub arena: Arena,
    /// Robot body radius in metres (the geofence keeps the whole body inside).
    pub radius: f64,
    /// Time constant of the first-order velocity lag, seconds (Freyja's 50 Hz loop plus the
    /// wheel controllers settle in a few tenths of a second).
    pub time_constant: f64,
    /// Acceleration limit, m/s^2.
    pub max_accel: f64,
    /// Speed limit, m/s: commands above it are scaled down.
    pub max_speed: f64,
    /// Integration step, seconds.
    pub dt: f64,
    /// Process noise: standard deviation of the velocity disturbance per sqrt(second), m/s.
    pub process_noise: f64,
    /// Measurement noise on reported position, metres (standard deviation).
    pub position_noise: f64,
    /// Measurement noise on reported velocity, m/s (standard deviation).
    pub velocity_noise: f64,
}

impl Default for RobotConfig {
    fn default() -> Self {
        Self {
            arena: Arena::default(),
            radius: 0.25,
            time_constant: 0.3,
            max_accel: 1.0,
            max_speed: 0.6,
            dt: 0.02,
            process_noise: 0.01,
            position_noise: 0.005,
            velocity_noise: 0.01,
        }
    }
}

impl RobotConfig {
    /// Check every parameter; the first problem found is reported by name.
    pub fn validate(&self) -> Result<(), ModelError> {
        let positive = [
            ("arena.size", self.arena.size),
            ("time_constant", self.time_constant),
            ("max_accel", self.max_accel),
            ("max_speed", self.max_speed),
            ("dt", self.dt),
        ];
        for (name, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(ModelError::Invalid { name, value, why: "must be a positive number" });
            }
        }
        let non_negative = [
            ("radius", self.radius),
            ("process_noise", self.process_noise),
            ("position_noise", self.position_noise),
            ("velocity_noise", self.velocity_noise),
        ];
        for (name, value) in non_negative {
            if !(value.is_finite() && value >= 0.0) {
                return Err(ModelError::Invalid { name, value, why: "must be zero or positive" });
            }
        }
        if 2.0 * self.radius >= self.arena.size {
            return Err(ModelError::Invalid {
                name: "radius",
                value: self.radius,
                why: "the robot does not fit in the arena",
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_roundtrip_through_toml() {
        let c = RobotConfig::default();
        c.validate().unwrap();
        let text = toml::to_string(&c).unwrap();
        let back: RobotConfig = toml::from_str(&text).unwrap();
        assert_eq!(back, c);
    }

    #[test]
    fn unknown_keys_and_bad_values_are_refused() {
        assert!(toml::from_str::<RobotConfig>("max_sped = 1.0").is_err());
        let c = RobotConfig { time_constant: 0.0, ..RobotConfig::default() };
        let e = c.validate().unwrap_err();
        assert!(e.to_string().contains("time_constant"), "{e}");
        let c = RobotConfig { radius: 2.0, ..RobotConfig::default() };
        assert!(c.validate().is_err());
    }
}
