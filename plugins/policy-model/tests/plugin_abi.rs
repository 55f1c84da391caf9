//! The built plugin, loaded with libloading through the host API: create, describe, train
//! with the real soft-q objective plugin, act, save and load.

use murmur_policy_api::host::{built_library, ModelInstance, ObjectiveInstance, PluginLibrary};
use murmur_policy_api::TrainBatchView;

fn library(crate_name: &str) -> std::sync::Arc<PluginLibrary> {
    let path = built_library(crate_name).unwrap_or_else(|e| panic!("{e}"));
    PluginLibrary::open(&path).unwrap_or_else(|e| panic!("cannot load {}: {e}", path.display()))
}

#[test]
fn plugin_trains_acts_saves_and_loads_through_the_host() {
    let model_lib = library("murmur_policy_model");
    assert_eq!(model_lib.info().name, "graph-q");
    let objective = ObjectiveInstance::create(&library("murmur_objective_soft_q"), "tau = 1.0")
        .expect("soft-q");
    let cfg = "obs_dim = 4\ntask_dim = 3\nactions = 9\nhidden = 8\nlr = 0.01\nwarmup = 0";
    let mut m = ModelInstance::create(&model_lib, cfg).expect("create");
    let described: serde_json::Value =
        serde_json::from_str(&m.describe().expect("describe")).expect("json");
    assert_eq!(described["hidden"], 8);

    let e = ModelInstance::create(&model_lib, "hiden = 8").expect_err("unknown key");
    assert!(e.to_string().contains("hiden"), "{e}");

    let (b, n) = (4, 2);
    let obs: Vec<f32> = (0..b * n * 4).map(|i| (i as f32 * 0.37).sin()).collect();
    let tasks: Vec<f32> = (0..b * n * 3).map(|i| (i % 3) as f32 * 0.5).collect();
    let actions: Vec<u32> = (0..b * n).map(|i| (i % 9) as u32).collect();
    let rewards = vec![1.0f32; b * n];
    let dones = vec![0.0f32; b * n];
    let view = TrainBatchView {
        batch: b,
        agents: n,
        obs_dim: 4,
        task_dim: 3,
        obs: &obs,
        next_obs: &obs,
        tasks: &tasks,
        actions: &actions,
        rewards: &rewards,
        dones: &dones,
    };
    let metrics: serde_json::Value =
        serde_json::from_str(&m.train_step(&view, &objective).expect("train")).expect("json");
    for k in ["loss", "q_mean", "q_max", "target_mean", "step", "lr"] {
        assert!(metrics.get(k).is_some(), "metric {k} missing: {metrics}");
    }
    assert_eq!(metrics["step"], 1);

    let mut q = vec![0.0; b * n * 9];
    m.q_values(&obs, &tasks, b, n, &mut q).expect("q");
    let mut short = vec![0.0; 3];
    assert!(
        m.q_values(&obs, &tasks, b, n, &mut short).is_err(),
        "a short output buffer is refused"
    );

    let dir = tempfile::tempdir().expect("tmp");
    let d = dir.path().to_str().expect("utf8");
    m.save(d).expect("save");
    let mut fresh = ModelInstance::create(&model_lib, cfg).expect("create");
    fresh.load(d).expect("load");
    let mut q2 = vec![0.0; b * n * 9];
    fresh.q_values(&obs, &tasks, b, n, &mut q2).expect("q");
    assert_eq!(q, q2);

    let mut wrong = ModelInstance::create(&model_lib, "obs_dim = 4\ntask_dim = 3\nhidden = 16")
        .expect("create");
    let e = wrong.load(d).expect_err("other config").to_string();
    assert!(e.contains("hidden"), "{e}");
}
