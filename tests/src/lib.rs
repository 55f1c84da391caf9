//! End-to-end tests live in `tests/tests/`; this library holds their shared helpers.

#![forbid(unsafe_code)]

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

/// The directory cargo put this build's plugin libraries and binaries in (`target/<profile>`),
/// found from the running test binary (`target/<profile>/deps/<test>`), so any
/// `CARGO_TARGET_DIR` works.
pub fn plugin_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("test binary path");
    let deps = exe.parent().expect("deps dir");
    deps.parent().expect("profile dir").to_path_buf()
}

/// The path of plugin library `crate_name` (e.g. `murmur_objective_soft_q`), failing with
/// instructions when it has not been built.
pub fn plugin_lib(crate_name: &str) -> PathBuf {
    murmur_policy_api::host::built_library(crate_name).unwrap_or_else(|e| panic!("{e}"))
}

/// The directory the test fixture plugins (`tests/fixtures/`, a workspace of their own, so
/// that the README's builds never put them among a user's plugins) are built into, once per
/// test process.
pub fn fixture_dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let manifest = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/Cargo.toml");
        build_out_of_tree(&manifest, &plugin_dir().join("fixtures"))
    })
}

/// Build the cargo project of `manifest` (not a member of this workspace) into `target`,
/// offline; its debug output directory. CI's clippy wrapper (`.ci/run`) lints this workspace
/// only: the fixtures are deliberately bad plugins, so their build goes without it.
pub fn build_out_of_tree(manifest: &Path, target: &Path) -> PathBuf {
    let status = Command::new(env!("CARGO"))
        .env_remove("RUSTC_WORKSPACE_WRAPPER")
        .env_remove("CLIPPY_ARGS")
        .args(["build", "--offline", "--quiet", "--manifest-path"])
        .arg(manifest)
        .arg("--target-dir")
        .arg(target)
        .status()
        .expect("run cargo");
    assert!(status.success(), "{} failed to build", manifest.display());
    target.join("debug")
}

/// Fixture plugin library `crate_name` (e.g. `murmur_fixture_plugin_panics`).
pub fn fixture_lib(crate_name: &str) -> PathBuf {
    let p = fixture_dir().join(format!("lib{crate_name}.so"));
    assert!(p.is_file(), "{} is missing after building the fixtures", p.display());
    p
}
