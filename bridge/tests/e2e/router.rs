//! A console-side fleet and the bridge, both Zenoh clients of a standard `zenohd` router,
//! driving simulated Freyja robots over real DDS.

use std::net::TcpStream;
use std::process::Command;
use std::time::{Duration, Instant};

use murmur_bridge::config::ZenohMode;
use murmur_bridge::sim::{Sim, SimConfig};
use murmur_bridge::{Bridge, RobotId, RobotLink};

use crate::common::*;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn console_through_zenohd_drives_simulated_robots() {
    require_netns();
    let (domain, port) = (38, 17638);
    let ep = endpoint(port);
    let mut cmd = Command::new(zenohd());
    cmd.args(["--listen", &ep, "--no-multicast-scouting"]);
    let router = Proc::spawn("zenohd", cmd);
    let start = Instant::now();
    while TcpStream::connect(("127.0.0.1", port)).is_err() {
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "zenohd never listened: {}",
            router.stderr()
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    let mut cfg = bridge_config(domain, port);
    cfg.zenoh.mode = Some(ZenohMode::Client);
    cfg.zenoh.listen = Some(Vec::new());
    cfg.zenoh.connect = Some(vec![ep.clone()]);
    let bridge = Bridge::start(cfg).await.unwrap();
    let sim =
        Sim::start(SimConfig { robots: 2, domain_id: domain, ..SimConfig::default() }).unwrap();
    let fleet = fleet(&ep, ZenohMode::Client).await;
    assert!(
        wait_until(Duration::from_secs(30), || fleet.robots().len() == 2).await,
        "{:?}",
        fleet.robots()
    );

    let r1: Box<dyn RobotLink> = Box::new(fleet.robot(RobotId::new("robomaster_1").unwrap()));
    let start_p = [sim.robots()[0].truth.p, sim.robots()[1].truth.p];
    let t = Instant::now();
    while t.elapsed() < Duration::from_secs(3) {
        r1.send_velocity([0.0, 0.3]).unwrap();
        tokio::time::sleep(Duration::from_millis(250)).await;
    }
    let moved = |i: usize| {
        let p = sim.robots()[i].truth.p;
        [p[0] - start_p[i][0], p[1] - start_p[i][1]]
    };
    let d1 = moved(0);
    // It starts at (1, 0): east is clear of the fence for 3 s at 0.3 m/s.
    assert!(d1[1] > 0.4 && d1[0].abs() < 0.1, "robomaster_1 moved {d1:?}");
    let d2 = moved(1);
    assert!(d2[0].hypot(d2[1]) < 0.05, "robomaster_2 was not commanded but moved {d2:?}");
    // The console sees the motion through the router.
    let s = r1.state().unwrap();
    assert!((s.v[1] - 0.3).abs() < 0.08 && s.age() < Duration::from_millis(500), "{s:?}");
    // Stop commanding: the deadman zeroes it, and the robot comes to rest.
    tokio::time::sleep(Duration::from_secs(3)).await;
    let v = sim.robots()[0].truth.v;
    assert!(v[0].hypot(v[1]) < 0.05, "robomaster_1 still moving at {v:?}");
    fleet.close().await;
    bridge.shutdown().await;
    sim.stop();
    drop(router);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn pos_vel_mode_moves_from_the_current_position_and_stops_in_place() {
    require_netns();
    let (domain, port) = (30, 17630);
    let mut cfg = bridge_config(domain, port);
    cfg.command.mode = murmur_bridge::core::ControlMode::PosVel;
    let bridge = Bridge::start(cfg).await.unwrap();
    let sim = Sim::start(SimConfig {
        robots: 1,
        domain_id: domain,
        mode: murmur_bridge::core::ControlMode::PosVel,
        ..SimConfig::default()
    })
    .unwrap();
    let fleet = fleet(&endpoint(port), ZenohMode::Peer).await;
    let id = RobotId::new("robomaster_1").unwrap();
    assert!(wait_until(Duration::from_secs(30), || fleet.state(&id).is_some()).await);
    let start = sim.robots()[0].truth.p;
    let t = Instant::now();
    while t.elapsed() < Duration::from_secs(2) {
        fleet.send_velocity(&id, [0.0, 0.25]).unwrap();
        tokio::time::sleep(Duration::from_millis(250)).await;
    }
    // The reference position led the robot from where it was, not from the origin.
    let last = sim.robots()[0].last_reference.clone().unwrap();
    let p = sim.robots()[0].truth.p;
    assert!(p[1] - start[1] > 0.3, "moved {:?} -> {p:?}", start);
    assert!((last.pn - p[0]).abs() < 0.2 && (last.pe - p[1]).abs() < 0.2, "{last:?} vs {p:?}");
    // After the deadman the zero holds the robot where it is (a zero position would pull it
    // 1 m back to the origin).
    tokio::time::sleep(Duration::from_secs(4)).await;
    let rest = sim.robots()[0].clone();
    let zero = rest.last_reference.clone().unwrap();
    assert_eq!((zero.vn, zero.ve), (0.0, 0.0));
    assert!(rest.truth.p[0] > 0.5, "pulled toward the origin: {:?}", rest.truth.p);
    assert!(rest.truth.v[0].hypot(rest.truth.v[1]) < 0.05, "still moving: {:?}", rest.truth.v);
    fleet.close().await;
    bridge.shutdown().await;
    sim.stop();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_zenoh_config_file_is_passed_through() {
    require_netns();
    let (domain, port) = (29, 17629);
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("zenoh.json5");
    // Only the file names the endpoint: if it were ignored the bridge would listen on 7447.
    std::fs::write(&file, format!("{{ listen: {{ endpoints: [\"{}\"] }} }}", endpoint(port)))
        .unwrap();
    let mut cfg = bridge_config(domain, port);
    cfg.zenoh.listen = None;
    cfg.zenoh.config_file = Some(file);
    let bridge = Bridge::start(cfg).await.unwrap();
    let sim =
        Sim::start(SimConfig { robots: 1, domain_id: domain, ..SimConfig::default() }).unwrap();
    let fleet = fleet(&endpoint(port), ZenohMode::Peer).await;
    let id = RobotId::new("robomaster_1").unwrap();
    assert!(wait_until(Duration::from_secs(30), || fleet.state(&id).is_some()).await);
    fleet.close().await;
    bridge.shutdown().await;
    sim.stop();
}
