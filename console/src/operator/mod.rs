//! The operator console: the command language, what a sentence is understood as, the control
//! loop over a fleet (simulated, or real over Zenoh), and the two front ends that drive one
//! [`Session`]: the terminal UI and headless scripts.
//!
//! ```text
//! typed line -> command::parse -> stated goal (coordinates, moves, robots) -> Understood
//!                                 or Interpreter (encoder, stage, standardisation) -> Understood
//!            -> Controller (tasks, e-stop) -> policy (Boltzmann) -> FleetBackend::send, every tick
//! ```

pub mod command;
pub mod control;
pub mod fleet;
pub mod fleet_view;
pub mod journal;
pub mod launch;
pub mod link_health;
pub mod preview;
pub mod queue;
pub mod script;
pub mod session;
pub mod settle;
pub mod stated_goals;
pub mod task_log;
pub mod team;
pub mod ui;
pub mod zenoh_fleet;

pub use fleet::{FleetBackend, SimFleet};
pub use murmur_language::understanding::{FlagThreshold, Interpreter, Understood};
pub use session::{FleetView, Flow, Level, Note, Session, SessionSettings, Unsure};
pub use zenoh_fleet::ZenohFleet;
