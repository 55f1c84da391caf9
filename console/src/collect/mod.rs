//! `murmur collect`'s machinery: a robot is a source of state and a sink of velocity
//! ([`RobotLink`]); the driver picks uniformly random actions at a fixed rate and records what
//! was really executed. The simulated robot is one link; the bridge adds another.

mod drive;
mod link;
mod robot_config;
mod sim;

pub use drive::{drive, DriveOptions};
pub use link::{LinkState, RobotLink};
pub use robot_config::load_robot_config;
pub use sim::SimLink;
