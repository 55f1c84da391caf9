//! The settings of murmur's `bert` encoder plugin: what the host writes (TOML) and the plugin
//! reads, in one schema both sides compile against, so a key cannot be added, renamed or
//! defaulted on one side only. Each table is parsed and range-checked here; the plugin maps
//! [`ConfigError`] into its own error.
//!
//! Serialisation is part of the contract: the plugin hashes a fitted pool's settings into
//! the pool's content hash, and so into every embedding key made with it. A key added later
//! is left out of the file at its default (`skip_serializing_if`), so older hashes hold.

#![forbid(unsafe_code)]

mod encoder;
mod pool;
mod probe;
mod tune;

pub use encoder::{EncoderConfig, LayerMix, Pooling};
pub use pool::{PoolConfig, SenseConfig};
pub use probe::ProbeConfig;
pub use tune::TuneConfig;

/// A setting is missing, unknown or out of range; the message names the key.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct ConfigError(pub String);

/// `toml::to_string` of a schema table. The tables hold only numbers, strings, lists and
/// tables after plain keys, so serialisation cannot fail; an empty string would be read as
/// the defaults.
pub fn to_toml<T: serde::Serialize>(value: &T) -> String {
    toml::to_string(value).unwrap_or_default()
}

/// For `skip_serializing_if`: a flag left at its default false is not written.
fn is_false(x: &bool) -> bool {
    !*x
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

fn is_one(x: &f64) -> bool {
    *x == 1.0
}
