//! Save/load: identical Q after a round trip, an exact resume, refusal of another config or a
//! damaged file (with nothing changed).

mod common;

use common::{probe_q, small_config, Batch};
use murmur_objectives::MeanQ;
use murmur_policy_model::objective::Native;
use murmur_policy_model::GraphQModel;

fn train(model: &mut GraphQModel, from: u64, steps: u64) {
    for s in from..from + steps {
        let mut b = Batch::random(8, 2, 5, s);
        b.rewards = b.obs.iter().step_by(4).copied().collect();
        model.train_step(&b.view(), &Native(MeanQ {})).expect("step");
    }
}

#[test]
fn round_trip_gives_identical_q_and_an_exact_resume() {
    let dir = tempfile::tempdir().expect("tmp");
    let cfg = small_config("lr = 0.001\nwarmup = 3");
    let mut a = GraphQModel::new(cfg.clone()).expect("model");
    train(&mut a, 0, 4);
    a.save(dir.path()).expect("save");
    for f in ["model.safetensors", "train-state.safetensors", "model.json"] {
        assert!(dir.path().join(f).is_file(), "{f} written");
    }
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .expect("ls")
        .filter_map(Result::ok)
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "temp files left: {leftovers:?}");

    let mut b = GraphQModel::new(cfg).expect("fresh model");
    assert_ne!(probe_q(&mut a), probe_q(&mut b));
    b.load(dir.path()).expect("load");
    assert_eq!(probe_q(&mut a), probe_q(&mut b), "loaded Q must be identical");
    assert_eq!(b.step_count(), 4);

    // Continuing both from here must stay bit-identical (target, moments and step restored).
    train(&mut a, 4, 3);
    train(&mut b, 4, 3);
    assert_eq!(
        probe_q(&mut a),
        probe_q(&mut b),
        "resumed training must match uninterrupted training"
    );
}

#[test]
fn checkpoint_of_another_config_is_refused() {
    let dir = tempfile::tempdir().expect("tmp");
    GraphQModel::new(small_config("")).expect("model").save(dir.path()).expect("save");
    let mut other = GraphQModel::new(small_config("hidden = 8\nseed = 2")).expect("model");
    let before = probe_q(&mut other);
    let e = other.load(dir.path()).expect_err("must refuse").to_string();
    assert!(
        e.contains("model.json") && e.contains("hidden: 8 here vs 16") && e.contains("seed"),
        "{e}"
    );
    assert_eq!(before, probe_q(&mut other), "a refused load changes nothing");
}

#[test]
fn truncated_weights_are_a_clear_error() {
    let dir = tempfile::tempdir().expect("tmp");
    let mut model = GraphQModel::new(small_config("")).expect("model");
    model.save(dir.path()).expect("save");
    let path = dir.path().join("model.safetensors");
    let bytes = std::fs::read(&path).expect("read");
    std::fs::write(&path, &bytes[..bytes.len() / 2]).expect("truncate");
    let before = probe_q(&mut model);
    let e = model.load(dir.path()).expect_err("must fail").to_string();
    assert!(e.contains("model.safetensors") && e.contains("corrupt or truncated"), "{e}");
    assert_eq!(before, probe_q(&mut model));
    std::fs::write(&path, b"not a checkpoint").expect("garbage");
    assert!(model.load(dir.path()).is_err());
}

#[test]
fn non_finite_weights_are_refused_and_nothing_changes() {
    let dir = tempfile::tempdir().expect("tmp");
    let mut model = GraphQModel::new(small_config("")).expect("model");
    model.save(dir.path()).expect("save");
    let path = dir.path().join("model.safetensors");
    let device = candle_core::Device::Cpu;
    let mut tensors = candle_core::safetensors::load(&path, &device).expect("read");
    let name = tensors.keys().min().cloned().expect("a tensor");
    let t = &tensors[&name];
    let nan = (t.ones_like().expect("ones") * f64::NAN).expect("nan");
    tensors.insert(name.clone(), nan);
    candle_core::safetensors::save(&tensors, &path).expect("write");
    let before = probe_q(&mut model);
    let e = model.load(dir.path()).expect_err("must refuse").to_string();
    assert!(e.contains(&name) && e.contains("NaN or infinite"), "{e}");
    assert_eq!(before, probe_q(&mut model), "a refused load changes nothing");
}

#[test]
fn missing_checkpoint_names_the_file() {
    let dir = tempfile::tempdir().expect("tmp");
    let mut model = GraphQModel::new(small_config("")).expect("model");
    let e = model.load(dir.path()).expect_err("empty dir").to_string();
    assert!(e.contains("model.json"), "{e}");
}
