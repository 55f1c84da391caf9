//! Training configs: the shipped ones parse, bad ones are refused naming the file and problem.
#![allow(clippy::unwrap_used)] // test helpers: a panic is the failure report

use std::path::{Path, PathBuf};

use murmur_pipeline::training::TrainConfig;

fn shipped(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs").join(name)
}

#[test]
fn shipped_configs_parse_with_paths_relative_to_the_file() {
    let ci = TrainConfig::load(&shipped("ci.toml")).unwrap();
    assert_eq!(ci.objective.name, "soft-q");
    assert_eq!(ci.model["task_dim"].as_integer(), Some(384));
    assert!(ci.data.dataset.ends_with("configs/../data/sim-20min.csv"), "{:?}", ci.data.dataset);
    let paper = TrainConfig::load(&shipped("paper.toml")).unwrap();
    assert_eq!(paper.batch.size, 256);
    assert_eq!(paper.batch.agents, 5);
    assert_eq!(paper.model["hidden"].as_integer(), Some(1024));
    assert_eq!(paper.model["polyak"].as_float(), Some(0.0005));
    // The model table goes to the plugin verbatim.
    assert!(paper.model_toml().unwrap().contains("hidden = 1024"));
    // ci-language.toml is ci.toml plus the representation stage, with the policy told its width.
    let lang = TrainConfig::load(&shipped("ci-language.toml")).unwrap();
    let rep = lang.tasks.representation.as_ref().expect("a representation stage");
    assert_eq!(rep.output, murmur_language::representation::Output::Goal);
    assert_eq!(lang.model["task_dim"].as_integer(), Some(3));
    // ... and goals drawn anywhere in the arena for half the agents.
    let mut batch = lang.batch.clone();
    let random = batch.random_goals.take().expect("random goals");
    assert_eq!((random.share, random.margin), (0.5, 0.3));
    assert_eq!((batch, lang.objective.clone()), (ci.batch, ci.objective));
    assert_eq!(lang.model["gamma"], ci.model["gamma"], "the same discount as ci.toml");
}

#[test]
fn unknown_keys_and_bad_values_name_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(shipped("ci.toml")).unwrap();
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, text.replace("[batch]\n", "[batch]\nsizes = 3\n")).unwrap();
    let e = TrainConfig::load(&bad).unwrap_err().to_string();
    assert!(e.contains("bad.toml") && e.contains("sizes"), "{e}");
    std::fs::write(&bad, text.replace("updates = 25000", "updates = 0")).unwrap();
    let e = TrainConfig::load(&bad).unwrap_err().to_string();
    assert!(e.contains("bad.toml") && e.contains("updates"), "{e}");
    // Sizes past what fits in memory, and penalties that are no number, are refused by key
    // before anything is allocated.
    for (from, to, key) in [
        ("size = 64", "size = 1000000000000", "[batch] size"),
        ("agents = 3\n# Centre", "agents = 1000000\n# Centre", "[batch] agents"),
        ("collision_penalty = 1.0", "collision_penalty = nan", "collision_penalty"),
        ("steps = 50", "steps = 1000000000", "[eval]"),
    ] {
        assert!(text.contains(from), "{from}");
        std::fs::write(&bad, text.replacen(from, to, 1)).unwrap();
        let e = TrainConfig::load(&bad).unwrap_err().to_string();
        assert!(e.contains(key) && e.contains(" to "), "{to}: {e}");
    }
    let e = TrainConfig::load(&dir.path().join("missing.toml")).unwrap_err().to_string();
    assert!(e.contains("missing.toml"), "{e}");
}

#[test]
fn resume_conflicts_name_the_section() {
    let a = TrainConfig::load(&shipped("ci.toml")).unwrap();
    let mut b = a.clone();
    b.schedule.updates += 1000;
    assert_eq!(a.resume_conflict(&b), None, "training longer is allowed");
    b.model.insert("hidden".into(), toml::Value::Integer(64));
    let why = a.resume_conflict(&b).unwrap();
    assert!(why.contains("[model]"), "{why}");
}
