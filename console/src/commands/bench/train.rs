//! `murmur bench train` (being built).

/// Options of `murmur bench train`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Run the benchmark and print its numbers.
pub fn run(_args: &Args, _registry: &crate::plugins::Registry) -> anyhow::Result<()> {
    anyhow::bail!("`murmur bench train` is not built yet")
}
