//! murmur-bridge: Freyja robots over ROS 2 (ros2-client, RustDDS) relayed to Zenoh with the
//! key and payload conventions of zenoh-bridge-ros2dds, a per-robot deadman, speed limit and
//! geofence, a console-side fleet API, and simulated Freyja robots. See `docs/bridge.md`.

#![forbid(unsafe_code)]

#[cfg(feature = "ros2")]
pub mod bench;
#[cfg(feature = "ros2")]
pub mod bridge;
pub mod config;
pub mod core;
#[cfg(feature = "ros2")]
pub mod dds_thread;
pub mod fleet;
pub mod frames;
pub mod msg;
pub mod names;
pub mod netguard;
pub mod numbers;
#[cfg(feature = "ros2")]
pub mod ros;
#[cfg(feature = "ros2")]
pub mod sim;
pub mod status;
#[cfg(feature = "ros2")]
pub mod watchdog;
pub mod zsession;

#[cfg(feature = "ros2")]
pub use bridge::{Bridge, BridgeError, BridgeHandle, Source};
pub use config::BridgeConfig;
pub use fleet::{Fleet, FleetConfig, RobotLink, RobotSample};
pub use names::RobotId;
