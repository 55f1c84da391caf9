//! `murmur`: command a team of ground robots in plain language.

#![forbid(unsafe_code)]

use std::path::PathBuf;

use clap::{Parser, Subcommand};
use murmur_console::commands;
use murmur_policy_api::host::Registry;

/// murmur: language-conditioned multi-robot navigation, from a terminal.
#[derive(Debug, Parser)]
#[command(name = "murmur", version, about)]
struct Cli {
    /// Extra plugin directory, searched first (repeatable; also $MURMUR_PLUGIN_PATH).
    #[arg(long = "plugin-path", global = true)]
    plugin_path: Vec<PathBuf>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Command robots in plain language: the TUI, or --script FILE headless.
    Console(commands::console::Args),
    /// List the plugins on the search path: name, kind, versions, path, or why refused.
    Plugins(commands::plugins::Args),
    /// Print sentence embeddings.
    Embed(commands::embed::Args),
    /// Train and score the latent-space probe (task vector -> goal).
    Probe(commands::probe::Args),
    /// Record random-driving transitions from a robot (simulated or real).
    Collect(commands::collect::Args),
    /// Train a policy offline from a dataset.
    Train(commands::train::Args),
    /// Evaluate a checkpoint on train/test tasks in simulation.
    Eval(commands::eval::Args),
    /// Benchmarks that print numbers.
    #[command(subcommand)]
    Bench(commands::bench::Bench),
    /// What the cache holds (embeddings, fitted pools, fine-tuned models) and pruning it.
    #[command(subcommand)]
    Cache(commands::cache::Cache),
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("murmur: error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> anyhow::Result<()> {
    let registry = || Registry::scan(&cli.plugin_path);
    match &cli.command {
        Command::Console(a) => commands::console::run(a, &registry()),
        Command::Plugins(a) => {
            commands::plugins::run(a, &registry(), &mut std::io::stdout().lock())
        }
        Command::Embed(a) => commands::embed::run(a, &registry()),
        Command::Probe(a) => commands::probe::run(a, &registry()),
        Command::Collect(a) => commands::collect::run(a, &registry()),
        Command::Train(a) => commands::train::run(a, &registry()),
        Command::Eval(a) => commands::eval::run(a, &registry()),
        Command::Bench(b) => commands::bench::run(b, &registry()),
        Command::Cache(c) => commands::cache::run(c),
    }
}
