//! `murmur collect` (being built).

/// Options of `murmur collect`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Run the command.
pub fn run(_args: &Args, _registry: &crate::plugins::Registry) -> anyhow::Result<()> {
    anyhow::bail!("`murmur collect` is not built yet")
}
