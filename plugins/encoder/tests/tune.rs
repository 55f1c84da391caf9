//! Fine-tuning the encoder's top blocks through the real plugin and the real MiniLM:
//! `fit_model` learns (its joint decoder's loss falls), writes a complete model directory
//! that the encoder opens like any other (a new model id, other vectors of the same width),
//! changes only the tuned blocks' weights, is byte-identical on a refit with the same seed,
//! and refuses settings that would tune nothing, naming why.
#![allow(clippy::unwrap_used)] // test helpers: a panic is the failure report

mod common;

use std::collections::HashMap;
use std::path::Path;

use candle_core::{Device, Tensor};
use common::{cosine, directions, encoder_on, json, model_dir};

/// A small direction-labelled set: several phrasings per goal.
fn data() -> (Vec<String>, Vec<f32>) {
    directions(&["Agent, go to the {} edge", "robot, head {}", "move to the {} side please"])
}

fn weights(dir: &Path) -> HashMap<String, Tensor> {
    candle_core::safetensors::load(dir.join("model.safetensors"), &Device::Cpu).unwrap()
}

fn same(a: &Tensor, b: &Tensor) -> bool {
    let d = (a.to_dtype(candle_core::DType::F32).unwrap() - b).unwrap();
    d.abs().unwrap().max_all().unwrap().to_scalar::<f32>().unwrap() == 0.0
}

const CFG: &str =
    "top_layers = 1\nlr = 1e-4\n[train]\nepochs = 40\nlr = 3e-3\nbatch_size = 4\neval_every = 5\n";

#[test]
fn fit_model_learns_and_writes_a_model_directory_the_encoder_opens() {
    let src = model_dir();
    let tmp = tempfile::tempdir().unwrap();
    let (texts, goals) = data();
    let refs: Vec<&str> = texts.iter().map(String::as_str).collect();
    let mut base = encoder_on(&src, "").unwrap();
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    let r = json(&base.fit_model(CFG, &refs, &goals, a.to_str().unwrap()).unwrap());
    assert_eq!(r["rows"], 12);
    assert_eq!(r["tuned_blocks"], serde_json::json!([5]));
    let loss: Vec<f64> =
        r["train_loss"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    assert!(loss.last().unwrap() < &(loss[0] * 0.5), "the joint training learns: {loss:?}");

    // Only block 5 (the top one) changed; embeddings and lower blocks are the source's.
    let (old, new) = (weights(&src), weights(&a));
    assert_eq!(old.len(), new.len());
    let mut changed = Vec::new();
    for (name, t) in &old {
        if !same(t, &new[name]) {
            changed.push(name.clone());
        }
    }
    assert!(!changed.is_empty());
    assert!(changed.iter().all(|n| n.contains("encoder.layer.5.")), "{changed:?}");

    // An ordinary model directory: it opens, with its own id, and gives other vectors.
    let mut tuned = encoder_on(&a, "").unwrap();
    let (di, dt) = (json(&base.describe().unwrap()), json(&tuned.describe().unwrap()));
    assert_ne!(di["model_id"], dt["model_id"]);
    assert_eq!(tuned.dim(), base.dim());
    let (vb, vt) = (base.encode(&refs[..1]).unwrap(), tuned.encode(&refs[..1]).unwrap());
    let c = cosine(&vb, &vt);
    assert!(c < 0.9999 && c > 0.0, "tuned vectors differ from the source's: cosine {c}");
    assert!(
        json(&std::fs::read_to_string(a.join("tuning.json")).unwrap())["source_model_id"]
            == di["model_id"]
    );

    // Same seed, same weights.
    base.fit_model(CFG, &refs, &goals, b.to_str().unwrap()).unwrap();
    let bytes = |d: &Path| std::fs::read(d.join("model.safetensors")).unwrap();
    assert_eq!(bytes(&a), bytes(&b), "a refit is identical");
}

#[test]
fn fit_model_tunes_through_the_encoders_own_layer_mix() {
    let src = model_dir();
    let tmp = tempfile::tempdir().unwrap();
    let (texts, goals) = data();
    let refs: Vec<&str> = texts.iter().map(String::as_str).collect();
    let cfg = "layers = [0, 6]\nlayer_mix = \"concat\"";
    let mut mixed = encoder_on(&src, cfg).unwrap();
    let out = tmp.path().join("m");
    let r = json(&mixed.fit_model(CFG, &refs, &goals, out.to_str().unwrap()).unwrap());
    assert!(r["final_train_mean_dist"].as_f64().unwrap() < 1.0, "{r}");
    let mut tuned = encoder_on(&out, cfg).unwrap();
    assert_eq!(tuned.dim(), 768);
    let (vm, vt) = (mixed.encode(&refs[..2]).unwrap(), tuned.encode(&refs[..2]).unwrap());
    // The layer-0 half (embeddings, not tuned) is unchanged; the last-layer half moved.
    let close = |x: &[f32], y: &[f32]| x.iter().zip(y).all(|(a, b)| (a - b).abs() < 1e-5);
    let (first_m, first_t) = (&vm[..384], &vt[..384]);
    let ratio = first_m[0] / first_t[0]; // both halves are normalised together
    let rescaled: Vec<f32> = first_t.iter().map(|v| v * ratio).collect();
    assert!(close(first_m, &rescaled), "the embedding half keeps its direction");
    assert!(!close(&vm[384..768], &vt[384..768]), "the last-layer half changed");
}

#[test]
fn fit_model_refuses_what_would_tune_nothing() {
    let src = model_dir();
    let tmp = tempfile::tempdir().unwrap();
    let (texts, goals) = data();
    let refs: Vec<&str> = texts.iter().map(String::as_str).collect();
    let out = tmp.path().join("x");
    let o = out.to_str().unwrap();
    let mut l0 = encoder_on(&src, "layers = [0]").unwrap();
    let e = l0.fit_model(CFG, &refs, &goals, o).unwrap_err().to_string();
    assert!(e.contains("below the tuned blocks"), "{e}");
    let mut base = encoder_on(&src, "").unwrap();
    for (cfg, want) in [("top_layers = 0", "top_layers"), ("heads = 2", "unknown field")] {
        let e = base.fit_model(cfg, &refs, &goals, o).unwrap_err().to_string();
        assert!(e.contains(want), "{cfg}: {e}");
    }
    let e = base.fit_model(CFG, &refs, &goals[..3], o).unwrap_err().to_string();
    assert!(e.contains("target values"), "{e}");
    assert!(!out.join("model.safetensors").exists(), "nothing written on refusal");
}
