//! The error a plugin returns from its trait methods; it reaches the host as a message.

use std::fmt;

/// An error inside a plugin. Build it from any message: `PluginError::msg(e)` or `"...".into()`.
#[derive(Debug, Clone, PartialEq)]
pub struct PluginError(pub String);

impl PluginError {
    /// Wrap anything printable.
    pub fn msg(m: impl fmt::Display) -> Self {
        Self(m.to_string())
    }
}

impl fmt::Display for PluginError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for PluginError {}

impl From<String> for PluginError {
    fn from(s: String) -> Self {
        Self(s)
    }
}

impl From<&str> for PluginError {
    fn from(s: &str) -> Self {
        Self(s.to_string())
    }
}
