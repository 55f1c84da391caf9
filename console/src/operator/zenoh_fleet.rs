//! A real fleet over Zenoh (murmur-bridge or the standard zenoh-bridge-ros2dds), in real time.
//! The robots are the ones seen when the console starts, numbered in natural order of their
//! namespaces (`robomaster_2` before `robomaster_10`).

use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::Context;
use murmur_bridge::{FleetConfig, RobotId};

use super::fleet::{FleetBackend, State};

/// The console's Zenoh fleet.
pub struct ZenohFleet {
    fleet: Arc<murmur_bridge::Fleet>,
    ids: Vec<RobotId>,
    stale_after: Duration,
    endpoint: String,
}

impl std::fmt::Debug for ZenohFleet {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ZenohFleet").field("robots", &self.ids).finish_non_exhaustive()
    }
}

impl ZenohFleet {
    /// Open the session and wait up to `wait` for `want` robots (`None`: the first one, then
    /// one more second for the rest to report). Needs a multi-threaded tokio runtime.
    pub async fn open(
        cfg: FleetConfig,
        want: Option<usize>,
        wait: Duration,
    ) -> anyhow::Result<Self> {
        let endpoint = cfg.zenoh.connect.clone().unwrap_or_default().join(", ");
        let fleet = murmur_bridge::Fleet::open(cfg)
            .await
            .context("opening the Zenoh session to the fleet")?;
        let deadline = Instant::now() + wait;
        let mut first_seen: Option<Instant> = None;
        loop {
            let seen = fleet.robots().len();
            if seen > 0 && first_seen.is_none() {
                first_seen = Some(Instant::now());
            }
            let enough = match want {
                Some(n) => seen >= n,
                None => first_seen.is_some_and(|t| t.elapsed() > Duration::from_secs(1)),
            };
            if enough {
                break;
            }
            if Instant::now() > deadline {
                let names: Vec<String> =
                    fleet.robots().iter().map(|r| r.as_str().to_string()).collect();
                anyhow::bail!(
                    "{} robot(s) reported state within {:.0} s ({}), {} wanted: is murmur-bridge (or \
                     zenoh-bridge-ros2dds) running and reachable at {endpoint}? `murmur-bridge sim` \
                     plus `murmur-bridge run` give simulated robots",
                    seen,
                    wait.as_secs_f64(),
                    if names.is_empty() { "none".into() } else { names.join(", ") },
                    want.map_or("at least one".to_string(), |n| n.to_string()),
                );
            }
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
        let mut ids = fleet.robots();
        ids.sort_by_key(|id| natural_key(id.as_str()));
        if let Some(n) = want {
            ids.truncate(n);
        }
        Ok(Self { fleet, ids, stale_after: Duration::from_millis(500), endpoint })
    }
}

/// Sort key: the name with its trailing number compared as a number.
fn natural_key(name: &str) -> (String, u64) {
    let digits = name.len() - name.trim_end_matches(|c: char| c.is_ascii_digit()).len();
    let (stem, num) = name.split_at(name.len() - digits);
    (stem.to_string(), num.parse().unwrap_or(0))
}

impl FleetBackend for ZenohFleet {
    fn describe(&self) -> String {
        format!("zenoh {}", self.endpoint)
    }

    fn names(&self) -> Vec<String> {
        self.ids.iter().map(|id| id.as_str().to_string()).collect()
    }

    fn states(&mut self) -> Vec<Option<State>> {
        self.ids
            .iter()
            .map(|id| {
                let s = self.fleet.state(id)?;
                (s.age() <= self.stale_after).then_some([s.p[0], s.p[1], s.v[0], s.v[1]])
            })
            .collect()
    }

    fn state_ages(&self) -> Vec<Option<f64>> {
        self.ids.iter().map(|id| Some(self.fleet.state(id)?.age().as_secs_f64())).collect()
    }

    fn send(&mut self, velocities: &[[f64; 2]]) -> anyhow::Result<()> {
        for (id, v) in self.ids.iter().zip(velocities) {
            self.fleet.send_velocity(id, *v).with_context(|| format!("commanding {id}"))?;
        }
        Ok(())
    }

    fn advance(&mut self, _seconds: f64) {}

    fn simulated(&self) -> bool {
        false
    }
}

impl Drop for ZenohFleet {
    fn drop(&mut self) {
        // Zero to every robot whatever ended the console; the bridge's deadman and the
        // console's liveliness token cover a crash.
        for id in &self.ids {
            let _ = self.fleet.send_velocity(id, [0.0; 2]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn robots_sort_by_their_number() {
        let mut names = vec!["robomaster_10", "robomaster_2", "robomaster_1", "alpha"];
        names.sort_by_key(|n| natural_key(n));
        assert_eq!(names, ["alpha", "robomaster_1", "robomaster_2", "robomaster_10"]);
    }
}
