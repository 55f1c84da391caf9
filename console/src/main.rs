//! `murmur`: command a team of ground robots in plain language.

use std::path::PathBuf;

use clap::{Parser, Subcommand};
use murmur_console::commands;
use murmur_console::plugins::Registry;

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
    /// List the plugins on the search path: name, kind, versions, path, or why refused.
    Plugins(commands::plugins::Args),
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
        Command::Plugins(a) => commands::plugins::run(a, &registry(), &mut std::io::stdout().lock()),
    }
}
