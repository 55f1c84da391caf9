//! The plugin registry: the search path, what is on it, and loading a plugin by kind and name.

use std::path::PathBuf;
use std::sync::Arc;

use super::{discover, search_path, Discovered, LoadError, PluginLibrary};
use crate::PluginKind;

/// Every plugin library found on the search path, checked.
#[derive(Debug)]
pub struct Registry {
    dirs: Vec<PathBuf>,
    found: Vec<Discovered>,
}

impl Registry {
    /// Scan `extra` dirs (from flags/config), then `$MURMUR_PLUGIN_PATH`, then the defaults.
    pub fn scan(extra: &[PathBuf]) -> Self {
        let dirs = search_path(extra);
        let found = discover(&dirs);
        Self { dirs, found }
    }

    /// The directories searched, in order.
    pub fn dirs(&self) -> &[PathBuf] {
        &self.dirs
    }

    /// Everything found, usable or not.
    pub fn found(&self) -> &[Discovered] {
        &self.found
    }

    /// The first usable plugin of `kind` named `name`. A refused library of that name is
    /// reported instead of "not found", so the operator sees why.
    pub fn load(&self, kind: PluginKind, name: &str) -> Result<Arc<PluginLibrary>, LoadError> {
        let mut refused = None;
        for d in &self.found {
            match &d.result {
                Ok(lib) if lib.info().kind == Ok(kind) && lib.info().name == name => {
                    return Ok(lib.clone())
                }
                Err(e @ LoadError::Incompatible { name: n, .. })
                    if n == name && refused.is_none() =>
                {
                    refused = Some(e.to_string());
                }
                _ => {}
            }
        }
        let searched =
            self.dirs.iter().map(|d| d.display().to_string()).collect::<Vec<_>>().join(":");
        match refused {
            Some(why) => Err(LoadError::NotFound {
                kind: kind.name(),
                name: name.into(),
                searched: format!("{searched}; a library of that name was refused: {why}"),
            }),
            None => Err(LoadError::NotFound { kind: kind.name(), name: name.into(), searched }),
        }
    }

    /// Names of the usable plugins of `kind` (for errors and completion).
    pub fn names(&self, kind: PluginKind) -> Vec<String> {
        self.found
            .iter()
            .filter_map(|d| d.result.as_ref().ok())
            .filter(|l| l.info().kind == Ok(kind))
            .map(|l| l.info().name.clone())
            .collect()
    }
}
