//! `murmur bench`: benchmarks that print numbers (`--json` for tools).

pub mod encoder;
pub mod latency;
pub mod train;

/// Which benchmark.
#[derive(Debug, clap::Subcommand)]
pub enum Bench {
    /// Training updates per second (paper and CI configurations).
    Train(train::Args),
    /// Observation-to-action latency for N agents (p50, p99).
    Latency(latency::Args),
    /// Sentence-encoder throughput and latency.
    Encoder(encoder::Args),
}

/// Run the chosen benchmark.
pub fn run(bench: &Bench, registry: &crate::plugins::Registry) -> anyhow::Result<()> {
    match bench {
        Bench::Train(a) => train::run(a, registry),
        Bench::Latency(a) => latency::run(a, registry),
        Bench::Encoder(a) => encoder::run(a, registry),
    }
}
