//! Safety on every hop: stale state, lost link, shutdown, speed limit and geofence, malformed
//! CDR on either side.

use std::process::Command;
use std::time::Duration;

use murmur_bridge::config::ZenohMode;
use murmur_bridge::core::Why;
use murmur_bridge::sim::{Sim, SimConfig};
use murmur_bridge::{Bridge, RobotId};

use crate::common::*;

/// A fleet that also listens, so a Python peer can reach it directly (Zenoh peers do not
/// route for each other).
async fn fleet_listening(bridge: &str, port: u16) -> std::sync::Arc<murmur_bridge::Fleet> {
    let mut cfg = murmur_bridge::FleetConfig::default();
    cfg.zenoh.connect = Some(vec![bridge.to_string()]);
    cfg.zenoh.listen = Some(vec![endpoint(port)]);
    murmur_bridge::Fleet::open(cfg).await.unwrap()
}

fn id(s: &str) -> RobotId {
    RobotId::new(s).unwrap()
}

/// Keep commanding `v` in-process at 5 Hz until the returned task is aborted.
fn keep_commanding(
    h: murmur_bridge::BridgeHandle,
    robot: RobotId,
    v: [f64; 2],
) -> tokio::task::JoinHandle<()> {
    tokio::spawn(async move {
        loop {
            let _ = h.send_velocity(&robot, v);
            tokio::time::sleep(Duration::from_millis(200)).await;
        }
    })
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn killing_the_state_source_gives_one_zero_and_refuses_commands() {
    require_netns();
    let (domain, port) = (33, 17633);
    let bridge = Bridge::start(bridge_config(domain, port)).await.unwrap();
    let (mut state, echo) = cyclone_robot(domain, "robomaster_1");
    let h = bridge.handle();
    assert!(
        wait_until(Duration::from_secs(30), || h
            .status()
            .robot(&id("robomaster_1"))
            .is_some_and(|r| r.state.received > 0))
        .await
    );
    let commands = keep_commanding(h.clone(), id("robomaster_1"), [0.0, 0.25]);
    echo.wait_json("commanded reference", Duration::from_secs(30), |v| f(v, "ve") == 0.25);
    // Commands keep arriving, but without fresh state they are refused: silence.
    kill_expect_one_zero(&mut state, &echo, 0.5 + 0.5).await;
    commands.abort();
    let r = h.status().robot(&id("robomaster_1")).unwrap().clone();
    assert_eq!((r.refs.zeros, r.last_why), (1, Some(Why::StaleState)));
    assert!(r.refs.refused >= 3, "{r:?}");
    bridge.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn losing_the_zenoh_link_gives_one_zero_before_the_command_timeout() {
    require_netns();
    let (domain, port) = (34, 17634);
    let mut cfg = bridge_config(domain, port);
    cfg.command.command_timeout = 10.0; // so only link loss can explain a quick zero
    let bridge = Bridge::start(cfg).await.unwrap();
    let (_state, echo) = cyclone_robot(domain, "robomaster_1");
    let mut cmd = py_command(port, "robomaster_1", [-0.2, 0.0], 2.0, true);
    echo.wait_json("commanded reference", Duration::from_secs(30), |v| f(v, "vn") == -0.2);
    // The command timeout is 10 s: only the lost link can explain a zero this quick.
    kill_expect_one_zero(&mut cmd, &echo, 1.0).await;
    let st = bridge.handle().status();
    assert!(st.commands.link_losses >= 1, "{st:?}");
    let r = st.robot(&id("robomaster_1")).unwrap();
    assert_eq!((r.refs.zeros, r.last_why), (1, Some(Why::LinkLost)));
    bridge.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sigterm_sends_zero_to_every_robot_before_exit() {
    require_netns();
    let (domain, port) = (35, 17635);
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("bridge.toml");
    std::fs::write(
        &config,
        format!(
            "[ros]\ndomain_id = {domain}\ndiscovery_interval = 0.2\n[zenoh]\nlisten = [\"{}\"]\n\
             [status]\ninterval = 0.5\n",
            endpoint(port)
        ),
    )
    .unwrap();
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_murmur-bridge"));
    cmd.arg("run").arg("--config").arg(&config);
    let mut bridge = Proc::spawn("murmur-bridge run", cmd);
    let sim =
        Sim::start(SimConfig { robots: 3, domain_id: domain, ..SimConfig::default() }).unwrap();
    let fleet = fleet(&endpoint(port), ZenohMode::Peer).await;
    assert!(
        wait_until(Duration::from_secs(30), || fleet.robots().len() == 3).await,
        "fleet saw {:?}; bridge stderr:\n{}",
        fleet.robots(),
        bridge.stderr()
    );
    let moving = |sim: &Sim| {
        sim.robots().iter().all(|r| r.last_reference.as_ref().is_some_and(|x| x.vn == 0.2))
    };
    let mut all_moving = false;
    for _ in 0..100 {
        for r in fleet.robots() {
            fleet.send_velocity(&r, [0.2, 0.0]).unwrap();
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
        if moving(&sim) {
            all_moving = true;
            break;
        }
    }
    assert!(all_moving, "robots never followed the command: {:?}", sim.robots());
    bridge.signal("TERM");
    let status = bridge.wait_exit(Duration::from_secs(10));
    assert!(status.success(), "exit {status:?}; stderr:\n{}", bridge.stderr());
    // The zeros are reliable and the bridge waited for them before exiting.
    tokio::time::sleep(Duration::from_millis(300)).await;
    for r in sim.robots() {
        let last = r.last_reference.clone().unwrap();
        assert_eq!(
            (last.vn, last.ve),
            (0.0, 0.0),
            "{} still moving: {r:?}\nbridge stderr:\n{}",
            r.id,
            bridge.stderr()
        );
    }
    assert!(bridge.stderr().contains("SIGTERM: sent zero to 3 robots"), "{}", bridge.stderr());
    assert!(bridge.stderr().contains("robomaster_3"), "status output names the robots");
    fleet.close().await;
    sim.stop();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn speed_limit_and_geofence_clamp_before_publishing() {
    require_netns();
    let (domain, port) = (36, 17636);
    let mut cfg = bridge_config(domain, port);
    cfg.limits.max_speed = 0.3;
    cfg.limits.per_robot.insert("robomaster_2".into(), 0.1);
    let bridge = Bridge::start(cfg).await.unwrap();
    let d = domain.to_string();
    // robomaster_1 is 0.05 m from the north fence (arena 3.8 m, radius 0.25: limit 1.65 m).
    let args = ["--ns", "robomaster_1", "--ns", "robomaster_2", "--domain", &d];
    let state = Proc::python(
        "dds_peer.py",
        &[&["state", "--pos", "1.6,0", "--pos", "0,0"][..], &args].concat(),
    );
    let echo = Proc::python("dds_peer.py", &[&["echo-ref"][..], &args].concat());
    state.wait_ready();
    echo.wait_ready();
    let h = bridge.handle();
    assert!(
        wait_until(Duration::from_secs(30), || h
            .status()
            .robots
            .iter()
            .filter(|r| r.state.received > 0)
            .count()
            == 2)
        .await
    );
    let c1 = keep_commanding(h.clone(), id("robomaster_1"), [1.0, 1.0]);
    let c2 = keep_commanding(h.clone(), id("robomaster_2"), [1.0, 0.0]);
    // Speed first: (1, 1) -> 0.3 m/s, (0.212, 0.212); then the fence: 0.05 m in 0.5 s = 0.1.
    let r1 =
        echo.wait_json("clamped reference", Duration::from_secs(10), |v| v["ns"] == "robomaster_1");
    assert!((f(&r1, "vn") - 0.1).abs() < 1e-9, "{r1}");
    assert!((f(&r1, "ve") - 0.3 / 2f64.sqrt()).abs() < 1e-9, "{r1}");
    let r2 =
        echo.wait_json("per-robot limit", Duration::from_secs(10), |v| v["ns"] == "robomaster_2");
    assert!((f(&r2, "vn") - 0.1).abs() < 1e-9 && f(&r2, "ve") == 0.0, "{r2}");
    c1.abort();
    c2.abort();
    let st = h.status();
    assert!(st.robots.iter().all(|r| r.refs.clamped > 0), "{st:?}");
    bridge.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn malformed_cdr_on_either_side_is_counted_and_dropped() {
    require_netns();
    let (domain, port) = (37, 17637);
    let bridge = Bridge::start(bridge_config(domain, port)).await.unwrap();
    let d = domain.to_string();
    let ep = endpoint(port);
    // DDS side: a writer of the right type name but a truncated layout, next to a good robot.
    let bad = Proc::python(
        "dds_peer.py",
        &["bad-state", "--ns", "robomaster_1", "--domain", &d, "--rate", "20"],
    );
    let good = Proc::python("dds_peer.py", &["state", "--ns", "robomaster_2", "--domain", &d]);
    bad.wait_ready();
    good.wait_ready();
    let h = bridge.handle();
    let r = |n: &str| h.status().robot(&id(n)).cloned();
    assert!(
        wait_until(Duration::from_secs(30), || r("robomaster_1")
            .is_some_and(|x| x.state.malformed >= 3))
        .await,
        "bad CDR from Cyclone was not counted: {:?}",
        h.status()
    );
    assert_eq!(r("robomaster_1").unwrap().state.relayed, 0);
    // Zenoh side: garbage, a wrong encapsulation and a truncated ReferenceState.
    let fleet = fleet_listening(&ep, 17640).await;
    for payload in ["deadbeef", "00070000000000000000", "000100000100000002000000"] {
        let p = Proc::python(
            "zenoh_peer.py",
            &[
                "put-raw",
                "--connect",
                &ep,
                "--key",
                "robomaster_2/reference_state",
                "--hex",
                payload,
                "--count",
                "3",
            ],
        );
        p.wait_json("done", Duration::from_secs(20), |v| v["done"] == 3);
    }
    // And garbage on a state key reaches the console's fleet, which counts it.
    let p = Proc::python(
        "zenoh_peer.py",
        &[
            "put-raw",
            "--connect",
            &endpoint(17640),
            "--key",
            "robomaster_9/current_state",
            "--hex",
            "00010000ff",
            "--count",
            "3",
        ],
    );
    p.wait_json("done", Duration::from_secs(20), |v| v["done"] == 3);
    assert!(
        wait_until(Duration::from_secs(5), || h.status().commands.malformed >= 9).await,
        "{:?}",
        h.status()
    );
    assert!(wait_until(Duration::from_secs(5), || fleet.malformed() >= 3).await);
    // Nothing crashed: the good robot is still relayed and can still be commanded.
    let before = r("robomaster_2").unwrap().state.relayed;
    assert!(
        wait_until(Duration::from_secs(5), || r("robomaster_2").unwrap().state.relayed
            > before + 10)
        .await
    );
    fleet.send_velocity(&id("robomaster_2"), [0.1, 0.0]).unwrap();
    assert!(
        wait_until(Duration::from_secs(5), || r("robomaster_2").unwrap().refs.published > 0).await
    );
    assert!(fleet.state(&id("robomaster_2")).is_some());
    fleet.close().await;
    bridge.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_killed_bridge_leaves_no_robot_driving_under_the_robot_side_watchdog() {
    require_netns();
    let (domain, port) = (50, 17650);
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("bridge.toml");
    std::fs::write(
        &config,
        format!(
            "[ros]\ndomain_id = {domain}\ndiscovery_interval = 0.2\n[zenoh]\nlisten = [\"{}\"]\n",
            endpoint(port)
        ),
    )
    .unwrap();
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_murmur-bridge"));
    cmd.arg("run").arg("--config").arg(&config);
    let bridge = Proc::spawn("murmur-bridge run", cmd);
    // Freyja holds its last reference; the watchdog beside it is what stops the robot.
    let sim =
        Sim::start(SimConfig { robots: 1, domain_id: domain, ..SimConfig::default() }).unwrap();
    let dog = murmur_bridge::watchdog::Watchdog::start(murmur_bridge::watchdog::WatchdogConfig {
        robots: vec![id("robomaster_1")],
        domain_id: domain,
        timeout: 0.5,
    })
    .unwrap();
    let fleet = fleet(&endpoint(port), ZenohMode::Peer).await;
    assert!(
        wait_until(Duration::from_secs(30), || fleet.robots().len() == 1).await,
        "bridge stderr:\n{}",
        bridge.stderr()
    );
    let speed = |sim: &Sim| sim.robots()[0].truth.v[0].hypot(sim.robots()[0].truth.v[1]);
    let robot = id("robomaster_1");
    let mut moving = false;
    for _ in 0..100 {
        fleet.send_velocity(&robot, [0.0, 0.25]).unwrap();
        tokio::time::sleep(Duration::from_millis(100)).await;
        if speed(&sim) > 0.2 {
            moving = true;
            break;
        }
    }
    assert!(moving, "the robot never drove: {:?}", sim.robots());
    assert_eq!(dog.stops(), vec![0], "no stop while the bridge republishes");
    bridge.signal("KILL");
    let killed = std::time::Instant::now();
    // The console goes on commanding; nothing reaches the robot any more.
    let mut stopped_after = None;
    while killed.elapsed() < Duration::from_secs(6) {
        let _ = fleet.send_velocity(&robot, [0.0, 0.25]);
        tokio::time::sleep(Duration::from_millis(50)).await;
        if speed(&sim) < 0.02 {
            stopped_after = Some(killed.elapsed());
            break;
        }
    }
    let after = stopped_after
        .unwrap_or_else(|| panic!("still driving 6 s after the kill: {:?}", sim.robots()));
    assert!(after <= Duration::from_secs(2), "below 0.02 m/s only after {after:?}");
    assert_eq!(dog.stops(), vec![1], "one stop");
    let last = sim.robots()[0].last_reference.clone().unwrap();
    assert_eq!((last.vn, last.ve), (0.0, 0.0));
    eprintln!(
        "watchdog: robot below 0.02 m/s {:.2} s after SIGKILL of the bridge",
        after.as_secs_f64()
    );
    fleet.close().await;
    dog.stop();
    sim.stop();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_command_flood_reaches_dds_at_the_publish_rate() {
    require_netns();
    let (domain, port) = (51, 17651);
    let bridge = Bridge::start(bridge_config(domain, port)).await.unwrap();
    let (_state, echo) = cyclone_robot(domain, "robomaster_1");
    let h = bridge.handle();
    let robot = id("robomaster_1");
    assert!(
        wait_until(Duration::from_secs(30), || h
            .status()
            .robot(&robot)
            .is_some_and(|r| r.state.received > 0))
        .await
    );
    let started = std::time::Instant::now();
    let mut sent = 0u64;
    while started.elapsed() < Duration::from_secs(1) {
        let _ = h.send_velocity(&robot, [0.0, 0.2]);
        sent += 1;
        if sent.is_multiple_of(100) {
            tokio::task::yield_now().await;
        }
    }
    echo.wait_json("flooded reference", Duration::from_secs(10), |v| f(v, "ve") == 0.2);
    tokio::time::sleep(Duration::from_millis(300)).await;
    let r = h.status().robot(&robot).unwrap().clone();
    // At most 50 Hz at once plus the republish ticks (10 Hz, and the bridge's other ticks),
    // over the whole time the bridge worked through the flood (the sends it took; the rest
    // found its queue full): some hundred, of hundreds of thousands taken.
    let secs = started.elapsed().as_secs_f64();
    let bound = (secs * 100.0).ceil() as u64 + 10;
    assert!(r.refs.published <= bound, "{} published, at most {bound}: {r:?}", r.refs.published);
    assert!(r.refs.throttled > 1000, "{sent} sent: {r:?}");
    eprintln!(
        "flood: {sent} sends in 1 s, {} commands taken, {} published in {secs:.1} s",
        r.refs.published + r.refs.throttled,
        r.refs.published
    );
    bridge.shutdown().await;
}
