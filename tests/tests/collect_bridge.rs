//! `murmur collect --source bridge` against the real relay: simulated Freyja robots on DDS
//! (`murmur-bridge sim`), murmur-bridge between DDS and Zenoh, and the console's collector on
//! a Zenoh session, all as separate processes. Opens DDS: run inside scripts/netns-run.
#![allow(clippy::unwrap_used)] // test helpers: a panic is the failure report

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};

// DDS domain and Zenoh port of this test (bridge/tests use domains 28-39 and 50-52, ports
// 17628-17640 and 17650-17652).
const DOMAIN: &str = "40";
const PORT: u16 = 17641;

fn bin(name: &str) -> PathBuf {
    let p = murmur_e2e::plugin_dir().join(name);
    assert!(p.is_file(), "{} is missing: build the workspace first", p.display());
    p
}

/// A child process killed on drop.
struct Proc(Child);

impl Drop for Proc {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn spawn(name: &str, args: &[&str]) -> Proc {
    let child = Command::new(bin(name))
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    Proc(child)
}

fn collect(out: &Path, extra: &[&str]) -> Output {
    let endpoint = format!("tcp/127.0.0.1:{PORT}");
    let mut args = vec![
        "collect",
        "--source",
        "bridge",
        "--robot",
        "robomaster_1",
        "--connect",
        &endpoint,
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    Command::new(bin("murmur")).args(&args).output().unwrap()
}

fn bridge_config(dir: &Path) -> PathBuf {
    let cfg = dir.join("bridge.toml");
    let text = format!(
        "[ros]\ndomain_id = {DOMAIN}\ndiscovery_interval = 0.2\n\n[zenoh]\nlisten = [\"tcp/127.0.0.1:{PORT}\"]\n\n[status]\ninterval = 0.0\n"
    );
    std::fs::write(&cfg, text).unwrap();
    cfg
}

#[test]
fn random_driving_is_recorded_through_the_bridge() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("real.csv");
    // Nothing is listening yet: a clear error, and no file.
    let out = collect(&data, &["--minutes", "0.1", "--wait-state", "2"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("no state from robomaster_1"), "{err}");
    assert!(!data.exists(), "a failed start must not create the dataset");

    let _sim = spawn("murmur-bridge", &["sim", "--robots", "1", "--domain", DOMAIN]);
    let cfg = bridge_config(dir.path());
    let _bridge = spawn("murmur-bridge", &["run", "--config", cfg.to_str().unwrap()]);
    let out =
        collect(&data, &["--minutes", "0.2", "--rate", "2", "--seed", "3", "--wait-state", "30"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));

    let ds = murmur_dataset::load(&data).unwrap();
    assert_eq!(ds.rows.len(), 24, "0.2 min at 2 Hz");
    assert_eq!(ds.meta.rate_hz, 2.0);
    let session = serde_json::to_string(&ds.sessions).unwrap();
    assert!(session.contains("bridge:robomaster_1"), "{session}");
    // The robot really drove the recorded actions: displacement along the action's direction.
    let mut cosines = Vec::new();
    for r in &ds.rows {
        let Some(v) = murmur_dataset::actions::velocity(usize::from(r.a)) else { continue };
        let speed = v[0].hypot(v[1]);
        if speed == 0.0 {
            continue;
        }
        let d = [r.next[0] - r.s[0], r.next[1] - r.s[1]];
        let len = d[0].hypot(d[1]);
        cosines.push(if len < 1e-6 { 0.0 } else { (d[0] * v[0] + d[1] * v[1]) / (len * speed) });
    }
    assert!(cosines.len() >= 12, "{} moving rows", cosines.len());
    let mean = cosines.iter().sum::<f64>() / cosines.len() as f64;
    assert!(mean > 0.5, "displacements do not follow the actions: mean cosine {mean}");
}
