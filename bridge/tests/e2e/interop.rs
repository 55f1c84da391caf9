//! Interop with an independent DDS stack (Cyclone DDS via Python cyclonedds) on the ROS side
//! and an independent Zenoh client (Python eclipse-zenoh) on the other.

use std::time::Duration;

use murmur_bridge::msg::{from_payload, CurrentState};
use murmur_bridge::{Bridge, RobotId};

use crate::common::*;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn cyclone_state_reaches_python_zenoh_and_python_commands_reach_cyclone() {
    require_netns();
    let (domain, port) = (31, 17631);
    let bridge = Bridge::start(bridge_config(domain, port)).await.unwrap();
    let d = domain.to_string();
    let state = Proc::python(
        "dds_peer.py",
        &["state", "--ns", "robomaster_1", "--pos", "0.5,-0.25", "--domain", &d],
    );
    let echo = Proc::python("dds_peer.py", &["echo-ref", "--ns", "robomaster_1", "--domain", &d]);
    // `robomaster_*/current_state` is not a valid key expression; `$*` is.
    let zecho = Proc::python(
        "zenoh_peer.py",
        &["echo", "--connect", &endpoint(port), "--key", "robomaster_$*/current_state"],
    );
    for p in [&state, &echo, &zecho] {
        p.wait_ready();
    }

    // ROS 2 (Cyclone) -> bridge -> Zenoh (Python): key without the leading slash, CDR payload
    // with its 4-byte header, no attachment.
    let sample = zecho.wait_json("relayed state", Duration::from_secs(30), |v| {
        v["key"] == "robomaster_1/current_state"
    });
    assert_eq!(sample["attachment"], false);
    let bytes = hex(sample["hex"].as_str().unwrap());
    assert_eq!(&bytes[..4], &[0, 1, 0, 0]);
    let s: CurrentState = from_payload(&bytes).unwrap();
    assert_eq!(s.position(), [0.5, -0.25]);
    assert_eq!(s.yaw(), 0.25);
    assert_eq!(s.header.frame_id, "map");

    // Zenoh (Python, Cyclone's serializer) -> bridge -> ROS 2 (Cyclone), vel-only.
    let _cmd = py_command(port, "robomaster_1", [0.2, 0.1], 2.0, false);
    let r = echo.wait_json("commanded reference", Duration::from_secs(30), |v| {
        (f(v, "vn") - 0.2).abs() < 1e-9 && (f(v, "ve") - 0.1).abs() < 1e-9
    });
    // vel-only: heading held at the robot's, position and acceleration zero.
    for k in ["pn", "pe", "pd", "vd", "an", "ae", "ad"] {
        assert_eq!(f(&r, k), 0.0, "{k} in {r}");
    }
    assert_eq!(f(&r, "yaw"), 0.25);
    let id = RobotId::new("robomaster_1").unwrap();
    let st = bridge.handle().status();
    let robot = st.robot(&id).unwrap();
    assert!(robot.state.relayed > 0 && robot.refs.published > 0, "{st:?}");
    assert_eq!(robot.state.malformed, 0);
    bridge.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn killing_the_command_source_gives_one_zero_within_the_timeout_then_silence() {
    require_netns();
    let (domain, port) = (32, 17632);
    let bridge = Bridge::start(bridge_config(domain, port)).await.unwrap();
    let (_state, echo) = cyclone_robot(domain, "robomaster_1");
    // Another Zenoh session stays connected: the bridge's link is up, so only the command
    // deadman can stop the robot (a lone command source's death is link loss, tested apart).
    let other =
        Proc::python("zenoh_peer.py", &["echo", "--connect", &endpoint(port), "--key", "x/y"]);
    other.wait_ready();
    let mut cmd = py_command(port, "robomaster_1", [0.3, 0.0], 2.0, false);
    echo.wait_json("commanded reference", Duration::from_secs(30), |v| f(v, "vn") == 0.3);
    // The deadman counts from the last command (at most 0.5 s before the kill at 2 Hz).
    kill_expect_one_zero(&mut cmd, &echo, 1.5 + 0.5).await;
    let st = bridge.handle().status();
    let r = st.robot(&RobotId::new("robomaster_1").unwrap()).unwrap().clone();
    assert_eq!(r.refs.zeros, 1, "{st:?}");
    assert_eq!(r.last_why, Some(murmur_bridge::core::Why::CommandTimeout));
    assert!(!r.active);
    bridge.shutdown().await;
}
