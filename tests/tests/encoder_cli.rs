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
    let model = murmur_language::embedding::default_model_dir();
    Command::new(murmur())
        .args(args)
        .env("MURMUR_CACHE", cache)
        .env("MURMUR_MODEL_DIR", model)
        .output()
        .unwrap()
}

/// A two-sentence task file (`command<TAB>north<TAB>east`) in `dir`.
fn task_file(dir: &std::path::Path) -> PathBuf {
    let tsv = dir.join("mine.tsv");
    let lines = "Agent, head to the top left corner\t1.1\t-1.1\nAgent, go north\t1.1\t0\n";
    std::fs::write(&tsv, lines).unwrap();
    tsv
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
    let tsv = task_file(cache.path());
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
fn probe_validates_on_four_families_and_calibrates_its_flag() {
    let cache = tempfile::tempdir().unwrap();
    let tsv = task_file(cache.path());
    let args = [
        "probe",
        "--json",
        "--no-save",
        "--seeds",
        "2",
        "--epochs",
        "10",
        "--validate",
        "--lrs",
        "1e-3,3e-3",
        "--cross-folds",
        "2",
        "--word-folds",
        "3",
        "--calibrate",
        "--calibrate-folds",
        "2",
        "--tasks",
    ];
    let out = run(cache.path(), &[&args[..], &[tsv.to_str().unwrap()]].concat());
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let r: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let v = &r["validation"];
    // 11 templates, 25 locations (a phrase with its reorderings), 2 cross folds, the 16
    // location words in 3 folds.
    assert_eq!(v["folds"].as_array().unwrap().len(), 11 + 25 + 2 + 3);
    let fams: Vec<&str> =
        v["best_per_family"].as_array().unwrap().iter().map(|f| f[0].as_str().unwrap()).collect();
    assert_eq!(fams, ["template", "location", "cross", "word"]);
    assert_eq!(v["curves"].as_array().unwrap().len(), 2, "one curve per lr");
    // The run trains with what validation chose.
    assert_eq!(r["lr"], v["best_lr"]);
    assert_eq!(r["epochs"], v["best_epochs"]);
    let best = v["best_val_m"].as_f64().unwrap();
    let mean: f64 = v["best_per_family"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f[1].as_f64().unwrap())
        .sum::<f64>()
        / 4.0;
    assert!((best - mean).abs() < 1e-9, "the score is the mean over families: {best} vs {mean}");
    // Per fold, in fold order; a family's score is the mean of its folds' (the last 3: words).
    let per_fold = v["best_per_fold"].as_array().unwrap();
    let names: Vec<&serde_json::Value> = per_fold.iter().map(|f| &f[0]).collect();
    assert_eq!(names, v["folds"].as_array().unwrap().iter().collect::<Vec<_>>());
    let words: f64 = per_fold[38..].iter().map(|f| f[1].as_f64().unwrap()).sum::<f64>() / 3.0;
    let word_family = v["best_per_family"][3][1].as_f64().unwrap();
    assert!((words - word_family).abs() < 1e-9, "{words} vs {word_family}");
    assert!(per_fold[38][0].as_str().unwrap().starts_with("word \""), "{}", per_fold[38][0]);
    // Calibration: every held-out sentence of the merged folds (2 + 2 families' folds hold
    // out each training task once; the cross folds hold out their crossings; the word folds
    // each task at least once, a task with words in two groups twice) is counted.
    let c = &r["calibration"]["validation"];
    let counted = c["bad"].as_u64().unwrap() + c["good"].as_u64().unwrap();
    assert!(counted > 3 * 396 && counted < 6 * 396, "{c}");
    assert!(r["calibration"]["threshold_m"].as_f64().unwrap() > 0.0);
    let flags = r["flags"].as_array().unwrap();
    let total =
        |i: usize| flags[i][1]["bad"].as_u64().unwrap() + flags[i][1]["good"].as_u64().unwrap();
    assert_eq!((total(0), total(1)), (8, 2), "test tasks and the file");
    let bad = run(cache.path(), &["probe", "--validate", "--cross-folds", "1", "--epochs", "1"]);
    let e = String::from_utf8_lossy(&bad.stderr);
    assert!(!bad.status.success() && e.contains("--cross-folds 1"), "{e}");
    // Two word folds: one holds "corner" and "edge", so every sentence.
    let bad = run(cache.path(), &["probe", "--validate", "--word-folds", "2", "--epochs", "1"]);
    let e = String::from_utf8_lossy(&bad.stderr);
    assert!(!bad.status.success() && e.contains("holds out every training sentence"), "{e}");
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
