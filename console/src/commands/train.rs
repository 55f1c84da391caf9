//! `murmur train` (being built).

/// Options of `murmur train`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Run the command.
pub fn run(_args: &Args, _registry: &crate::plugins::Registry) -> anyhow::Result<()> {
    anyhow::bail!("`murmur train` is not built yet")
}
