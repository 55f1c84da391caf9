//! Why a plugin was refused or a call failed.

use std::path::PathBuf;

/// One header field that differs between plugin and host.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Mismatch {
    /// The field (`contract`, `rustc`, `policy-api`).
    pub field: &'static str,
    /// What the plugin was built for.
    pub plugin: String,
    /// What this host speaks.
    pub host: String,
}

impl std::fmt::Display for Mismatch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "built for {} {}, host speaks {}", self.field, self.plugin, self.host)
    }
}

/// A plugin library that could not be used.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// No file at the path.
    #[error("{path}: no such file")]
    Missing { path: PathBuf },
    /// The file is not a loadable library.
    #[error("{path}: not a loadable library ({reason})")]
    NotALibrary { path: PathBuf, reason: String },
    /// A library, but not a murmur plugin.
    #[error("{path}: not a murmur plugin (no `murmur_plugin_entry` symbol)")]
    NoEntry { path: PathBuf },
    /// The entry symbol is not a function (data, or a symbol of another type): calling it
    /// would crash the host.
    #[error("{path}: exports `murmur_plugin_entry` as {kind}, not as a function: not a murmur plugin (plugins export it with `export_*!`)")]
    EntryNotCode { path: PathBuf, kind: String },
    /// The entry returned null or a header without the magic number.
    #[error("{path}: exports `murmur_plugin_entry` but its header is not a murmur plugin header")]
    BadHeader { path: PathBuf },
    /// Versions differ; every differing field is listed.
    #[error("{path}: incompatible plugin `{name}`: {}; rebuild it against this murmur", list(.mismatches))]
    Incompatible { path: PathBuf, name: String, mismatches: Vec<Mismatch> },
    /// The plugin is of another kind than the caller asked for.
    #[error("{path}: plugin `{name}` is a {found} plugin, expected a {expected} plugin")]
    WrongKind { path: PathBuf, name: String, expected: &'static str, found: String },
    /// The plugin's table is shorter than this host needs.
    #[error("{path}: plugin `{name}` has a {found}-byte table, this host needs {needed}: it was built against an older murmur-policy-api; rebuild it against this one")]
    TableTooSmall { path: PathBuf, name: String, found: usize, needed: usize },
    /// Looked for a plugin by name and found none.
    #[error("no {kind} plugin named `{name}` in the plugin path ({searched}); `murmur plugins` lists what is there")]
    NotFound { kind: &'static str, name: String, searched: String },
}

fn list(m: &[Mismatch]) -> String {
    m.iter().map(ToString::to_string).collect::<Vec<_>>().join("; ")
}

/// A plugin entry that reported an error or panicked (the panic was caught in the plugin).
#[derive(Debug, Clone, thiserror::Error)]
#[error("plugin `{plugin}`: {message}")]
pub struct CallError {
    /// The plugin's name.
    pub plugin: String,
    /// What it said.
    pub message: String,
}
