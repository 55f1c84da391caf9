//! Dataset files, collection and the learned transition model, without plugins.
#![allow(clippy::unwrap_used)] // test helpers: a panic is the failure report

use std::io::Write;

use murmur_console::collect::{drive, CollectLink, DriveOptions, LinkState, SimLink};
use murmur_dataset::{load, DatasetError, DatasetWriter, Meta, Session};
use murmur_pipeline::evaluation::LinearDynamics;
use murmur_robot_model::RobotConfig;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn session(seed: u64) -> Session {
    Session { source: "sim".into(), started_unix_s: 0, seed, robot: serde_json::json!({}) }
}

fn collect(path: &std::path::Path, steps: usize, seed: u64) -> usize {
    let mut link = SimLink::new(RobotConfig::default(), seed).unwrap();
    let meta = Meta::current(1.0, 3.8);
    let mut w = if path.exists() {
        DatasetWriter::append(path, &meta, &session(seed)).unwrap().0
    } else {
        DatasetWriter::create(path, &meta, &session(seed)).unwrap()
    };
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    drive(&mut link, &mut w, DriveOptions { steps, rate_hz: 1.0 }, &mut rng, &mut |_| {}).unwrap();
    w.finish().unwrap()
}

#[test]
fn collection_records_chained_transitions_fast_and_appends() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("d.csv");
    let t0 = std::time::Instant::now();
    assert_eq!(collect(&path, 1200, 3), 1200);
    assert!(t0.elapsed().as_secs_f64() < 5.0, "20 simulated minutes took {:?}", t0.elapsed());
    let d = load(&path).unwrap();
    assert_eq!(d.rows.len(), 1200);
    assert!(d.warnings.is_empty());
    for w in d.rows.windows(2) {
        assert_eq!(w[0].next, w[1].s, "s' of one row is s of the next");
    }
    let mut counts = [0usize; 9];
    d.rows.iter().for_each(|r| counts[r.a as usize] += 1);
    assert!(counts.iter().all(|c| (90..=180).contains(c)), "actions are uniform: {counts:?}");
    // The robot moved and stayed in the arena.
    let far = d.rows.iter().map(|r| r.next[0].abs().max(r.next[1].abs())).fold(0.0, f64::max);
    assert!(far > 0.8 && far <= 1.9, "{far}");
    assert_eq!(collect(&path, 60, 4), 1260);
    let d2 = load(&path).unwrap();
    assert_eq!(d2.rows.len(), 1260);
    assert_eq!(d2.sessions.len(), 2);
    assert_ne!(d.hash, d2.hash);
}

#[test]
fn truncated_tail_is_ignored_with_a_warning_and_cut_on_append() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("d.csv");
    collect(&path, 20, 1);
    let whole = load(&path).unwrap();
    let mut f = std::fs::OpenOptions::new().append(true).open(&path).unwrap();
    f.write_all(b"20.000,0.1,0.2").unwrap();
    drop(f);
    let d = load(&path).unwrap();
    assert_eq!(d.rows.len(), 20);
    assert_eq!(d.hash, whole.hash, "the hash covers complete lines only");
    assert!(
        d.warnings[0].contains("line 25") && d.warnings[0].contains("incomplete"),
        "{:?}",
        d.warnings
    );
    collect(&path, 5, 2);
    let d = load(&path).unwrap();
    assert_eq!(d.rows.len(), 25);
    assert!(d.warnings.is_empty());
}

#[test]
fn corrupt_files_are_refused_naming_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("d.csv");
    collect(&path, 10, 1);
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines: Vec<&str> = text.lines().collect();
    lines[6] = "3.000,0.1,zz,0,0,1,0,0,0,0";
    std::fs::write(&path, lines.join("\n") + "\n").unwrap();
    let e = load(&path).unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, DatasetError::Line { line: 7, .. }), "{msg}");
    assert!(msg.contains("d.csv") && msg.contains("line 7") && msg.contains("p_east"), "{msg}");

    let other = dir.path().join("other.csv");
    std::fs::write(&other, "a,b,c\n1,2,3\n").unwrap();
    let msg = load(&other).unwrap_err().to_string();
    assert!(msg.contains("other.csv") && msg.contains("not a murmur dataset"), "{msg}");
    let empty = dir.path().join("empty.csv");
    std::fs::write(&empty, "").unwrap();
    assert!(load(&empty).unwrap_err().to_string().contains("empty.csv"));
}

#[test]
fn create_refuses_to_overwrite_and_append_refuses_other_settings() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("d.csv");
    collect(&path, 3, 1);
    let before = std::fs::read(&path).unwrap();
    let e = DatasetWriter::create(&path, &Meta::current(1.0, 3.8), &session(0)).unwrap_err();
    assert!(matches!(e, DatasetError::Exists { .. }), "{e}");
    let e = DatasetWriter::append(&path, &Meta::current(2.0, 3.8), &session(0)).unwrap_err();
    assert!(e.to_string().contains("Hz"), "{e}");
    assert_eq!(std::fs::read(&path).unwrap(), before, "nothing was changed");
}

/// A link whose safety layer refuses every command: what was executed is "stop".
struct Refusing(SimLink);

impl CollectLink for Refusing {
    fn source(&self) -> String {
        "refusing".into()
    }
    fn describe(&self) -> serde_json::Value {
        serde_json::Value::Null
    }
    fn state(&mut self) -> anyhow::Result<LinkState> {
        self.0.state()
    }
    fn send(&mut self, _v: [f64; 2]) -> anyhow::Result<[f64; 2]> {
        self.0.send([0.0, 0.0])
    }
    fn wait(&mut self, s: f64) -> anyhow::Result<()> {
        self.0.wait(s)
    }
    fn stop(&mut self) -> anyhow::Result<()> {
        self.0.stop()
    }
}

#[test]
fn the_executed_action_is_recorded() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("d.csv");
    let mut link = Refusing(SimLink::new(RobotConfig::default(), 0).unwrap());
    let mut w = DatasetWriter::create(&path, &Meta::current(1.0, 3.8), &session(0)).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    drive(&mut link, &mut w, DriveOptions { steps: 30, rate_hz: 1.0 }, &mut rng, &mut |_| {})
        .unwrap();
    w.finish().unwrap();
    assert!(load(&path).unwrap().rows.iter().all(|r| r.a == 0));
}

#[test]
fn learned_transition_model_predicts_held_out_transitions() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("d.csv");
    collect(&path, 1500, 9);
    let rows = load(&path).unwrap().rows;
    let (fit, held) = rows.split_at(1200);
    let cfg = RobotConfig::default();
    let m = LinearDynamics::fit(fit, cfg.arena.half() - cfg.radius).unwrap();
    let e = m.rmse(held);
    // Baseline: "nothing moves" (s' = s).
    let still: f64 =
        (held.iter().map(|t| (t.next[0] - t.s[0]).powi(2)).sum::<f64>() / held.len() as f64).sqrt();
    assert!(e[0] < 0.03 && e[1] < 0.03, "position RMSE {e:?}");
    assert!(e[2] < 0.05 && e[3] < 0.05, "velocity RMSE {e:?}");
    assert!(e[0] < still / 5.0, "{} vs baseline {still}", e[0]);
    // The fence holds: driving north from the edge stays inside.
    let p = m.predict([1.6, 0.0, 0.3, 0.0], 1);
    assert!(p[0] <= m.limit + 1e-12 && p[2] == 0.0, "{p:?}");
}
