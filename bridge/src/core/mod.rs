//! The pure cores of the bridge, one per route and direction, plus the limits they share. No
//! I/O here: everything is driven by explicit times and inputs, so it is unit-tested directly.

mod limits;
mod robot_side_watchdog;
mod ros_to_zenoh_state;
mod zenoh_to_ros_command;

pub use limits::{Limited, Limits};
pub use robot_side_watchdog::Watch;
pub use ros_to_zenoh_state::{Relay, StateCounters, StateRelay};
pub use zenoh_to_ros_command::{
    CommandGate, ControlMode, GateConfig, Reference, Refusal, StateView, Why,
};
