//! Load benchmark: N simulated robots publish CurrentState over real DDS, the bridge relays
//! them to Zenoh, and a Zenoh subscriber in a separate session counts and times them.
//!
//! Loss is counted inside a measurement window that starts once every robot has been seen at
//! the subscriber: every stamp the simulator published in the window must arrive exactly once.
//! Latency is end to end through the bridge: simulator publish (the message's header stamp)
//! to Zenoh delivery at the subscriber, wall clock, same machine.

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, Instant};

use serde::Serialize;

use crate::bridge::{Bridge, BridgeError};
use crate::config::{BridgeConfig, ZenohMode};
use crate::msg::{from_payload, CurrentState, Time};
use crate::names::{RobotId, CURRENT_STATE};
use crate::sim::{Sim, SimConfig, SimError};
use crate::zsession::{self, declare_err, ZenohError};

/// Benchmark settings.
#[derive(Debug, Clone)]
pub struct BenchConfig {
    /// Simulated robots.
    pub robots: usize,
    /// State rate per robot, Hz.
    pub rate_hz: f64,
    /// Length of the measurement window, seconds.
    pub seconds: f64,
    /// Zenoh port on 127.0.0.1 for the bridge.
    pub port: u16,
    /// DDS domain.
    pub domain_id: u16,
}

/// What the benchmark measured.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct BenchReport {
    /// Robots.
    pub robots: usize,
    /// Rate per robot, Hz.
    pub rate_hz: f64,
    /// Window actually measured, seconds.
    pub seconds: f64,
    /// States published by the simulator in the window.
    pub published: u64,
    /// Of those, received at the Zenoh subscriber.
    pub received: u64,
    /// published - received.
    pub lost: u64,
    /// Samples received more than once.
    pub duplicates: u64,
    /// Relay latency percentiles, milliseconds.
    pub latency_p50_ms: f64,
    /// 99th percentile.
    pub latency_p99_ms: f64,
    /// Worst.
    pub latency_max_ms: f64,
    /// States relayed per second (received / seconds).
    pub throughput_per_s: f64,
}

/// Why the benchmark failed to run.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// Bad settings.
    #[error("bench: {0}")]
    Invalid(String),
    /// Bridge.
    #[error(transparent)]
    Bridge(#[from] BridgeError),
    /// Simulator.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// Subscriber session.
    #[error(transparent)]
    Zenoh(#[from] ZenohError),
    /// Not every robot showed up.
    #[error("only {seen} of {want} robots reached the Zenoh subscriber within {secs} s")]
    Warmup { seen: usize, want: usize, secs: u64 },
}

/// Per robot: (stamp, latency) of every received sample.
type Received = Arc<Mutex<BTreeMap<RobotId, Vec<(f64, f64)>>>>;

fn wall_now() -> f64 {
    Time::now().as_secs_f64()
}

/// Run the benchmark (needs a multi-threaded tokio runtime).
pub async fn run(cfg: &BenchConfig) -> Result<BenchReport, BenchError> {
    if cfg.robots == 0 || !(cfg.seconds.is_finite() && cfg.seconds > 0.0 && cfg.rate_hz > 0.0) {
        return Err(BenchError::Invalid("robots, rate and seconds must be positive".into()));
    }
    let endpoint = format!("tcp/127.0.0.1:{}", cfg.port);
    let mut bcfg = BridgeConfig::default();
    bcfg.ros.domain_id = cfg.domain_id;
    bcfg.ros.discovery_interval = 0.2;
    bcfg.zenoh.listen = Some(vec![endpoint.clone()]);
    bcfg.status.interval = 0.0;
    let bridge = Bridge::start(bcfg).await?;
    let received: Received = Arc::new(Mutex::new(BTreeMap::new()));
    let session = subscriber(&endpoint, received.clone()).await?;
    let sim = Sim::start(SimConfig {
        robots: cfg.robots,
        domain_id: cfg.domain_id,
        rate_hz: cfg.rate_hz,
        record_stamps: true,
        ..SimConfig::default()
    })?;
    wait_for_all(&received, cfg.robots, Duration::from_secs(60)).await?;
    // Start the window a moment after the last robot appeared, so it is fully established.
    tokio::time::sleep(Duration::from_millis(500)).await;
    let (t0, started) = (wall_now(), Instant::now());
    tokio::time::sleep(Duration::from_secs_f64(cfg.seconds)).await;
    let t1 = wall_now();
    let measured = started.elapsed().as_secs_f64();
    // Let in-flight samples arrive before counting.
    tokio::time::sleep(Duration::from_secs(2)).await;
    let stamps: Vec<Vec<f64>> = (0..cfg.robots).map(|i| sim.stamps(i)).collect();
    let views = sim.robots();
    sim.stop();
    bridge.shutdown().await;
    let _ = session.close().await;
    let got = received.lock().unwrap_or_else(PoisonError::into_inner).clone();
    let ids: Vec<RobotId> = views.into_iter().map(|v| v.id).collect();
    Ok(score(cfg, &ids, &stamps, &got, (t0, t1), measured))
}

async fn subscriber(endpoint: &str, received: Received) -> Result<zenoh::Session, BenchError> {
    let z = crate::config::ZenohConfig {
        mode: Some(ZenohMode::Peer),
        listen: Some(Vec::new()),
        connect: Some(vec![endpoint.to_string()]),
        ..Default::default()
    };
    let session = zsession::open(&z).await?;
    let key = format!("*/{CURRENT_STATE}");
    session
        .declare_subscriber(&key)
        .callback(move |sample| {
            let now = wall_now();
            let Some((id, _)) = RobotId::from_key(sample.key_expr().as_str()) else { return };
            let Ok(s) = from_payload::<CurrentState>(&sample.payload().to_bytes()) else { return };
            let stamp = s.header.stamp.as_secs_f64();
            received
                .lock()
                .unwrap_or_else(PoisonError::into_inner)
                .entry(id)
                .or_default()
                .push((stamp, now - stamp));
        })
        .background()
        .await
        .map_err(declare_err(format!("subscriber {key}")))?;
    Ok(session)
}

async fn wait_for_all(received: &Received, want: usize, limit: Duration) -> Result<(), BenchError> {
    let start = Instant::now();
    loop {
        let seen = received.lock().unwrap_or_else(PoisonError::into_inner).len();
        if seen >= want {
            return Ok(());
        }
        if start.elapsed() > limit {
            return Err(BenchError::Warmup { seen, want, secs: limit.as_secs() });
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

fn in_window(t: f64, w: (f64, f64)) -> bool {
    t >= w.0 && t < w.1
}

/// Count loss and latency inside the window.
fn score(
    cfg: &BenchConfig,
    ids: &[RobotId],
    stamps: &[Vec<f64>],
    got: &BTreeMap<RobotId, Vec<(f64, f64)>>,
    window: (f64, f64),
    measured: f64,
) -> BenchReport {
    let (mut published, mut received, mut duplicates) = (0u64, 0u64, 0u64);
    let mut latencies = Vec::new();
    for (id, sent) in ids.iter().zip(stamps) {
        let sent: Vec<u64> =
            sent.iter().filter(|t| in_window(**t, window)).map(|t| t.to_bits()).collect();
        published += sent.len() as u64;
        let mut seen = std::collections::HashSet::new();
        for (stamp, lat) in got.get(id).map(Vec::as_slice).unwrap_or_default() {
            if !in_window(*stamp, window) {
                continue;
            }
            if !seen.insert(stamp.to_bits()) {
                duplicates += 1;
                continue;
            }
            latencies.push(*lat * 1e3);
        }
        received += sent.iter().filter(|s| seen.contains(s)).count() as u64;
    }
    latencies.sort_by(f64::total_cmp);
    let pct = |q: f64| {
        if latencies.is_empty() {
            f64::NAN
        } else {
            latencies[((latencies.len() - 1) as f64 * q).round() as usize]
        }
    };
    BenchReport {
        robots: cfg.robots,
        rate_hz: cfg.rate_hz,
        seconds: measured,
        published,
        received,
        lost: published - received,
        duplicates,
        latency_p50_ms: pct(0.5),
        latency_p99_ms: pct(0.99),
        latency_max_ms: pct(1.0),
        throughput_per_s: received as f64 / measured,
    }
}

impl BenchReport {
    /// Human-readable summary.
    pub fn render(&self) -> String {
        format!(
            "bench: {} robots x {} Hz for {:.1} s: published {} received {} lost {} duplicates {}\n\
             relay latency (sim publish -> zenoh subscriber): p50 {:.2} ms  p99 {:.2} ms  \
             max {:.2} ms  throughput {:.0} states/s",
            self.robots,
            self.rate_hz,
            self.seconds,
            self.published,
            self.received,
            self.lost,
            self.duplicates,
            self.latency_p50_ms,
            self.latency_p99_ms,
            self.latency_max_ms,
            self.throughput_per_s
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn loss_duplicates_and_percentiles_are_counted_in_the_window() {
        let cfg = BenchConfig { robots: 1, rate_hz: 1.0, seconds: 1.0, port: 0, domain_id: 0 };
        let id = RobotId::new("robomaster_1").unwrap();
        let stamps = vec![vec![0.5, 1.0, 2.0, 3.0, 4.0, 9.0]];
        let mut got = BTreeMap::new();
        got.insert(
            id.clone(),
            vec![(0.5, 0.1), (1.0, 0.001), (2.0, 0.002), (2.0, 0.002), (4.0, 0.003)],
        );
        let r = score(&cfg, &[id], &stamps, &got, (1.0, 5.0), 4.0);
        // Window [1, 5): published 1, 2, 3, 4; 3 was lost; 2 arrived twice.
        assert_eq!((r.published, r.received, r.lost, r.duplicates), (4, 3, 1, 1));
        assert!((r.latency_p50_ms - 2.0).abs() < 1e-9, "{}", r.latency_p50_ms);
        assert!((r.latency_max_ms - 3.0).abs() < 1e-9);
    }
}
