//! Helpers the console's end-to-end tests share: the `murmur` binary, its plugins, and small
//! configs derived from configs/ci.toml.
#![allow(dead_code, clippy::unwrap_used)] // each test binary uses some; a panic is the report

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub const BIN: &str = env!("CARGO_BIN_EXE_murmur");

/// Sentences of no paraphrase file for the sense check's tests: "right" as an intensifier or
/// a discourse word, and as a direction; and unseen words, so that some are flagged.
pub const SENSE_SENTENCES: [&str; 6] = [
    "Agent, stop right at the middle of the lower wall",
    "Agent, right, off you trot to the upper left bit",
    "Agent, make for the corner that is top right",
    "Agent, all right, the north edge please",
    "Agent, trundle over to the north edge",
    "Agent, go to the upper left corner",
];

pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

pub fn require_plugins() {
    let dir = Path::new(BIN).parent().expect("binary dir");
    for lib in [
        "murmur_policy_model",
        "murmur_encoder",
        "murmur_objective_soft_q",
        "murmur_objective_mean_q",
    ] {
        let p = dir.join(format!("lib{lib}.so"));
        assert!(
            p.is_file(),
            "{} is missing: build the plugins first (cargo build -p murmur-policy-model -p murmur-encoder -p murmur-objective-soft-q -p murmur-objective-mean-q)",
            p.display()
        );
    }
}

pub fn murmur(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().expect("run murmur")
}

pub fn ok(args: &[&str]) -> String {
    let out = murmur(args);
    assert!(
        out.status.success(),
        "murmur {args:?} failed:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).to_string()
}

pub fn fails(args: &[&str]) -> String {
    let out = murmur(args);
    assert!(!out.status.success(), "murmur {args:?} should have failed");
    String::from_utf8_lossy(&out.stderr).to_string()
}

pub fn collect(dir: &Path, minutes: &str) -> PathBuf {
    let data = dir.join("data.csv");
    ok(&["collect", "--out", data.to_str().unwrap(), "--minutes", minutes, "--seed", "0"]);
    data
}

/// `text` with the first `key = ...` line set to `key = value` (the key must be there).
pub fn set(text: &str, key: &str, value: &str) -> String {
    let prefix = format!("{key} = ");
    let at = text.lines().position(|l| l.starts_with(&prefix)).unwrap_or_else(|| {
        panic!("configs/ci.toml has no `{key} = ` line");
    });
    let lines: Vec<String> = text
        .lines()
        .enumerate()
        .map(|(i, l)| if i == at { format!("{prefix}{value}") } else { l.to_string() })
        .collect();
    lines.join("\n") + "\n"
}

/// configs/ci.toml with `changes` applied, written into `dir/name`.
pub fn ci_config(dir: &Path, name: &str, changes: &[(&str, &str)]) -> PathBuf {
    let mut text = std::fs::read_to_string(repo().join("configs/ci.toml")).unwrap();
    for (k, v) in changes {
        text = set(&text, k, v);
    }
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// configs/ci.toml, shrunk for the mechanics tests (learning is not the point there).
pub fn tiny_config(dir: &Path, updates: u64) -> PathBuf {
    let updates = updates.to_string();
    ci_config(
        dir,
        "tiny.toml",
        &[
            ("hidden", "32"),
            ("size", "16"),
            ("updates", &updates),
            ("decay_until", "0"),
            ("checkpoint_every", "100"),
            ("eval_every", "0"),
            ("episodes", "2"),
            ("log_every", "10"),
        ],
    )
}

pub fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// `murmur console --checkpoint run --script <script> --json` plus `extra`: whether it
/// succeeded, its JSON report and its stderr.
pub fn console(run: &Path, script: &str, extra: &[&str]) -> (bool, serde_json::Value, String) {
    let file = run.with_extension("script.txt");
    std::fs::write(&file, script).unwrap();
    let mut args = vec!["console", "--checkpoint", s(run), "--script", s(&file), "--json"];
    args.extend_from_slice(extra);
    let out = murmur(args.as_slice());
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    let report = serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
        panic!("no JSON report ({e}):\n{}\n{stderr}", String::from_utf8_lossy(&out.stdout))
    });
    (out.status.success(), report, stderr)
}

/// Robot `i`'s (0-based) final distance to its understood goal in a console report.
pub fn final_distance(report: &serde_json::Value, i: usize) -> f64 {
    report["robots"][i]["distance"]
        .as_f64()
        .unwrap_or_else(|| panic!("robot {i} has no goal: {report}"))
}
