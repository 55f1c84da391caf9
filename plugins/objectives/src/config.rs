//! Objective configs: TOML tables with unknown keys refused.

use murmur_policy_api::PluginError;
use serde::de::DeserializeOwned;

/// Parse an objective's TOML config; an empty string gives the defaults.
pub fn parse<T: DeserializeOwned + Default>(name: &str, text: &str) -> Result<T, PluginError> {
    if text.trim().is_empty() {
        return Ok(T::default());
    }
    toml::from_str(text).map_err(|e| PluginError(format!("{name} config: {}", e.message())))
}

/// Refuse a non-finite Q value, naming the row: the model has diverged and the operator must
/// know, rather than train on NaN.
pub fn check_finite(row: usize, q: &[f32]) -> Result<(), PluginError> {
    match q.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(a) => Err(PluginError(format!(
            "non-finite Q value {} at row {row}, action {a}: the model has diverged",
            q[a]
        ))),
    }
}
