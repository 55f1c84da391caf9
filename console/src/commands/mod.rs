//! The headless commands, one module each.

pub mod plugins;
