//! murmur's headless pipeline: batches drawn from recorded driving ([`batch`]), offline
//! training ([`training`]), evaluation in simulation ([`evaluation`]), and the two pieces the
//! console's live control loop shares with evaluation: the policy step ([`policy`]) and the
//! safety shield between policy and robots ([`shield`]). What a sentence means comes from
//! `murmur-language`; the console crate holds the operator UI and the commands.

#![forbid(unsafe_code)]

pub mod batch;
pub mod evaluation;
pub mod policy;
pub mod progress;
pub mod shield;
pub mod training;

mod robot_config;

pub use robot_config::load_robot_config;
