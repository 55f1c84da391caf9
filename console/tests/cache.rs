//! `murmur cache list|prune` on a private cache filled by the real encoder: a cache hit
//! marks its entry used, prune removes the longest unused first and only what its rule
//! says, a dry run removes nothing, and a prune without a rule is refused.
#![allow(clippy::unwrap_used)] // test helpers: a panic is the failure report

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, SystemTime};

use murmur_language::embedding::{default_model_dir, CACHE_ENV, MODEL_DIR_ENV};

fn murmur(cache: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_murmur"))
        .args(args)
        .env(CACHE_ENV, cache)
        .env(MODEL_DIR_ENV, default_model_dir())
        .output()
        .unwrap()
}

fn json(out: &Output) -> serde_json::Value {
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "murmur failed: {err}");
    serde_json::from_slice(&out.stdout).unwrap()
}

fn age(dir: &Path, days: u64) {
    let then = SystemTime::now() - Duration::from_secs(days * 86_400);
    std::fs::File::open(dir).unwrap().set_modified(then).unwrap();
}

/// A fitted-part entry of `bytes` bytes.
fn fitted(cache: &Path, kind: &str, name: &str, bytes: usize, days: u64) -> PathBuf {
    let dir = cache.join(kind).join(name);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("weights"), vec![1u8; bytes]).unwrap();
    age(&dir, days);
    dir
}

#[test]
fn prune_removes_the_longest_unused_entries_that_its_rule_names() {
    let tmp = tempfile::tempdir().unwrap();
    let cache = tmp.path();
    let first = json(&murmur(cache, &["embed", "--json", "go to the north west corner"]));
    let emb: Vec<PathBuf> =
        std::fs::read_dir(cache.join("embeddings")).unwrap().map(|e| e.unwrap().path()).collect();
    assert_eq!(emb.len(), 1, "one encoder key");
    // A month unused, then a hit (the same sentence again): used today.
    age(&emb[0], 30);
    json(&murmur(cache, &["embed", "--json", "go to the north west corner"]));
    let pool = fitted(cache, "pools", "a1", 2_000, 10);
    let tuned = fitted(cache, "tuned", "b2", 5_000, 20);

    let list = json(&murmur(cache, &["cache", "list", "--json"]));
    let kinds: Vec<(String, u64)> = list["kinds"]
        .as_array()
        .unwrap()
        .iter()
        .map(|k| (k["kind"].as_str().unwrap().to_owned(), k["entries"].as_u64().unwrap()))
        .collect();
    assert_eq!(kinds, [("embeddings".into(), 1), ("pools".into(), 1), ("tuned".into(), 1)]);
    let order: Vec<&str> =
        list["entries"].as_array().unwrap().iter().map(|e| e["kind"].as_str().unwrap()).collect();
    assert_eq!(order, ["tuned", "pools", "embeddings"], "longest unused first");

    // Entries unused for 15 days: only the tuned model; a dry run keeps it.
    let dry =
        json(&murmur(cache, &["cache", "prune", "--older-than-days", "15", "--dry-run", "--json"]));
    assert_eq!(dry["removed"].as_array().unwrap().len(), 1);
    assert!(tuned.is_dir());
    let done = json(&murmur(cache, &["cache", "prune", "--older-than-days", "15", "--json"]));
    assert_eq!(done["removed_bytes"], 5_000);
    assert!(!tuned.exists() && pool.is_dir() && emb[0].is_dir());

    // A size budget that the pool alone breaks: the pool goes, the recent embeddings stay.
    let emb_bytes = list["kinds"][0]["bytes"].as_u64().unwrap();
    let budget = (emb_bytes + 1_000).to_string();
    json(&murmur(
        cache,
        &[
            "cache",
            "prune",
            "--max-size",
            &budget,
            "--kind",
            "pools",
            "--kind",
            "embeddings",
            "--json",
        ],
    ));
    assert!(!pool.exists() && emb[0].is_dir());
    // The embeddings still serve: the next embed is a hit and gives the same vector.
    let again = json(&murmur(cache, &["embed", "--json", "go to the north west corner"]));
    assert_eq!(again, first);
}

#[test]
fn prune_without_a_rule_or_with_a_bad_size_is_refused_and_removes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let kept = fitted(tmp.path(), "pools", "c3", 10, 100);
    let out = murmur(tmp.path(), &["cache", "prune"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("--older-than-days"), "{err}");
    let out = murmur(tmp.path(), &["cache", "prune", "--max-size", "5 parsecs"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("unknown unit"), "{err}");
    let out = murmur(tmp.path(), &["cache", "prune", "--older-than-days=-1"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("use 0 to 36525 days"), "{err}");
    let out = murmur(tmp.path(), &["cache", "prune", "--older-than-days", "1e300"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("out of range"), "{err}");
    assert!(kept.is_dir());
}
