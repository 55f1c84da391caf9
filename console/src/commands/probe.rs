//! `murmur probe` (being built).

/// Options of `murmur probe`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Run the command.
pub fn run(_args: &Args, _registry: &crate::plugins::Registry) -> anyhow::Result<()> {
    anyhow::bail!("`murmur probe` is not built yet")
}
