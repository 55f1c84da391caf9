//! The simulated holonomic ground robot (a DJI RoboMaster under Freyja's velocity control).
//!
//! One model, used everywhere a robot is simulated: `murmur collect` records random driving
//! from it, `murmur eval` scores policies in it, and `murmur-bridge sim` wraps it in Freyja's
//! ROS 2 messages. Frames are NED in the horizontal plane: `[north, east]`, metres, m/s.

#![forbid(unsafe_code)]

mod arena;
mod config;
mod robot;

pub use arena::Arena;
pub use config::{ModelError, RobotConfig};
pub use robot::{Robot, RobotState};
