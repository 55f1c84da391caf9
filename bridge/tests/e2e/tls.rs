//! TLS settings pass through a zenoh config file: the bridge listens on a `tls/` endpoint with a
//! certificate, a console that trusts the CA reaches the robots, and one that does not is
//! refused. Certificates are made per test with the `openssl` command.

use std::path::Path;
use std::process::Command;
use std::time::Duration;

use murmur_bridge::config::{ZenohConfig, ZenohMode};
use murmur_bridge::sim::{Sim, SimConfig};
use murmur_bridge::{Bridge, Fleet, FleetConfig, RobotId};

use crate::common::*;

fn openssl(dir: &Path, args: &[&str]) {
    let out = Command::new("openssl").args(args).current_dir(dir).output();
    let out = out.unwrap_or_else(|e| panic!("cannot run openssl (apt-get install openssl): {e}"));
    assert!(out.status.success(), "openssl {args:?}: {}", String::from_utf8_lossy(&out.stderr));
}

/// A CA and a server certificate for 127.0.0.1 signed by it.
fn make_certs(dir: &Path) {
    let ec = ["-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes", "-days", "2"];
    let ca = ["req", "-x509", "-keyout", "ca.key", "-out", "ca.crt", "-subj", "/CN=murmur-test-ca"];
    openssl(dir, &[&ca[..], &ec].concat());
    let csr = ["req", "-keyout", "server.key", "-out", "server.csr", "-subj", "/CN=localhost"];
    openssl(dir, &[&csr[..], &ec[..5]].concat());
    std::fs::write(
        dir.join("ext.cnf"),
        "subjectAltName=IP:127.0.0.1,DNS:localhost\nbasicConstraints=CA:FALSE\n\
         extendedKeyUsage=serverAuth\n",
    )
    .unwrap();
    let sign = ["-CAcreateserial", "-out", "server.crt", "-days", "2", "-extfile", "ext.cnf"];
    let mut all = vec!["x509", "-req", "-in", "server.csr", "-CA", "ca.crt", "-CAkey", "ca.key"];
    all.extend(sign);
    openssl(dir, &all);
}

fn fleet_config(dir: &Path, endpoint: &str, trust_ca: bool) -> FleetConfig {
    let file = dir.join(if trust_ca { "console.json5" } else { "console-untrusting.json5" });
    let tls = if trust_ca {
        format!("{{ root_ca_certificate: \"{}\" }}", dir.join("ca.crt").display())
    } else {
        "{}".to_string()
    };
    std::fs::write(&file, format!("{{ transport: {{ link: {{ tls: {tls} }} }} }}")).unwrap();
    FleetConfig {
        zenoh: ZenohConfig {
            config_file: Some(file),
            mode: Some(ZenohMode::Client),
            listen: Some(Vec::new()),
            connect: Some(vec![endpoint.to_string()]),
            ..ZenohConfig::default()
        },
        ..FleetConfig::default()
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn tls_from_a_zenoh_config_file_admits_only_consoles_that_trust_the_ca() {
    require_netns();
    let (domain, port) = (28, 17628);
    let dir = tempfile::tempdir().unwrap();
    make_certs(dir.path());
    let d = dir.path();
    let ep = format!("tls/127.0.0.1:{port}");
    let bridge_file = d.join("bridge.json5");
    std::fs::write(
        &bridge_file,
        format!(
            "{{ listen: {{ endpoints: [\"{ep}\"] }}, transport: {{ link: {{ tls: {{ \
             listen_private_key: \"{}\", listen_certificate: \"{}\" }} }} }} }}",
            d.join("server.key").display(),
            d.join("server.crt").display()
        ),
    )
    .unwrap();
    let mut cfg = bridge_config(domain, port);
    cfg.zenoh.listen = None;
    cfg.zenoh.config_file = Some(bridge_file);
    let bridge = Bridge::start(cfg).await.unwrap();
    let sim =
        Sim::start(SimConfig { robots: 1, domain_id: domain, ..SimConfig::default() }).unwrap();

    let untrusting = Fleet::open(fleet_config(d, &ep, false)).await.err();
    let why = untrusting.map(|e| e.to_string()).unwrap_or_default();
    assert!(why.contains(&ep), "a console that does not trust the CA must not connect: {why:?}");
    eprintln!("refused as expected: {why}");

    let fleet = Fleet::open(fleet_config(d, &ep, true)).await.unwrap();
    let id = RobotId::new("robomaster_1").unwrap();
    assert!(wait_until(Duration::from_secs(30), || fleet.state(&id).is_some()).await);
    fleet.close().await;
    bridge.shutdown().await;
    sim.stop();
}
