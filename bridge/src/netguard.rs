//! A guard for anything that opens DDS on this project's machines: DDS discovery multicasts on
//! every interface, so tests, the simulator and the benchmark refuse to start unless the only
//! interface up is loopback (i.e. they run inside `scripts/netns-run`).

/// Why DDS must not be opened here.
#[derive(Debug, thiserror::Error)]
#[error(
    "network interface(s) {0} carry routes: DDS discovery would multicast off this machine. Run inside \
     a private network namespace: scripts/netns-run <command> (e.g. scripts/netns-run cargo test \
     -p murmur-bridge --offline), or pass --allow-network to accept it"
)]
pub struct NotIsolated(pub String);

/// Interfaces other than `lo` that carry a route in this process's network namespace, from the
/// text of `/proc/self/net/route` (IPv4: first column) and `/proc/self/net/ipv6_route` (IPv6:
/// last column). `/sys/class/net` is not used: it shows the namespace sysfs was mounted in.
pub fn routed_interfaces(route_v4: &str, route_v6: &str) -> Vec<String> {
    let v4 = route_v4.lines().skip(1).filter_map(|l| l.split_whitespace().next());
    let v6 = route_v6.lines().filter_map(|l| l.split_whitespace().last());
    let mut up: Vec<String> = v4.chain(v6).filter(|n| *n != "lo").map(str::to_string).collect();
    up.sort();
    up.dedup();
    up
}

/// Ok when no interface but loopback carries a route.
pub fn require_loopback_only() -> Result<(), NotIsolated> {
    let read = |p: &str| std::fs::read_to_string(p).unwrap_or_default();
    let up = routed_interfaces(&read("/proc/self/net/route"), &read("/proc/self/net/ipv6_route"));
    if up.is_empty() {
        Ok(())
    } else {
        Err(NotIsolated(up.join(", ")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_routed_interfaces_and_ignores_loopback() {
        let v4 = "Iface\tDestination\tGateway\neth0\t00000000\t010200C0\nlo\t000000E0\t0\n";
        let v6 = "fe80 40 0 00 0 00000100 00000002 00000000 00000001     eth0\n\
                  0000 00 0 00 0 ffffffff 00000001 00000000 00200200       lo\n\
                  fd00 40 0 00 0 00000100 00000002 00000000 00000001     wlan0\n";
        assert_eq!(routed_interfaces(v4, v6), vec!["eth0".to_string(), "wlan0".to_string()]);
        assert!(routed_interfaces("Iface\tDestination\nlo\t000000E0\n", "").is_empty());
        let e = NotIsolated("eth0".into()).to_string();
        assert!(e.contains("scripts/netns-run"), "{e}");
    }
}
