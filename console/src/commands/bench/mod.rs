//! `murmur bench`: benchmarks that print numbers (`--json` for tools).

pub mod encoder;
pub mod follow;
pub mod latency;
pub mod preview;
pub mod representation;
pub mod team;
pub mod train;

use std::time::Instant;

/// Which benchmark.
#[derive(Debug, clap::Subcommand)]
pub enum Bench {
    /// Training updates per second (paper and CI configurations).
    Train(train::Args),
    /// Observation-to-action latency for N agents (p50, p99).
    Latency(latency::Args),
    /// Sentence-encoder throughput and latency.
    Encoder(encoder::Args),
    /// What a checkpoint's task-representation stage adds per new sentence.
    Representation(representation::Args),
    /// The console's plan before a task moves: its time and how well it predicts.
    Preview(preview::Args),
    /// `follow robot N` through the console's session: distance kept, collisions.
    Follow(follow::Args),
    /// Team orders through the console's session: spread out, line up, sequences, patrols.
    Team(team::Args),
}

/// Run the chosen benchmark.
pub fn run(bench: &Bench, registry: &murmur_policy_api::host::Registry) -> anyhow::Result<()> {
    match bench {
        Bench::Train(a) => train::run(a, registry),
        Bench::Latency(a) => latency::run(a, registry),
        Bench::Encoder(a) => encoder::run(a, registry),
        Bench::Representation(a) => representation::run(a, registry),
        Bench::Preview(a) => preview::run(a, registry),
        Bench::Follow(a) => follow::run(a, registry),
        Bench::Team(a) => team::run(a, registry),
    }
}

/// The value at quantile `q` of sorted samples (nearest rank: the smallest sample with at
/// least a share `q` of the samples at or below it; NaN when empty). Every benchmark's p50,
/// p90 and p99 come from here.
fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let rank = ((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
    sorted[rank - 1]
}

/// `Ok` when the console took a line: none of its notes refuses or asks.
fn taken(notes: &[crate::operator::Note]) -> anyhow::Result<()> {
    use crate::operator::Level;
    match notes.iter().find(|n| matches!(n.level, Level::Error | Level::Ask)) {
        Some(n) => anyhow::bail!("the console did not take the line: {}", n.text),
        None => Ok(()),
    }
}

/// Every robot's position in a session's view; an error when one has no state.
fn positions(s: &crate::operator::Session) -> anyhow::Result<Vec<[f64; 2]>> {
    s.view()
        .robots
        .iter()
        .map(|r| r.position.ok_or_else(|| anyhow::anyhow!("robot {} has no state", r.number)))
        .collect()
}

/// Wall time of `f`, seconds.
fn seconds(f: impl FnOnce() -> anyhow::Result<()>) -> anyhow::Result<f64> {
    let t = Instant::now();
    f()?;
    Ok(t.elapsed().as_secs_f64())
}

#[cfg(test)]
mod tests {
    use super::quantile;

    #[test]
    fn nearest_rank_quantiles() {
        let s: Vec<f64> = (1..=100).map(f64::from).collect();
        assert_eq!(quantile(&s, 0.5), 50.0);
        assert_eq!(quantile(&s, 0.9), 90.0);
        assert_eq!(quantile(&s, 0.99), 99.0);
        assert_eq!(quantile(&[3.0], 0.99), 3.0);
        assert!(quantile(&[], 0.5).is_nan());
    }
}
