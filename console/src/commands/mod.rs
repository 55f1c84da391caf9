//! The headless commands, one module each.

pub mod bench;
pub mod collect;
pub mod embed;
pub mod eval;
pub mod plugins;
pub mod probe;
pub mod probe_variants;
pub mod train;
