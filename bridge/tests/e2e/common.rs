//! Test harness: the network-namespace self-check, locating the independent peers, child
//! processes whose JSON-lines output can be awaited, and small bridge/fleet set-ups.

use std::io::{BufRead, BufReader};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use murmur_bridge::config::{BridgeConfig, ZenohConfig, ZenohMode};
use murmur_bridge::{netguard, Fleet, FleetConfig};
use serde_json::Value;

/// Refuse to open DDS unless this process is in a private network namespace.
pub fn require_netns() {
    if let Err(e) = netguard::require_loopback_only() {
        panic!(
            "this test opens DDS, whose discovery multicasts on every interface: {e}.\n\
             Build outside, then run: scripts/netns-run cargo test -p murmur-bridge --offline"
        );
    }
}

fn cache() -> PathBuf {
    std::env::var_os("MURMUR_CACHE").map(PathBuf::from).unwrap_or_else(|| {
        PathBuf::from(std::env::var_os("HOME").expect("HOME is set")).join(".cache/murmur")
    })
}

fn tool(env: &str, default: PathBuf, what: &str) -> PathBuf {
    let p = std::env::var_os(env).map(PathBuf::from).unwrap_or(default);
    assert!(
        p.exists(),
        "{what} not found at {} (set {env}, or run scripts/setup to install the test peers)",
        p.display()
    );
    p
}

/// The venv Python with cyclonedds and eclipse-zenoh.
pub fn python() -> PathBuf {
    tool("MURMUR_PYTHON", cache().join("venv/bin/python"), "Python with cyclonedds/eclipse-zenoh")
}

/// The standard Zenoh router.
pub fn zenohd() -> PathBuf {
    tool("MURMUR_ZENOHD", cache().join("zenohd/bin/zenohd"), "zenohd")
}

/// Our Python peer scripts.
pub fn peer_script(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/peers").join(name)
}

/// A child process; stdout lines (JSON where they parse) are collected; killed on drop.
pub struct Proc {
    child: Child,
    lines: Arc<Mutex<Vec<String>>>,
    errs: Arc<Mutex<Vec<String>>>,
    name: String,
}

fn collect(r: impl std::io::Read + Send + 'static, into: Arc<Mutex<Vec<String>>>) {
    std::thread::spawn(move || {
        for line in BufReader::new(r).lines().map_while(Result::ok) {
            into.lock().unwrap().push(line);
        }
    });
}

impl Proc {
    pub fn spawn(name: &str, mut cmd: Command) -> Self {
        cmd.stdout(Stdio::piped()).stderr(Stdio::piped()).stdin(Stdio::null());
        let mut child = cmd.spawn().unwrap_or_else(|e| panic!("cannot start {name}: {e}"));
        let lines = Arc::new(Mutex::new(Vec::new()));
        let errs = Arc::new(Mutex::new(Vec::new()));
        collect(child.stdout.take().unwrap(), lines.clone());
        collect(child.stderr.take().unwrap(), errs.clone());
        Self { child, lines, errs, name: name.into() }
    }

    /// A Python peer script with arguments.
    pub fn python(script: &str, args: &[&str]) -> Self {
        let mut cmd = Command::new(python());
        cmd.arg(peer_script(script)).args(args);
        Self::spawn(&format!("{script} {}", args.join(" ")), cmd)
    }

    pub fn json(&self) -> Vec<Value> {
        self.lines.lock().unwrap().iter().filter_map(|l| serde_json::from_str(l).ok()).collect()
    }

    pub fn stderr(&self) -> String {
        self.errs.lock().unwrap().join("\n")
    }

    /// Wait for a JSON line matching `pred`; panic with the process's stderr on timeout.
    pub fn wait_json(&self, what: &str, timeout: Duration, pred: impl Fn(&Value) -> bool) -> Value {
        let start = Instant::now();
        loop {
            if let Some(v) = self.json().into_iter().find(|v| pred(v)) {
                return v;
            }
            assert!(
                start.elapsed() < timeout,
                "{}: no {what} within {timeout:?}; stderr:\n{}",
                self.name,
                self.stderr()
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    pub fn wait_ready(&self) {
        self.wait_json("ready line", Duration::from_secs(30), |v| v["ready"] == true);
    }

    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// SIGKILL (a crash, not a clean exit).
    pub fn kill(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }

    pub fn signal(&self, sig: &str) {
        let ok = Command::new("kill").arg(format!("-{sig}")).arg(self.pid().to_string()).status();
        assert!(ok.is_ok_and(|s| s.success()), "kill -{sig} {} failed", self.pid());
    }

    pub fn wait_exit(&mut self, timeout: Duration) -> std::process::ExitStatus {
        let start = Instant::now();
        loop {
            if let Some(s) = self.child.try_wait().unwrap() {
                return s;
            }
            assert!(start.elapsed() < timeout, "{} did not exit within {timeout:?}", self.name);
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        self.kill();
    }
}

/// Poll `cond` until true or `timeout`.
pub async fn wait_until(timeout: Duration, mut cond: impl FnMut() -> bool) -> bool {
    let start = Instant::now();
    while start.elapsed() < timeout {
        if cond() {
            return true;
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    cond()
}

pub fn endpoint(port: u16) -> String {
    format!("tcp/127.0.0.1:{port}")
}

/// A bridge on DDS `domain` listening on 127.0.0.1:`port`, no status printing.
pub fn bridge_config(domain: u16, port: u16) -> BridgeConfig {
    let mut c = BridgeConfig::default();
    c.ros.domain_id = domain;
    c.ros.discovery_interval = 0.2;
    c.zenoh.listen = Some(vec![endpoint(port)]);
    c.status.interval = 0.0;
    c
}

/// A console-side fleet connecting to `endpoint` in `mode`.
pub async fn fleet(endpoint: &str, mode: ZenohMode) -> Arc<Fleet> {
    let cfg = FleetConfig {
        zenoh: ZenohConfig {
            mode: Some(mode),
            listen: Some(Vec::new()),
            connect: Some(vec![endpoint.to_string()]),
            ..ZenohConfig::default()
        },
        ..FleetConfig::default()
    };
    Fleet::open(cfg).await.expect("fleet opens")
}

pub fn hex(s: &str) -> Vec<u8> {
    (0..s.len()).step_by(2).map(|i| u8::from_str_radix(&s[i..i + 2], 16).unwrap()).collect()
}

pub fn f(v: &Value, k: &str) -> f64 {
    v[k].as_f64().unwrap_or(f64::NAN)
}

/// A Python eclipse-zenoh command source for `ns` at `rate` Hz (`announce`: with a console
/// liveliness token).
pub fn py_command(port: u16, ns: &str, v: [f64; 2], rate: f64, announce: bool) -> Proc {
    let (vn, ve, rate, ep) = (v[0].to_string(), v[1].to_string(), rate.to_string(), endpoint(port));
    let mut args = vec!["command", "--connect", &ep, "--ns", ns, "--vn", &vn, "--ve", &ve];
    args.extend(["--rate", &rate]);
    if announce {
        args.push("--announce");
    }
    Proc::python("zenoh_peer.py", &args)
}

/// A Cyclone DDS stand-in for one Freyja robot: a CurrentState publisher at the origin and an
/// echo of its ReferenceState, both ready.
pub fn cyclone_robot(domain: u16, ns: &str) -> (Proc, Proc) {
    let d = domain.to_string();
    let state = Proc::python("dds_peer.py", &["state", "--ns", ns, "--domain", &d]);
    let echo = Proc::python("dds_peer.py", &["echo-ref", "--ns", ns, "--domain", &d]);
    state.wait_ready();
    echo.wait_ready();
    (state, echo)
}

/// Wall-clock seconds, as the peers stamp their lines.
pub fn now() -> f64 {
    murmur_bridge::msg::Time::now().as_secs_f64()
}

/// SIGKILL `victim`, then expect at `echo` a zero reference within `within` seconds and one
/// second of silence after it. Returns the seconds from the kill to the zero.
pub async fn kill_expect_one_zero(victim: &mut Proc, echo: &Proc, within: f64) -> f64 {
    let killed = now();
    victim.kill();
    let zero = echo.wait_json("zero reference", Duration::from_secs_f64(within + 2.0), |v| {
        f(v, "t") > killed && f(v, "vn") == 0.0 && f(v, "ve") == 0.0
    });
    let after = f(&zero, "t") - killed;
    assert!(after <= within, "zero came {after:.2} s after the kill (allowed {within} s)");
    tokio::time::sleep(Duration::from_secs(1)).await;
    let later = echo.json().iter().filter(|v| f(v, "t") > f(&zero, "t")).count();
    assert_eq!(later, 0, "after the zero the bridge must be silent until a new command");
    after
}
