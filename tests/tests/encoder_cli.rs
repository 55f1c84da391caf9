//! `murmur embed`, `murmur probe` and `murmur bench encoder` as a user runs them (the real
//! binary, the real plugin and model; a private cache directory).
#![allow(clippy::unwrap_used)] // test helpers: a panic is the failure report

use std::path::PathBuf;
use std::process::{Command, Output};

fn murmur() -> PathBuf {
    let bin = murmur_e2e::plugin_dir().join("murmur");
    assert!(
        bin.is_file(),
        "{} is missing: `cargo build -p murmur-console -p murmur-encoder` first",
        bin.display()
    );
    bin
}

fn run(cache: &std::path::Path, args: &[&str]) -> Output {
    let model = murmur_console::embedding::default_model_dir();
    Command::new(murmur())
        .args(args)
        .env("MURMUR_CACHE", cache)
        .env("MURMUR_MODEL_DIR", model)
        .output()
        .unwrap()
}

#[test]
fn embed_prints_json_and_text() {
    let cache = tempfile::tempdir().unwrap();
    let out = run(cache.path(), &["embed", "--json", "Agent, go to the west edge", "hello"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let items = v.as_array().unwrap();
    assert_eq!(items.len(), 2);
    assert_eq!(items[0]["text"], "Agent, go to the west edge");
    let e = items[0]["embedding"].as_array().unwrap();
    assert_eq!(e.len(), 384);
    let norm: f64 = e.iter().map(|x| x.as_f64().unwrap().powi(2)).sum::<f64>().sqrt();
    assert!((norm - 1.0).abs() < 1e-4);
    let text = run(cache.path(), &["embed", "hello"]);
    let line = String::from_utf8(text.stdout).unwrap();
    let (t, values) = line.trim_end().split_once('\t').unwrap();
    assert_eq!(t, "hello");
    assert_eq!(values.split(' ').count(), 384);
    let bad = run(cache.path(), &["embed", "--model", "/nonexistent/model", "x"]);
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("/nonexistent/model"));
}

#[test]
fn probe_reports_scores_a_task_file_and_saves() {
    let cache = tempfile::tempdir().unwrap();
    let tsv = cache.path().join("mine.tsv");
    std::fs::write(
        &tsv,
        "Agent, head to the top left corner\t1.1\t-1.1\nAgent, go north\t1.1\t0\n",
    )
    .unwrap();
    let out = run(
        cache.path(),
        &["probe", "--json", "--seeds", "2", "--epochs", "60", "--tasks", tsv.to_str().unwrap()],
    );
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let r: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let splits = r["splits"].as_array().unwrap();
    assert_eq!(splits.len(), 3);
    assert_eq!(splits[0]["name"], "train");
    assert_eq!(splits[0]["per_task"].as_array().unwrap().len(), 396);
    assert_eq!(splits[1]["per_task"].as_array().unwrap().len(), 8);
    assert_eq!(splits[2]["per_task"].as_array().unwrap().len(), 2);
    assert_eq!(splits[0]["per_seed_mean_m"].as_array().unwrap().len(), 2);
    assert!(splits[0]["mean_m"].as_f64().unwrap() < 0.2, "{}", splits[0]["mean_m"]);
    let saved = PathBuf::from(r["saved"].as_str().unwrap());
    assert!(saved.starts_with(cache.path()) && saved.join("probe.json").is_file());
    let bad = run(cache.path(), &["probe", "--tasks", "/nonexistent.tsv", "--epochs", "1"]);
    assert!(String::from_utf8_lossy(&bad.stderr).contains("/nonexistent.tsv: cannot read"));
}

#[test]
fn bench_encoder_prints_numbers() {
    let cache = tempfile::tempdir().unwrap();
    let out = run(cache.path(), &["bench", "encoder", "--json", "--repeats", "1"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let n: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(n["batch_sentences"], 396);
    assert!(n["single_p50_ms"].as_f64().unwrap() > 0.0);
    assert!(n["batch_sentences_per_s"].as_f64().unwrap() > 0.0);
}
