//! `murmur bench encoder` (being built).

/// Options of `murmur bench encoder`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Run the benchmark and print its numbers.
pub fn run(_args: &Args, _registry: &crate::plugins::Registry) -> anyhow::Result<()> {
    anyhow::bail!("`murmur bench encoder` is not built yet")
}
