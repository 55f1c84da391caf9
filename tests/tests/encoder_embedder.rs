//! Embedder end to end: the real `bert` plugin found through the registry, the real
//! model, and the on-disk cache (identical vectors back, keyed by model and representation,
//! corrupt files only warned about).
#![allow(clippy::unwrap_used)] // test helpers: a panic is the failure report

use std::path::{Path, PathBuf};

use murmur_language::embedding::{default_model_dir, resolve_model_dir, Embedder, EmbedderOptions};
use murmur_policy_api::host::Registry;

fn registry() -> Registry {
    let dir = murmur_e2e::plugin_dir();
    assert!(
        dir.join("libmurmur_encoder.so").is_file(),
        "{}/libmurmur_encoder.so is missing: `cargo build -p murmur-encoder` first",
        dir.display()
    );
    Registry::scan(&[dir])
}

fn model() -> PathBuf {
    let d = default_model_dir();
    assert!(
        d.join("model.safetensors").is_file(),
        "no model at {}: run `scripts/setup`",
        d.display()
    );
    d
}

fn open(cache: &Path, model_dir: &Path, encoder_config: &str) -> Embedder {
    let opts = EmbedderOptions {
        model_dir: Some(model_dir.to_path_buf()),
        cache_dir: Some(cache.to_path_buf()),
        encoder_config: encoder_config.into(),
        ..Default::default()
    };
    Embedder::open_with(&registry(), &opts).unwrap()
}

const TEXTS: [&str; 3] = ["Agent, go to the west edge", "Agent, reach the SW corner", ""];

#[test]
fn the_cache_returns_identical_vectors_across_instances() {
    let cache = tempfile::tempdir().unwrap();
    let mut a = open(cache.path(), &model(), "");
    assert_eq!(a.dim(), 384);
    assert_eq!(a.model_id().len(), 64);
    let first = a.embed(&TEXTS).unwrap();
    assert_eq!(a.stats().misses, 3);
    // Repeats in one call are encoded once.
    let again = a.embed(&[TEXTS[0], TEXTS[0]]).unwrap();
    assert_eq!(again[0], first[0]);
    drop(a);
    let mut b = open(cache.path(), &model(), "");
    let second = b.embed(&TEXTS).unwrap();
    assert_eq!(second, first, "bit-identical from disk");
    assert_eq!((b.stats().hits, b.stats().misses), (3, 0));
    assert!(b.take_warnings().is_empty());
    // The cache really is in front of the encoder: what it holds is what comes back.
    let fresh = b.encode_uncached(&TEXTS).unwrap();
    for (x, y) in fresh.iter().zip(&first) {
        let dot: f32 = x.iter().zip(y).map(|(a, b)| a * b).sum();
        assert!(dot > 0.99999);
    }
}

#[test]
fn a_corrupt_cache_file_is_a_warning_and_re_encoded() {
    let cache = tempfile::tempdir().unwrap();
    let first = open(cache.path(), &model(), "").embed(&TEXTS).unwrap();
    let files: Vec<PathBuf> = walk(cache.path())
        .into_iter()
        .filter(|p| p.extension().is_some_and(|e| e == "emb"))
        .collect();
    assert_eq!(files.len(), 3);
    for f in &files {
        let mut b = std::fs::read(f).unwrap();
        let n = b.len();
        b[n - 20] ^= 0xff;
        std::fs::write(f, b).unwrap();
    }
    let mut e = open(cache.path(), &model(), "");
    let again = e.embed(&TEXTS).unwrap();
    let w = e.take_warnings();
    assert_eq!(w.len(), 3, "{w:?}");
    assert!(w.iter().all(|m| m.contains("corrupt") && m.contains(".emb")), "{w:?}");
    assert_eq!(e.stats().misses, 3);
    for (x, y) in again.iter().zip(&first) {
        let dot: f32 = x.iter().zip(y).map(|(a, b)| a * b).sum();
        assert!(dot > 0.99999);
    }
    // Rewritten: the next instance reads them cleanly.
    let mut f = open(cache.path(), &model(), "");
    f.embed(&TEXTS).unwrap();
    assert_eq!(f.stats().hits, 3);
    assert!(f.take_warnings().is_empty());
}

#[test]
fn the_cache_is_keyed_by_model_and_representation() {
    let cache = tempfile::tempdir().unwrap();
    let mean = open(cache.path(), &model(), "").embed(&TEXTS[..1]).unwrap();
    // Same model, CLS pooling: another key, so nothing is read from the mean-pooled entries.
    let mut cls = open(cache.path(), &model(), "pooling = \"cls\"");
    let v = cls.embed(&TEXTS[..1]).unwrap();
    assert_eq!(cls.stats().misses, 1);
    assert_ne!(v, mean);
    // Another model: the same weights with a different max_seq_length in its config.
    let other = tempfile::tempdir().unwrap();
    for e in std::fs::read_dir(model()).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_owned();
        if name != "sentence_bert_config.json" && name != ".murmur-model-id.json" {
            std::os::unix::fs::symlink(&p, other.path().join(name)).unwrap();
        }
    }
    std::fs::write(other.path().join("sentence_bert_config.json"), "{\"max_seq_length\": 128}")
        .unwrap();
    let base_id = open(cache.path(), &model(), "").model_id().to_string();
    let mut o = open(cache.path(), other.path(), "");
    assert_ne!(o.model_id(), base_id);
    o.embed(&TEXTS[..1]).unwrap();
    assert_eq!(o.stats().misses, 1);
}

#[test]
fn a_missing_model_directory_is_named() {
    let e = resolve_model_dir(Some(Path::new("/nonexistent/minilm"))).unwrap_err().to_string();
    assert!(e.contains("/nonexistent/minilm") && e.contains("no such directory"), "{e}");
    let opts =
        EmbedderOptions { model_dir: Some("/nonexistent/minilm".into()), ..Default::default() };
    let e = Embedder::open_with(&registry(), &opts).unwrap_err().to_string();
    assert!(e.contains("/nonexistent/minilm"), "{e}");
    let opts = EmbedderOptions { plugin: Some("no-such-encoder".into()), ..Default::default() };
    let e = Embedder::open_with(&registry(), &opts).unwrap_err().to_string();
    assert!(e.contains("no-such-encoder") && e.contains("murmur plugins"), "{e}");
}

fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            out.extend(walk(&p));
        } else {
            out.push(p);
        }
    }
    out
}
