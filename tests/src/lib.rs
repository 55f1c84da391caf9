//! End-to-end tests live in `tests/tests/`; this library holds their shared helpers.

use std::path::PathBuf;

/// The directory cargo put this build's plugin libraries in (`target/<profile>`), found from
/// the running test binary (`target/<profile>/deps/<test>`), so any `CARGO_TARGET_DIR` works.
pub fn plugin_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("test binary path");
    let deps = exe.parent().expect("deps dir");
    deps.parent().expect("profile dir").to_path_buf()
}

/// The path of plugin library `crate_name` (e.g. `murmur_objective_soft_q`), failing with
/// instructions when it has not been built.
pub fn plugin_lib(crate_name: &str) -> PathBuf {
    let p = plugin_dir().join(format!("lib{crate_name}.so"));
    assert!(
        p.is_file(),
        "{} is missing: build the plugins first with `cargo build --workspace`",
        p.display()
    );
    p
}
