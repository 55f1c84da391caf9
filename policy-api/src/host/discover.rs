//! The plugin search path and what is found on it.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::{LoadError, PluginLibrary};

/// Colon-separated directories searched before the defaults.
pub const PLUGIN_PATH_ENV: &str = "MURMUR_PLUGIN_PATH";

/// One library file found on the search path: open and checked, or why not.
#[derive(Debug)]
pub struct Discovered {
    /// The file.
    pub path: PathBuf,
    /// The checked library, or the reason it was refused.
    pub result: Result<Arc<PluginLibrary>, LoadError>,
}

/// The search path: `extra` (from config) first, then `$MURMUR_PLUGIN_PATH`, then the
/// directory of the running executable and its `../lib/murmur/plugins` (where `cargo build`
/// and an install put them). Duplicates removed, order kept.
pub fn search_path(extra: &[PathBuf]) -> Vec<PathBuf> {
    let mut dirs: Vec<PathBuf> = extra.to_vec();
    if let Some(env) = std::env::var_os(PLUGIN_PATH_ENV) {
        dirs.extend(std::env::split_paths(&env).filter(|p| !p.as_os_str().is_empty()));
    }
    let build = build_dirs();
    if let Some(exe_dir) = build.last() {
        dirs.push(exe_dir.join("../lib/murmur/plugins"));
    }
    dirs.extend(build);
    let mut seen = Vec::new();
    dirs.retain(|d| {
        let key = d.canonicalize().unwrap_or_else(|_| d.clone());
        if seen.contains(&key) {
            false
        } else {
            seen.push(key);
            true
        }
    });
    dirs
}

/// Where this build put the plugin library of crate `crate_name` (e.g. `murmur_encoder`):
/// beside the running executable, or one level up from a test binary in
/// `target/<profile>/deps` (`cargo test` leaves a freshly built cdylib in `deps/`, `cargo build`
/// copies it up). For tests and benchmarks of this workspace; the error says how to build it.
pub fn built_library(crate_name: &str) -> Result<PathBuf, String> {
    let file =
        format!("{}{crate_name}{}", std::env::consts::DLL_PREFIX, std::env::consts::DLL_SUFFIX);
    // Beside the executable first: a freshly built cdylib a `cargo test` left in `deps/`.
    let candidates: Vec<PathBuf> = build_dirs().iter().rev().map(|d| d.join(&file)).collect();
    candidates.iter().find(|p| p.is_file()).cloned().ok_or_else(|| {
        let package = crate_name.replace('_', "-");
        let shown = candidates.last().map_or(file.clone(), |p| p.display().to_string());
        format!("{shown} is missing: build the plugin first (`cargo build -p {package}`)")
    })
}

/// Where cargo put the running executable's build, profile directory first: a test binary
/// lives in `target/<profile>/deps`, the plugins and binaries one level up.
fn build_dirs() -> Vec<PathBuf> {
    let Some(exe_dir) =
        std::env::current_exe().ok().and_then(|e| e.parent().map(Path::to_path_buf))
    else {
        return Vec::new();
    };
    match exe_dir.parent().filter(|_| exe_dir.ends_with("deps")) {
        Some(up) => vec![up.to_path_buf(), exe_dir],
        None => vec![exe_dir],
    }
}

/// Every shared library in `dirs` (not recursive), opened and checked.
pub fn discover(dirs: &[PathBuf]) -> Vec<Discovered> {
    let mut found = Vec::new();
    for dir in dirs {
        let Ok(entries) = std::fs::read_dir(dir) else { continue };
        let mut paths: Vec<PathBuf> = entries
            .filter_map(Result::ok)
            .map(|e| e.path())
            .filter(|p| is_shared_library(p))
            .collect();
        paths.sort();
        for path in paths {
            let result = PluginLibrary::open(&path);
            found.push(Discovered { path, result });
        }
    }
    found
}

fn is_shared_library(p: &Path) -> bool {
    let ext = p.extension().and_then(|e| e.to_str()).unwrap_or("");
    p.is_file() && matches!(ext, "so" | "dylib" | "dll")
}
