//! `murmur collect`'s machinery: a robot is a source of state and a sink of velocity
//! ([`CollectLink`]); the driver picks uniformly random actions at a fixed rate and records what
//! was really executed. The simulated robot is one link; a robot behind murmur-bridge (over
//! Zenoh) is the other.

mod bridge_link;
mod drive;
mod link;
mod sim;

pub use bridge_link::{BridgeLink, BridgeOptions};
pub use drive::{drive, DriveOptions};
pub use link::{CollectLink, LinkState};
pub use murmur_pipeline::load_robot_config;
pub use sim::SimLink;
