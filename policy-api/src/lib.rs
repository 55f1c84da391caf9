//! # murmur's stable plugin contract
//!
//! A plugin is a `cdylib` exporting one `#[no_mangle] extern "C"` entry point,
//! [`ENTRY_SYMBOL`], that returns a [`PluginHeader`]: identity and versions first, then a
//! pointer to a kind-specific `#[repr(C)]` table of `extern "C"` functions. The host reads and
//! checks the header (magic, contract version, rustc version, policy-api version) before it
//! calls anything else, and refuses a mismatch field by field.
//!
//! Only flat numeric buffers, lengths, UTF-8 strings as `(ptr, len)` and opaque handles cross
//! the boundary. Strings coming back (errors, JSON descriptions) are written into a host-owned
//! [`StrSink`], so no allocation ever changes sides. Every entry point catches panics.
//!
//! Plugin authors implement a safe trait ([`Objective`], [`PolicyModel`], [`Encoder`]) and
//! invoke one export macro ([`export_objective!`], [`export_model!`], [`export_encoder!`]);
//! they never write `unsafe`. Rules for evolving the contract: entries are only ever appended
//! to a table; removing or changing one bumps [`CONTRACT_VERSION`].

pub mod abi;
pub mod encoder;
mod error;
pub mod model;
pub mod objective;
mod shim;
#[doc(hidden)]
pub mod __private {
    pub use crate::shim::*;
}

#[cfg(feature = "host")]
pub mod host;

pub use abi::{PluginHeader, PluginKind, StrRef, StrSink, CONTRACT_VERSION, ENTRY_SYMBOL};
pub use encoder::Encoder;
pub use error::PluginError;
pub use model::{PolicyModel, TrainBatch, TrainBatchView};
pub use objective::{Objective, QView};

/// The version of this crate, recorded in every plugin built against it.
pub const API_VERSION: &str = env!("CARGO_PKG_VERSION");
/// The rustc that compiled this crate (and so the plugin or host that links it).
pub const RUSTC_VERSION: &str = env!("MURMUR_RUSTC_VERSION");
