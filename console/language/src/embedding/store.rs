//! The cache as a store that can be looked at and pruned: `embeddings/` (one directory per
//! encoder key), `pools/` and `tuned/` (one directory per fitted part) under the cache
//! root. Every entry is a directory whose modification time is its last use: a cache hit
//! sets it ([`mark_used`]), so pruning removes what has not been used longest. Nothing a
//! checkpoint needs lives here (a stage copies its pool into the checkpoint), so a pruned
//! entry only costs its refit or re-encoding.

use std::path::{Path, PathBuf};
use std::time::{Duration, SystemTime};

use serde::Serialize;

use super::paths::{EMBEDDINGS_DIR, POOLS_DIR, TUNED_DIR};

/// The kinds of entry, in the order they are listed.
pub const KINDS: [&str; 3] = [EMBEDDINGS_DIR, POOLS_DIR, TUNED_DIR];

/// One cache entry.
#[derive(Debug, Clone, Serialize)]
pub struct Entry {
    /// `embeddings`, `pools` or `tuned`.
    pub kind: &'static str,
    /// Its directory.
    pub path: PathBuf,
    /// Bytes of every file under it.
    pub bytes: u64,
    /// Seconds since its last use (modification time).
    pub idle_s: u64,
}

/// What to remove: entries idle longer than `older_than`, then the longest-idle ones
/// until what is left fits `max_bytes`.
#[derive(Debug, Clone, Copy, Default)]
pub struct PruneRule {
    /// Remove entries idle at least this long.
    pub older_than: Option<Duration>,
    /// Keep at most this many bytes in total (over the kinds pruned).
    pub max_bytes: Option<u64>,
}

/// Record a use of the entry `dir` (its modification time becomes now). Failure is
/// ignored: the mark only orders pruning.
pub fn mark_used(dir: &Path) {
    if let Ok(f) = std::fs::File::open(dir) {
        let _ = f.set_modified(SystemTime::now());
    }
}

/// Every entry of `kinds` under `root`, the longest idle first. Missing kind directories
/// are empty; temporary directories of fits under way (`*.tmp<pid>`) are not entries.
pub fn entries(root: &Path, kinds: &[&'static str]) -> std::io::Result<Vec<Entry>> {
    let now = SystemTime::now();
    let mut all = Vec::new();
    for &kind in kinds {
        let dir = root.join(kind);
        let listing = match std::fs::read_dir(&dir) {
            Ok(l) => l,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
            Err(e) => return Err(e),
        };
        for item in listing {
            let item = item?;
            let name = item.file_name().to_string_lossy().into_owned();
            if !item.file_type()?.is_dir() || is_temporary(&name) {
                continue;
            }
            // Gone meanwhile (another prune): not an entry any more.
            let Some(modified) = gone_is_none(item.metadata())? else { continue };
            let idle_s = now.duration_since(modified.modified()?).unwrap_or_default().as_secs();
            all.push(Entry { kind, path: item.path(), bytes: bytes_under(&item.path())?, idle_s });
        }
    }
    all.sort_by(|a, b| b.idle_s.cmp(&a.idle_s).then_with(|| a.path.cmp(&b.path)));
    Ok(all)
}

/// A fit or a removal under way (a hidden [`crate::files::temp_beside`] name), or a fit
/// under way in an older layout of the cache (`<key>.tmp<pid>`).
fn is_temporary(name: &str) -> bool {
    name.starts_with('.')
        || name.rsplit_once(".tmp").is_some_and(|(_, pid)| pid.parse::<u32>().is_ok())
}

/// `Ok(None)` for a file that vanished (a job's temporary file renamed into place, an entry
/// pruned meanwhile): the cache is in use while it is listed.
fn gone_is_none<T>(r: std::io::Result<T>) -> std::io::Result<Option<T>> {
    match r {
        Ok(v) => Ok(Some(v)),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(e),
    }
}

fn bytes_under(dir: &Path) -> std::io::Result<u64> {
    let Some(listing) = gone_is_none(std::fs::read_dir(dir))? else { return Ok(0) };
    let mut total = 0;
    for item in listing {
        let item = item?;
        total += match gone_is_none(item.metadata())? {
            Some(m) if m.is_dir() => bytes_under(&item.path())?,
            Some(m) => m.len(),
            None => 0,
        };
    }
    Ok(total)
}

/// The entries `rule` removes from `entries` (longest idle first, as [`entries`] lists).
pub fn selected<'a>(entries: &'a [Entry], rule: &PruneRule) -> Vec<&'a Entry> {
    let mut left: u64 = entries.iter().map(|e| e.bytes).sum();
    let mut out = Vec::new();
    for e in entries {
        let stale = rule.older_than.is_some_and(|d| e.idle_s >= d.as_secs());
        let over = rule.max_bytes.is_some_and(|m| left > m);
        if stale || over {
            left -= e.bytes;
            out.push(e);
        }
    }
    out
}

/// Remove the entry directory `dir`: renamed out of the way first (so no later lookup finds
/// half of it, and a removal cut short leaves a hidden name listings skip), then deleted.
pub fn remove_dir(dir: &Path) -> std::io::Result<()> {
    let aside = crate::files::temp_beside(dir);
    std::fs::rename(dir, &aside)?;
    std::fs::remove_dir_all(&aside)
}

/// `"1.5 GB"`-style size (powers of 1000, as `du --si`).
pub fn human_bytes(b: u64) -> String {
    const UNITS: [&str; 5] = ["B", "kB", "MB", "GB", "TB"];
    let mut v = b as f64;
    let mut u = 0;
    while v >= 1000.0 && u + 1 < UNITS.len() {
        v /= 1000.0;
        u += 1;
    }
    if u == 0 {
        format!("{b} B")
    } else {
        format!("{v:.1} {}", UNITS[u])
    }
}

/// Parse `"500M"`, `"2G"`, `"1.5GB"`, `"800k"` or plain bytes (powers of 1000).
pub fn parse_bytes(text: &str) -> Result<u64, String> {
    let t = text.trim();
    let split = t.find(|c: char| !(c.is_ascii_digit() || c == '.')).unwrap_or(t.len());
    let (num, unit) = t.split_at(split);
    let scale: f64 = match unit.trim().to_ascii_lowercase().trim_end_matches('b') {
        "" => 1.0,
        "k" => 1e3,
        "m" => 1e6,
        "g" => 1e9,
        "t" => 1e12,
        _ => return Err(format!("`{text}`: unknown unit `{unit}` (use k, M, G or T)")),
    };
    let n: f64 = num.parse().map_err(|_| format!("`{text}` is not a size such as 500M or 2G"))?;
    Ok((n * scale).round() as u64)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn entry(root: &Path, kind: &'static str, name: &str, bytes: usize, idle_s: u64) -> PathBuf {
        let dir = root.join(kind).join(name);
        std::fs::create_dir_all(dir.join("sub")).unwrap();
        std::fs::write(dir.join("sub/data"), vec![0u8; bytes]).unwrap();
        let then = SystemTime::now() - Duration::from_secs(idle_s);
        std::fs::File::open(&dir).unwrap().set_modified(then).unwrap();
        dir
    }

    #[test]
    fn lists_entries_longest_idle_first_with_their_sizes() {
        let root = tempfile::tempdir().unwrap();
        entry(root.path(), "embeddings", "a", 100, 10);
        entry(root.path(), "tuned", "b", 300, 1000);
        entry(root.path(), "pools", "c", 200, 100);
        // A fit under way and a file are not entries.
        entry(root.path(), "pools", "d.tmp4242", 50, 5000);
        std::fs::write(root.path().join("pools/stray"), b"x").unwrap();
        let all = entries(root.path(), &KINDS).unwrap();
        let names: Vec<_> = all.iter().map(|e| e.path.file_name().unwrap().to_owned()).collect();
        assert_eq!(names, ["b", "c", "a"]);
        assert_eq!(all.iter().map(|e| e.bytes).collect::<Vec<_>>(), [300, 200, 100]);
        assert!(all[0].idle_s >= 1000 && all[0].idle_s < 1100, "{}", all[0].idle_s);
        assert_eq!(entries(root.path(), &["tuned"]).unwrap().len(), 1);
        assert!(entries(&root.path().join("none"), &KINDS).unwrap().is_empty());
    }

    #[test]
    fn prune_takes_stale_entries_then_the_oldest_until_the_rest_fits() {
        let mk = |idle_s, bytes| Entry { kind: "pools", path: PathBuf::new(), bytes, idle_s };
        let all = [mk(900, 10), mk(500, 20), mk(100, 30), mk(5, 40)];
        let idle = |r: PruneRule| selected(&all, &r).iter().map(|e| e.idle_s).collect::<Vec<_>>();
        let age = Some(Duration::from_secs(400));
        assert_eq!(idle(PruneRule { older_than: age, max_bytes: None }), [900, 500]);
        assert_eq!(idle(PruneRule { older_than: None, max_bytes: Some(70) }), [900, 500]);
        assert_eq!(idle(PruneRule { older_than: None, max_bytes: Some(69) }), [900, 500, 100]);
        assert_eq!(idle(PruneRule { older_than: None, max_bytes: Some(100) }), Vec::<u64>::new());
        assert_eq!(idle(PruneRule { older_than: None, max_bytes: Some(0) }).len(), 4);
        assert!(idle(PruneRule::default()).is_empty());
    }

    #[test]
    fn remove_deletes_the_whole_entry_and_mark_used_makes_it_fresh() {
        let root = tempfile::tempdir().unwrap();
        let dir = entry(root.path(), "tuned", "old", 10, 10_000);
        mark_used(&dir);
        let all = entries(root.path(), &KINDS).unwrap();
        assert!(all[0].idle_s < 100, "{}", all[0].idle_s);
        remove_dir(&all[0].path).unwrap();
        assert!(!dir.exists());
        assert_eq!(std::fs::read_dir(root.path().join("tuned")).unwrap().count(), 0);
    }

    #[test]
    fn sizes_parse_and_print() {
        assert_eq!(parse_bytes("500M"), Ok(500_000_000));
        assert_eq!(parse_bytes("1.5GB"), Ok(1_500_000_000));
        assert_eq!(parse_bytes(" 800k "), Ok(800_000));
        assert_eq!(parse_bytes("123"), Ok(123));
        assert!(parse_bytes("5 parsecs").unwrap_err().contains("unknown unit"));
        assert!(parse_bytes("G").unwrap_err().contains("not a size"));
        assert_eq!(human_bytes(999), "999 B");
        assert_eq!(human_bytes(1_700_000_000), "1.7 GB");
    }
}
