//! `murmur bench`: benchmarks that print numbers (`--json` for tools).

pub mod encoder;
pub mod latency;
pub mod representation;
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
}

/// Run the chosen benchmark.
pub fn run(bench: &Bench, registry: &crate::plugins::Registry) -> anyhow::Result<()> {
    match bench {
        Bench::Train(a) => train::run(a, registry),
        Bench::Latency(a) => latency::run(a, registry),
        Bench::Encoder(a) => encoder::run(a, registry),
        Bench::Representation(a) => representation::run(a, registry),
    }
}

/// The `q` quantile of `sorted` (nearest rank; NaN when empty).
fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let i = ((sorted.len() - 1) as f64 * q).round() as usize;
    sorted[i.min(sorted.len() - 1)]
}

/// Wall time of `f`, seconds.
fn seconds(f: impl FnOnce() -> anyhow::Result<()>) -> anyhow::Result<f64> {
    let t = Instant::now();
    f()?;
    Ok(t.elapsed().as_secs_f64())
}
