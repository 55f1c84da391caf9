//! `murmur plugins`: what is on the plugin search path, and why anything was refused.

use std::io::Write;

use serde::Serialize;

use murmur_policy_api::host::Registry;

/// Options of `murmur plugins`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

#[derive(Serialize)]
struct Row {
    path: String,
    ok: bool,
    name: Option<String>,
    kind: Option<String>,
    version: Option<String>,
    contract: Option<u32>,
    rustc: Option<String>,
    policy_api: Option<String>,
    description: Option<String>,
    error: Option<String>,
}

/// Print the registry; fails only on an output error.
pub fn run(args: &Args, registry: &Registry, out: &mut dyn Write) -> anyhow::Result<()> {
    let rows: Vec<Row> = registry.found().iter().map(row).collect();
    if args.json {
        writeln!(out, "{}", serde_json::to_string_pretty(&rows)?)?;
        return Ok(());
    }
    let dirs = registry.dirs().iter().map(|d| d.display().to_string()).collect::<Vec<_>>();
    writeln!(out, "plugin path: {}", dirs.join(":"))?;
    if rows.is_empty() {
        writeln!(out, "no plugin libraries found; build them with `cargo build --workspace` or set MURMUR_PLUGIN_PATH")?;
    }
    for r in &rows {
        if r.ok {
            writeln!(
                out,
                "  {:<14} {:<13} v{:<7} contract v{} policy-api {}  {}\n      {}",
                r.name.as_deref().unwrap_or(""),
                r.kind.as_deref().unwrap_or(""),
                r.version.as_deref().unwrap_or(""),
                r.contract.unwrap_or(0),
                r.policy_api.as_deref().unwrap_or(""),
                r.path,
                r.description.as_deref().unwrap_or(""),
            )?;
        } else {
            writeln!(out, "  REFUSED {}\n      {}", r.path, r.error.as_deref().unwrap_or(""))?;
        }
    }
    Ok(())
}

fn row(d: &murmur_policy_api::host::Discovered) -> Row {
    let path = d.path.display().to_string();
    match &d.result {
        Ok(lib) => {
            let i = lib.info();
            Row {
                path,
                ok: true,
                name: Some(i.name.clone()),
                kind: Some(i.kind_name()),
                version: Some(i.version.clone()),
                contract: Some(i.contract_version),
                rustc: Some(i.rustc_version.clone()),
                policy_api: Some(i.api_version.clone()),
                description: Some(i.description.clone()),
                error: None,
            }
        }
        Err(e) => Row {
            path,
            ok: false,
            name: None,
            kind: None,
            version: None,
            contract: None,
            rustc: None,
            policy_api: None,
            description: None,
            error: Some(e.to_string()),
        },
    }
}
