//! Opening a plugin library and checking its header before anything else is called.

use std::ffi::c_void;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use libloading::Library;

use super::entry_symbol::check_entry_is_code;
use super::{LoadError, Mismatch};
use crate::abi::{EntryFn, PluginHeader, PluginKind, CONTRACT_VERSION, ENTRY_SYMBOL, MAGIC};

/// What a plugin says about itself (copied out of its header).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PluginInfo {
    /// Unique name within its kind.
    pub name: String,
    /// Kind, or the raw code when this host does not know it.
    pub kind: Result<PluginKind, u32>,
    /// The plugin crate's version.
    pub version: String,
    /// Contract version.
    pub contract_version: u32,
    /// rustc that built it.
    pub rustc_version: String,
    /// policy-api it was built against.
    pub api_version: String,
    /// One line.
    pub description: String,
    /// Where it was loaded from.
    pub path: PathBuf,
}

impl PluginInfo {
    /// Kind name for display.
    pub fn kind_name(&self) -> String {
        match self.kind {
            Ok(k) => k.name().to_string(),
            Err(code) => format!("unknown kind {code}"),
        }
    }
}

/// An open, checked plugin library. Instances made from it keep it alive.
#[derive(Debug)]
pub struct PluginLibrary {
    // Dropped last: every pointer below points into it.
    lib: Library,
    header: *const PluginHeader,
    info: PluginInfo,
}

// SAFETY: the library handle and the header it exports are immutable after loading; plugin
// tables are plain function pointers. Per-instance thread safety is the instances' concern.
unsafe impl Send for PluginLibrary {}
// SAFETY: as above.
unsafe impl Sync for PluginLibrary {}

impl PluginLibrary {
    /// Open `path` and check its header, without calling anything else.
    pub fn open(path: &Path) -> Result<Arc<Self>, LoadError> {
        let path_buf = path.to_path_buf();
        if !path.is_file() {
            return Err(LoadError::Missing { path: path_buf });
        }
        // SAFETY: loading a library runs its initialisers. murmur plugins have none beyond
        // Rust's own; any other library found in the plugin path is the operator's choice.
        let lib = unsafe { Library::new(path) }.map_err(|e| LoadError::NotALibrary {
            path: path_buf.clone(),
            reason: e.to_string(),
        })?;
        // Before the symbol is called: a data symbol of that name would crash the host.
        check_entry_is_code(path)?;
        // SAFETY: the symbol is a function (checked above) whose type the contract fixes
        // (`EntryFn`); one with another signature is caught by the magic check below.
        let entry: EntryFn = match unsafe { lib.get::<EntryFn>(ENTRY_SYMBOL) } {
            Ok(sym) => *sym,
            Err(_) => return Err(LoadError::NoEntry { path: path_buf }),
        };
        // SAFETY: the entry takes no arguments and returns a pointer to static data.
        let header = unsafe { entry() };
        // SAFETY: non-null headers are read only after checking the magic, which is the first
        // field of every contract version's header.
        if header.is_null() || unsafe { (*header).magic } != MAGIC {
            return Err(LoadError::BadHeader { path: path_buf });
        }
        // SAFETY: the magic matched, so this is a murmur header of some contract version; the
        // fields read by `read_info` are at the same offsets in every version.
        let info = unsafe { read_info(&*header, path_buf) };
        check_versions(&info)?;
        Ok(Arc::new(Self { lib, header, info }))
    }

    /// The plugin's identity and versions.
    pub fn info(&self) -> &PluginInfo {
        &self.info
    }

    /// The kind-specific table, if the plugin is of `kind` and its table is at least
    /// `needed` bytes.
    pub(crate) fn table(
        &self,
        kind: PluginKind,
        needed: usize,
    ) -> Result<*const c_void, LoadError> {
        let _keep_alive = &self.lib;
        let info = &self.info;
        if info.kind != Ok(kind) {
            return Err(LoadError::WrongKind {
                path: info.path.clone(),
                name: info.name.clone(),
                expected: kind.name(),
                found: info.kind_name(),
            });
        }
        // SAFETY: the header was checked at open and lives as long as `self.lib`.
        let h = unsafe { &*self.header };
        if h.vtable.is_null() || h.vtable_size < needed {
            return Err(LoadError::TableTooSmall {
                path: info.path.clone(),
                name: info.name.clone(),
                found: h.vtable_size,
                needed,
            });
        }
        Ok(h.vtable)
    }
}

/// Copy the header's strings out.
///
/// # Safety
/// `h` must be a header with a valid magic whose string fields point to live UTF-8 data.
unsafe fn read_info(h: &PluginHeader, path: PathBuf) -> PluginInfo {
    // SAFETY: forwarded contract.
    let s = |r: crate::StrRef| unsafe { r.to_str_lossy() }.into_owned();
    PluginInfo {
        name: s(h.name),
        kind: PluginKind::from_code(h.kind).ok_or(h.kind),
        version: s(h.version),
        contract_version: h.contract_version,
        rustc_version: s(h.rustc_version),
        api_version: s(h.api_version),
        description: s(h.description),
        path,
    }
}

/// Compare the plugin's recorded versions with this host's; list every difference.
fn check_versions(info: &PluginInfo) -> Result<(), LoadError> {
    let mut mismatches = Vec::new();
    if info.contract_version != CONTRACT_VERSION {
        mismatches.push(Mismatch {
            field: "contract",
            plugin: format!("v{}", info.contract_version),
            host: format!("v{CONTRACT_VERSION}"),
        });
    }
    if info.rustc_version != crate::RUSTC_VERSION {
        mismatches.push(Mismatch {
            field: "rustc",
            plugin: info.rustc_version.clone(),
            host: crate::RUSTC_VERSION.to_string(),
        });
    }
    if !api_compatible(&info.api_version, crate::API_VERSION) {
        mismatches.push(Mismatch {
            field: "policy-api",
            plugin: info.api_version.clone(),
            host: crate::API_VERSION.to_string(),
        });
    }
    if mismatches.is_empty() {
        Ok(())
    } else {
        Err(LoadError::Incompatible {
            path: info.path.clone(),
            name: info.name.clone(),
            mismatches,
        })
    }
}

/// Semver compatibility: same major, or for 0.x the same minor.
fn api_compatible(plugin: &str, host: &str) -> bool {
    let key = |v: &str| {
        let parts: Vec<&str> = v.split('.').collect();
        match parts.as_slice() {
            ["0", minor, ..] => Some(format!("0.{minor}")),
            [major, ..] => Some((*major).to_string()),
            _ => None,
        }
    };
    key(plugin).is_some() && key(plugin) == key(host)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn semver_rules() {
        assert!(api_compatible("0.1.0", "0.1.7"));
        assert!(!api_compatible("0.2.0", "0.1.0"));
        assert!(api_compatible("1.2.0", "1.9.1"));
        assert!(!api_compatible("2.0.0", "1.0.0"));
        assert!(!api_compatible("", "1.0.0"));
    }

    #[test]
    fn missing_and_non_library_files_are_named() {
        let e = PluginLibrary::open(Path::new("/nonexistent/libx.so")).unwrap_err();
        assert!(e.to_string().contains("/nonexistent/libx.so: no such file"), "{e}");
        let dir = std::env::temp_dir().join(format!("murmur-api-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let txt = dir.join("libtext.so");
        std::fs::write(&txt, "not a library").unwrap();
        let e = PluginLibrary::open(&txt).unwrap_err();
        assert!(matches!(e, LoadError::NotALibrary { .. }), "{e}");
        assert!(e.to_string().contains("not a loadable library"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
