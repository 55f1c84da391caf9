//! The host side: find plugin libraries, check their headers before anything else is called,
//! and wrap each kind's table in a safe handle. Enabled by the `host` feature.

mod discover;
mod encoder;
mod entry_symbol;
mod error;
mod library;
mod model;
mod objective;
mod registry;

pub use discover::{built_library, discover, search_path, Discovered, PLUGIN_PATH_ENV};
pub use encoder::{EncoderInstance, ProbeInstance};
pub use error::{CallError, LoadError, Mismatch};
pub use library::{PluginInfo, PluginLibrary};
pub use model::ModelInstance;
pub use objective::InstanceError;
pub use objective::ObjectiveInstance;
pub use registry::Registry;

use crate::abi::{status_result, StrSink};

/// Call a fallible entry with a fresh error sink and turn its status into a result.
pub(crate) fn call(plugin: &str, f: impl FnOnce(StrSink) -> i32) -> Result<(), CallError> {
    let mut msg = String::new();
    let status = f(StrSink::collect(&mut msg));
    status_result(status, msg).map_err(|e| CallError { plugin: plugin.to_string(), message: e.0 })
}
