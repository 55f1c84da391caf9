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
