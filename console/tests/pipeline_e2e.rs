//! The pipeline end to end through the `murmur` binary with the real plugins (graph-q, bert,
//! the objectives) and the real sentence encoder: collect -> train (configs/ci.toml) -> eval
//! gated on success; kill and resume; bad input leaves everything untouched.
//!
//! Needs the plugins built (`cargo build -p murmur-policy-model -p murmur-encoder
//! -p murmur-objective-soft-q -p murmur-objective-mean-q -p murmur-objective-max-q`) and the
//! MiniLM model that `scripts/setup` installs.
#![allow(clippy::unwrap_used)] // test helpers: a panic is the failure report

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

mod common;
use common::*;

fn records(run: &Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(run.join("metrics.jsonl"))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

/// Success rate and final distance on train tasks, 3 agents, 20 episodes (robot model).
fn score(run: &Path, extra: &[&str]) -> (f64, f64, String) {
    let mut args =
        vec!["eval", "--checkpoint", s(run), "--agents", "3", "--episodes", "20", "--json"];
    args.extend_from_slice(extra);
    let json = ok(&args);
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    let train = &v["splits"][0];
    assert_eq!(train["split"], "train");
    (train["success_rate"].as_f64().unwrap(), train["final_distance"].as_f64().unwrap(), json)
}

/// The learning gate. configs/ci.toml's 25,000 updates measure 96-100% success on train tasks
/// (3 agents, 50 episodes; docs/pipeline.md). The test trains the same config on a shorter
/// schedule, 15,000 updates with the rate decaying over them (95% on 20 episodes), to keep CI
/// within its time; the gate sits below that so a 20-episode score does not flake, and the
/// run must also beat the untrained network of the same config.
const MIN_SUCCESS: &str = "0.8";
/// Updates of the test's schedule (see [`MIN_SUCCESS`]).
const SHORT: &str = "15000";

#[test]
fn collect_train_eval_learns_the_ci_target() {
    require_plugins();
    let dir = tempfile::tempdir().unwrap();
    let data = collect(dir.path(), "20");
    let cfg = ci_config(dir.path(), "ci.toml", &[("updates", SHORT), ("decay_until", SHORT)]);
    let untrained_cfg =
        ci_config(dir.path(), "untrained.toml", &[("updates", "1"), ("decay_until", "0")]);
    let untrained = dir.path().join("untrained");
    ok(&[
        "train",
        "--config",
        s(&untrained_cfg),
        "--dataset",
        s(&data),
        "--out",
        s(&untrained),
        "--quiet",
    ]);

    let run = dir.path().join("run");
    let t0 = Instant::now();
    let out =
        ok(&["train", "--config", s(&cfg), "--dataset", s(&data), "--out", s(&run), "--quiet"]);
    eprintln!("train took {:.0} s:\n{out}", t0.elapsed().as_secs_f64());
    assert!(run.join("plots/loss.svg").is_file() && run.join("plots/success.svg").is_file());

    let plots = dir.path().join("plots");
    let (success, dist, json) = score(&run, &["--min-success", MIN_SUCCESS, "--plots", s(&plots)]);
    let (base_success, base_dist, _) = score(&untrained, &[]);
    eprintln!(
        "trained: success {success}, final distance {dist}; untrained: {base_success}, {base_dist}"
    );
    assert!(success > base_success && dist < 0.6 * base_dist, "no learning:\n{json}");
    assert!(plots.join("trajectories-train.svg").is_file());
    // The gate fails below the bar.
    let e =
        fails(&["eval", "--checkpoint", s(&untrained), "--episodes", "5", "--min-success", "0.99"]);
    assert!(e.contains("below --min-success"), "{e}");
    // The learned-model simulator and a task file work too (reported, not gated).
    let tsv = dir.path().join("mine.tsv");
    std::fs::write(&tsv, "Agent, go to the north west corner\t1.1\t-1.1\nAgent, drive to the south edge\t-1.1\t0\nAgent, head to the east edge\t0\t1.1\n").unwrap();
    let out = ok(&[
        "eval",
        "--checkpoint",
        s(&run),
        "--sim",
        "learned",
        "--tasks",
        s(&tsv),
        "--episodes",
        "5",
    ]);
    eprintln!("{out}");
    assert!(out.contains("mine"), "{out}");
    console_drives_the_fleet(dir.path(), &run);
}

/// The trained policy through the operator console (the session the TUI drives): the robots
/// reach their goals, simulated and over Zenoh (murmur-bridge's simulated Freyja robots on
/// real DDS, murmur-bridge between DDS and Zenoh, the console on a Zenoh session).
fn console_drives_the_fleet(dir: &Path, run: &Path) {
    // The plain policy's script (scripts/demo runs demo-language.txt on its stage policy):
    // three training sentences, distinct goals.
    let script = std::fs::read_to_string(repo().join("configs/console/demo.txt")).unwrap();
    let (success, r, err) = console(run, &script, &[]);
    assert!(success, "{err}\n{r}");
    for i in 0..3 {
        assert!(final_distance(&r, i) < 0.4, "simulated robot {} ended off its goal:\n{r}", i + 1);
    }
    // DDS domain and Zenoh port of this test (bridge/tests use domains 28-39 and 50-52, ports
    // 17628-17640 and 17650-17652;
    // tests/tests/collect_bridge.rs 40 and 17641).
    let bridge = Path::new(BIN).parent().unwrap().join("murmur-bridge");
    assert!(bridge.is_file(), "{} is missing: build the workspace first", bridge.display());
    let _sim = Proc::spawn(&bridge, &["sim", "--robots", "3", "--domain", "41"]);
    let cfg = dir.join("bridge.toml");
    let text = "[ros]\ndomain_id = 41\ndiscovery_interval = 0.2\n\n[zenoh]\nlisten = [\"tcp/127.0.0.1:17642\"]\n\n[status]\ninterval = 0.0\n";
    std::fs::write(&cfg, text).unwrap();
    let _relay = Proc::spawn(&bridge, &["run", "--config", s(&cfg)]);
    let zenoh = [
        "--fleet",
        "zenoh",
        "--connect",
        "tcp/127.0.0.1:17642",
        "--robots",
        "3",
        "--wait-robots",
        "30",
    ];
    let (success, r, err) = console(run, &script, &zenoh);
    assert!(success, "{err}\n{r}");
    let names: Vec<&str> =
        r["robots"].as_array().unwrap().iter().map(|x| x["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["robomaster_1", "robomaster_2", "robomaster_3"]);
    for i in 0..3 {
        assert!(final_distance(&r, i) < 0.5, "robot {} over Zenoh ended off its goal:\n{r}", i + 1);
    }
}

/// A child process killed on drop.
struct Proc(std::process::Child);

impl Proc {
    fn spawn(bin: &Path, args: &[&str]) -> Self {
        let child = Command::new(bin)
            .args(args)
            .stdin(std::process::Stdio::null())
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        Self(child)
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

#[test]
fn a_killed_run_resumes_to_the_same_result() {
    require_plugins();
    let dir = tempfile::tempdir().unwrap();
    let data = collect(dir.path(), "5");
    let cfg = tiny_config(dir.path(), 300);
    let straight = dir.path().join("straight");
    ok(&["train", "--config", s(&cfg), "--dataset", s(&data), "--out", s(&straight), "--quiet"]);

    let run = dir.path().join("killed");
    let mut child = Command::new(BIN)
        .args(["train", "--config", s(&cfg), "--dataset", s(&data), "--out", s(&run), "--quiet"])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(300);
    while !run.join("latest").exists() {
        assert!(Instant::now() < deadline, "no checkpoint within 300 s");
        assert!(child.try_wait().unwrap().is_none(), "training ended before it could be killed");
        std::thread::sleep(Duration::from_millis(20));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let before = records(&run);
    assert!(before.last().unwrap()["step"].as_u64().unwrap() < 300);
    // Without --resume the run directory is refused, untouched.
    let e = fails(&["train", "--config", s(&cfg), "--dataset", s(&data), "--out", s(&run)]);
    assert!(e.contains("--resume"), "{e}");
    ok(&[
        "train",
        "--config",
        s(&cfg),
        "--dataset",
        s(&data),
        "--out",
        s(&run),
        "--resume",
        "--quiet",
    ]);
    let after = records(&run);
    let steps: Vec<u64> = after
        .iter()
        .filter(|r| r["kind"] == "train")
        .map(|r| r["step"].as_u64().unwrap())
        .collect();
    assert_eq!(
        steps,
        (1..=30).map(|k| k * 10).collect::<Vec<_>>(),
        "one record per 10 updates, no repeats"
    );
    assert!(run.join("checkpoints/step-00000300/model.safetensors").is_file());
    // Deterministic on CPU: the resumed run ends exactly where the uninterrupted one does.
    let last = |r: &[serde_json::Value]| {
        r.iter().rev().find(|x| x["kind"] == "train").unwrap()["loss"].clone()
    };
    assert_eq!(last(&after), last(&records(&straight)));

    // Resuming the finished run again: its final checkpoint is not rewritten (a kill during
    // a rewrite would leave `latest` naming a removed one), no record is added twice, and
    // what a killed save left behind is cleaned.
    let final_ckpt = run.join("checkpoints/step-00000300/train.json");
    let written = std::fs::metadata(&final_ckpt).unwrap().modified().unwrap();
    let stale = run.join("checkpoints/.partial-step-00000200");
    std::fs::create_dir_all(&stale).unwrap();
    let resume = ["train", "--config", s(&cfg), "--dataset", s(&data), "--out", s(&run)];
    ok(&[&resume[..], &["--resume", "--quiet"]].concat());
    assert_eq!(records(&run), after, "the finished run's records are unchanged");
    assert_eq!(std::fs::metadata(&final_ckpt).unwrap().modified().unwrap(), written);
    assert!(!stale.exists(), "the stale partial save is removed");
}

#[test]
fn bad_input_is_refused_with_the_file_named_and_nothing_overwritten() {
    require_plugins();
    let dir = tempfile::tempdir().unwrap();
    let data = collect(dir.path(), "3");
    let cfg = tiny_config(dir.path(), 100);
    let text = std::fs::read_to_string(&cfg).unwrap();
    let run = dir.path().join("run");
    let train = |cfg: &Path, data: &Path| {
        fails(&["train", "--config", s(cfg), "--dataset", s(data), "--out", s(&run)])
    };

    let bad = dir.path().join("objective.toml");
    std::fs::write(&bad, text.replace("name = \"soft-q\"", "name = \"softest-q\"")).unwrap();
    let e = train(&bad, &data);
    assert!(e.contains("objective.toml") && e.contains("softest-q") && e.contains("mean-q"), "{e}");

    let bad = dir.path().join("key.toml");
    std::fs::write(&bad, text.replace("[schedule]\n", "[schedule]\nupdatez = 5\n")).unwrap();
    let e = train(&bad, &data);
    assert!(e.contains("key.toml") && e.contains("updatez"), "{e}");

    let corrupt = dir.path().join("corrupt.csv");
    let mut lines: Vec<String> =
        std::fs::read_to_string(&data).unwrap().lines().map(String::from).collect();
    lines[10] = "garbage".into();
    std::fs::write(&corrupt, lines.join("\n") + "\n").unwrap();
    let e = train(&cfg, &corrupt);
    assert!(e.contains("corrupt.csv") && e.contains("line 11"), "{e}");
    assert!(!run.exists(), "nothing was written for bad input");

    // A checkpoint of another model config is refused on resume, and the run is untouched.
    ok(&["train", "--config", s(&cfg), "--dataset", s(&data), "--out", s(&run), "--quiet"]);
    let metrics = std::fs::read(run.join("metrics.jsonl")).unwrap();
    let other = dir.path().join("other.toml");
    std::fs::write(&other, text.replace("hidden = 32", "hidden = 16")).unwrap();
    let e = fails(&[
        "train",
        "--config",
        s(&other),
        "--dataset",
        s(&data),
        "--out",
        s(&run),
        "--resume",
    ]);
    assert!(e.contains("[model]"), "{e}");
    assert_eq!(std::fs::read(run.join("metrics.jsonl")).unwrap(), metrics);
    // Loading its weights into a model of another shape is refused by the plugin.
    let ckpt = run.join("checkpoints/step-00000100");
    let state = ckpt.join("train.json");
    let st = std::fs::read_to_string(&state).unwrap();
    std::fs::write(&state, st.replace("hidden = 32", "hidden = 16")).unwrap();
    let e = fails(&["eval", "--checkpoint", s(&ckpt), "--episodes", "1"]);
    assert!(e.contains("step-00000100"), "{e}");
}

#[test]
fn a_representation_stage_is_fitted_saved_with_the_checkpoint_and_reused() {
    require_plugins();
    let dir = tempfile::tempdir().unwrap();
    let data = collect(dir.path(), "5");
    let tiny = std::fs::read_to_string(tiny_config(dir.path(), 100)).unwrap();
    let stage = "\n[tasks.representation]\noutput = \"goal\"\ndecoder = { lr = 3e-3, epochs = 20, seeds = 2 }\n";
    // The policy must be told the stage's width: a 384-wide model is refused, naming the key.
    let wrong = dir.path().join("wrong.toml");
    std::fs::write(&wrong, format!("{tiny}{stage}")).unwrap();
    let run = dir.path().join("run");
    let e = fails(&["train", "--config", s(&wrong), "--dataset", s(&data), "--out", s(&run)]);
    assert!(e.contains("task_dim") && e.contains("3"), "{e}");
    assert!(!run.exists());

    let cfg = dir.path().join("goal.toml");
    std::fs::write(&cfg, format!("{}{stage}", set(&tiny, "task_dim", "3"))).unwrap();
    ok(&["train", "--config", s(&cfg), "--dataset", s(&data), "--out", s(&run), "--quiet"]);
    let ckpt = run.join("checkpoints/step-00000100");
    let saved = ckpt.join("representation/representation.json");
    assert!(saved.is_file(), "the fitted stage is saved beside the checkpoint");
    assert!(ckpt.join("representation/decoder/probe.json").is_file());
    // Evaluation reuses it (a sentence of one's own goes through the same stage).
    let tsv = dir.path().join("mine.tsv");
    std::fs::write(&tsv, "Agent, please drive to the top right corner\t1.1\t1.1\n").unwrap();
    let out = ok(&[
        "eval",
        "--checkpoint",
        s(&run),
        "--tasks",
        s(&tsv),
        "--agents",
        "1",
        "--episodes",
        "1",
    ]);
    assert!(out.contains("mine"), "{out}");
    // What the stage adds per new sentence is measured on the checkpoint's own stage.
    let b = ok(&["bench", "representation", "--checkpoint", s(&run), "--repeats", "1", "--json"]);
    let v: serde_json::Value = serde_json::from_str(&b).unwrap();
    assert_eq!(v["sentences"], 20, "the 8 test tasks and every 33rd training task: {v}");
    assert_eq!(v["calls"], 20);
    for k in ["plain_p50_ms", "stage_encoder_p50_ms", "stage_apply_p50_ms"] {
        assert!(v[k].as_f64().unwrap() > 0.0, "{k}: {v}");
    }
    assert_eq!(v["added_target_ms"], 1.0);
    let e = fails(&["bench", "representation", "--checkpoint", s(&run), "--repeats", "0"]);
    assert!(e.contains("--repeats"), "{e}");
    // A stage that does not load is an error naming its file, not a silent refit.
    std::fs::write(&saved, "{ not json").unwrap();
    let e = fails(&["eval", "--checkpoint", s(&run), "--episodes", "1"]);
    assert!(e.contains("representation.json"), "{e}");
}
