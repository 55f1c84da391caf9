//! The secure profile (`scripts/init-secure`): mutual TLS and access control by certificate
//! name. An authenticated console drives a robot; a peer without a certificate from the
//! fleet's CA cannot connect, so it moves no robot (the independent Python peer tries); an
//! authenticated console cannot spoof a robot's state.

use std::path::Path;
use std::process::Command;
use std::time::Duration;

use murmur_bridge::config::{ZenohConfig, ZenohMode};
use murmur_bridge::sim::{Sim, SimConfig};
use murmur_bridge::{Bridge, Fleet, FleetConfig, RobotId};

use crate::common::*;

fn init_secure(dir: &Path, port: u16) {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scripts/init-secure");
    let out = Command::new(script).arg(dir).arg("127.0.0.1").arg(port.to_string()).output();
    let out = out.unwrap_or_else(|e| panic!("cannot run scripts/init-secure: {e}"));
    assert!(out.status.success(), "init-secure: {}", String::from_utf8_lossy(&out.stderr));
}

fn console_config(dir: &Path, ep: &str) -> FleetConfig {
    FleetConfig {
        zenoh: ZenohConfig {
            config_file: Some(dir.join("console-zenoh.json5")),
            mode: Some(ZenohMode::Client),
            listen: Some(Vec::new()),
            connect: Some(vec![ep.to_string()]),
            ..ZenohConfig::default()
        },
        ..FleetConfig::default()
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn under_the_secure_profile_only_the_authenticated_console_moves_robots() {
    require_netns();
    let (domain, port) = (52, 17652);
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    init_secure(d, port);
    let ep = format!("tls/127.0.0.1:{port}");
    let mut cfg = bridge_config(domain, port);
    cfg.zenoh.listen = None;
    cfg.zenoh.config_file = Some(d.join("bridge-zenoh.json5"));
    let bridge = Bridge::start(cfg).await.unwrap();
    let sim =
        Sim::start(SimConfig { robots: 1, domain_id: domain, ..SimConfig::default() }).unwrap();
    let id = RobotId::new("robomaster_1").unwrap();
    let last_ve = |sim: &Sim| sim.robots()[0].last_reference.as_ref().map(|r| r.ve);

    // A peer with no client certificate (it trusts the CA) cannot open a session.
    let mut no_cert = FleetConfig::default();
    let plain = d.join("no-cert.json5");
    std::fs::write(
        &plain,
        format!(
            "{{ transport: {{ link: {{ tls: {{ root_ca_certificate: \"{}\" }} }} }} }}",
            d.join("ca.crt").display()
        ),
    )
    .unwrap();
    no_cert.zenoh = ZenohConfig { config_file: Some(plain), ..console_config(d, &ep).zenoh };
    let refused = Fleet::open(no_cert).await.err().map(|e| e.to_string()).unwrap_or_default();
    assert!(refused.contains(&ep), "a console without a certificate must not connect: {refused:?}");

    // The independent Python peer, without a certificate, commands 0.3 m/s for 3 s.
    let mut intruder = Proc::python(
        "zenoh_peer.py",
        &[
            "command",
            "--connect",
            &ep,
            "--ns",
            "robomaster_1",
            "--vn",
            "0.0",
            "--ve",
            "0.3",
            "--rate",
            "20",
        ],
    );
    tokio::time::sleep(Duration::from_secs(3)).await;
    let sent = intruder.json().iter().filter(|v| v["sent"].is_u64()).count();
    intruder.kill();
    assert_eq!(
        last_ve(&sim),
        None,
        "the robot got a reference from a peer without a certificate ({sent} sent)"
    );

    // The authenticated console sees the robot and drives it.
    let fleet = Fleet::open(console_config(d, &ep)).await.unwrap();
    assert!(
        wait_until(Duration::from_secs(30), || fleet.state(&id).is_some()).await,
        "no state over mTLS"
    );
    let mut moving = false;
    for _ in 0..100 {
        fleet.send_velocity(&id, [0.0, 0.2]).unwrap();
        tokio::time::sleep(Duration::from_millis(100)).await;
        if last_ve(&sim) == Some(0.2) {
            moving = true;
            break;
        }
    }
    assert!(moving, "the authenticated console did not drive the robot: {:?}", sim.robots());

    // A console's certificate does not let it speak for a robot: its false state (the golden
    // CurrentState, at (0, 1)) is denied at the bridge and never reaches another console.
    let golden: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/freyja_golden.json"),
        )
        .unwrap(),
    )
    .unwrap();
    let false_state = golden["CurrentState"]["hex"].as_str().unwrap().to_string();
    let console_file = d.join("console-zenoh.json5");
    let spoofer = Proc::python(
        "zenoh_peer.py",
        &[
            "put-raw",
            "--connect",
            &ep,
            "--session-mode",
            "client",
            "--config",
            console_file.to_str().unwrap(),
            "--key",
            "robomaster_1/current_state",
            "--hex",
            &false_state,
            "--count",
            "40",
        ],
    );
    let mut spoofed = 0;
    let started = std::time::Instant::now();
    while started.elapsed() < Duration::from_secs(15)
        && !spoofer.json().iter().any(|v| v["done"] == 40)
    {
        if fleet.state(&id).is_some_and(|s| (s.p[0] - 0.0).hypot(s.p[1] - 1.0) < 0.05) {
            spoofed += 1;
        }
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    assert!(
        spoofer.json().iter().any(|v| v["done"] == 40),
        "the spoofer never sent: {}",
        spoofer.stderr()
    );
    assert_eq!(spoofed, 0, "a console's false state reached another console");
    eprintln!("secure: {sent} commands from a peer without a certificate, 0 reached the robot; the authenticated console drives it");
    fleet.close().await;
    bridge.shutdown().await;
    sim.stop();
}
