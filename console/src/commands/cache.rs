//! `murmur cache`: what the cache holds (`list`) and removing what has gone unused longest
//! (`prune`): sentence embeddings, fitted attention pools and fine-tuned models. A probe
//! benchmark with fine-tuning writes ~90 MB per fold, so the cache grows without bound
//! unless someone prunes it; everything in it can be computed again.

use murmur_bridge::numbers;
use std::io::Write;
use std::path::PathBuf;
use std::time::Duration;

use serde::Serialize;

use super::print_report;
use murmur_language::embedding::cache_root;
use murmur_language::embedding::store::{self, Entry, PruneRule, KINDS};

/// Which cache action.
#[derive(Debug, clap::Subcommand)]
pub enum Cache {
    /// Entries and sizes per kind (`--entries`: every entry, longest unused first).
    List(ListArgs),
    /// Remove entries unused for --older-than-days, then the longest unused until the rest
    /// fits --max-size.
    Prune(PruneArgs),
}

/// What part of which cache.
#[derive(Debug, clap::Args)]
pub struct Scope {
    /// Cache root (default: $MURMUR_CACHE, else ~/.cache/murmur).
    #[arg(long, value_name = "DIR")]
    pub root: Option<PathBuf>,
    /// Only this kind (repeatable; default all).
    #[arg(long = "kind", value_name = "KIND", value_parser = KINDS)]
    pub kinds: Vec<String>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// Options of `murmur cache list`.
#[derive(Debug, clap::Args)]
pub struct ListArgs {
    #[command(flatten)]
    pub scope: Scope,
    /// Also print every entry.
    #[arg(long)]
    pub entries: bool,
}

/// Options of `murmur cache prune`.
#[derive(Debug, clap::Args)]
pub struct PruneArgs {
    #[command(flatten)]
    pub scope: Scope,
    /// Remove entries not used for this many days.
    #[arg(long, value_name = "DAYS", value_parser = numbers::days)]
    pub older_than_days: Option<f64>,
    /// Keep at most this much in total, e.g. 2G or 500M (powers of 1000).
    #[arg(long, value_name = "SIZE", value_parser = store::parse_bytes)]
    pub max_size: Option<u64>,
    /// Print what would be removed; remove nothing.
    #[arg(long)]
    pub dry_run: bool,
}

/// Totals of one kind.
#[derive(Debug, Serialize)]
struct KindTotal {
    kind: &'static str,
    entries: usize,
    bytes: u64,
}

#[derive(Debug, Serialize)]
struct Listing {
    root: PathBuf,
    kinds: Vec<KindTotal>,
    bytes: u64,
    entries: Vec<Entry>,
}

#[derive(Debug, Serialize)]
struct Pruned {
    root: PathBuf,
    dry_run: bool,
    removed: Vec<Entry>,
    removed_bytes: u64,
    kept_entries: usize,
    kept_bytes: u64,
}

/// Run the chosen action.
pub fn run(cmd: &Cache) -> anyhow::Result<()> {
    match cmd {
        Cache::List(a) => list(a),
        Cache::Prune(a) => prune(a),
    }
}

impl Scope {
    fn root(&self) -> PathBuf {
        self.root.clone().unwrap_or_else(cache_root)
    }

    fn kinds(&self) -> Vec<&'static str> {
        KINDS
            .into_iter()
            .filter(|k| self.kinds.is_empty() || self.kinds.iter().any(|s| s == k))
            .collect()
    }

    fn entries(&self) -> anyhow::Result<Vec<Entry>> {
        let root = self.root();
        store::entries(&root, &self.kinds())
            .map_err(|e| anyhow::anyhow!("cannot read the cache {}: {e}", root.display()))
    }
}

fn list(a: &ListArgs) -> anyhow::Result<()> {
    let entries = a.scope.entries()?;
    let kinds = a
        .scope
        .kinds()
        .into_iter()
        .map(|kind| {
            let of: Vec<&Entry> = entries.iter().filter(|e| e.kind == kind).collect();
            KindTotal { kind, entries: of.len(), bytes: of.iter().map(|e| e.bytes).sum() }
        })
        .collect();
    let bytes = entries.iter().map(|e| e.bytes).sum();
    let shown = if a.entries || a.scope.json { entries } else { Vec::new() };
    let report = Listing { root: a.scope.root(), kinds, bytes, entries: shown };
    print_report(a.scope.json, &report, |out, r| {
        writeln!(out, "cache {}", r.root.display())?;
        for k in &r.kinds {
            writeln!(
                out,
                "  {:<11} {:>5} entries  {:>9}",
                k.kind,
                k.entries,
                store::human_bytes(k.bytes)
            )?;
        }
        writeln!(
            out,
            "  {:<11} {:>5} entries  {:>9}",
            "total",
            r.kinds.iter().map(|k| k.entries).sum::<usize>(),
            store::human_bytes(r.bytes)
        )?;
        r.entries.iter().try_for_each(|e| entry_line(out, e))
    })
}

fn entry_line(out: &mut impl Write, e: &Entry) -> std::io::Result<()> {
    let days = e.idle_s as f64 / 86_400.0;
    writeln!(
        out,
        "  {:<11} {:>9}  unused {days:>6.1} d  {}",
        e.kind,
        store::human_bytes(e.bytes),
        e.path.display()
    )
}

fn prune(a: &PruneArgs) -> anyhow::Result<()> {
    // The argument parser bounds the days (`numbers::days`), so the duration cannot overflow.
    let older_than = a.older_than_days.map(|d| Duration::from_secs_f64(d * 86_400.0));
    let rule = PruneRule { older_than, max_bytes: a.max_size };
    anyhow::ensure!(
        rule.older_than.is_some() || rule.max_bytes.is_some(),
        "say what to prune: --older-than-days DAYS and/or --max-size SIZE (see `murmur cache list`)"
    );
    let entries = a.scope.entries()?;
    let mut removed = Vec::new();
    let mut failed = Vec::new();
    for e in store::selected(&entries, &rule) {
        match if a.dry_run { Ok(()) } else { store::remove_dir(&e.path) } {
            Ok(()) => removed.push(e.clone()),
            Err(err) => failed.push(format!("{}: {err}", e.path.display())),
        }
    }
    let removed_bytes = removed.iter().map(|e| e.bytes).sum();
    let total: u64 = entries.iter().map(|e| e.bytes).sum();
    let report = Pruned {
        root: a.scope.root(),
        dry_run: a.dry_run,
        kept_entries: entries.len() - removed.len(),
        kept_bytes: total - removed_bytes,
        removed,
        removed_bytes,
    };
    print_report(a.scope.json, &report, |out, r| {
        let verb = if r.dry_run { "would remove" } else { "removed" };
        r.removed.iter().try_for_each(|e| entry_line(out, e))?;
        writeln!(
            out,
            "{verb} {} entries ({}) from {}; {} entries ({}) kept",
            r.removed.len(),
            store::human_bytes(r.removed_bytes),
            r.root.display(),
            r.kept_entries,
            store::human_bytes(r.kept_bytes)
        )
    })?;
    anyhow::ensure!(
        failed.is_empty(),
        "could not remove {} entries:\n  {}",
        failed.len(),
        failed.join("\n  ")
    );
    Ok(())
}
