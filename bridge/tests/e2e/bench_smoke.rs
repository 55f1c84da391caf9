//! A short run of `murmur-bridge bench`: the binary, real DDS, real Zenoh, no loss.

use std::process::Command;

#[test]
fn a_short_bench_run_loses_nothing() {
    crate::common::require_netns();
    let out = Command::new(env!("CARGO_BIN_EXE_murmur-bridge"))
        .args(["bench", "--robots", "5", "--rate", "50", "--seconds", "3", "--port", "17639"])
        .args(["--domain", "39", "--json"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "bench failed: {stderr}");
    let r: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let n = |k: &str| r[k].as_f64().unwrap();
    // 5 robots x 50 Hz x 3 s = 750 in the window; a loaded machine runs the simulator late
    // (it does not burst to catch up), so only most of them are required.
    assert!(n("published") >= 600.0, "{r}");
    assert_eq!(n("received"), n("published"), "{r}");
    assert_eq!(n("lost"), 0.0, "{r}");
    assert_eq!(n("duplicates"), 0.0, "{r}");
    // A sanity bound, not a performance claim: CI runs many tests at once on 2 cores (p99 was
    // ~390 ms with three suites in parallel, ~2 ms on a quiet machine).
    assert!(n("latency_p99_ms") < 2000.0, "{r}");
}
