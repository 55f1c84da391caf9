//! Shared by the encoder plugin's tests: the real model directory and the real plugin
//! library, loaded through the host side of the contract (libloading).
#![allow(dead_code)]

use std::path::PathBuf;
use std::sync::Arc;

use murmur_policy_api::host::{built_library, EncoderInstance, PluginLibrary};

/// `$MURMUR_MODEL_DIR`, else `$MURMUR_CACHE/models/all-MiniLM-L6-v2` (default cache
/// `~/.cache/murmur`); fails, never skips, when it is not there.
pub fn model_dir() -> PathBuf {
    let dir = match std::env::var_os("MURMUR_MODEL_DIR") {
        Some(d) => PathBuf::from(d),
        None => {
            let cache = std::env::var_os("MURMUR_CACHE").map(PathBuf::from).unwrap_or_else(|| {
                PathBuf::from(std::env::var_os("HOME").expect("HOME")).join(".cache/murmur")
            });
            cache.join("models/all-MiniLM-L6-v2")
        }
    };
    assert!(
        dir.join("model.safetensors").is_file(),
        "the MiniLM model is not at {}: run `scripts/setup` (or set MURMUR_MODEL_DIR)",
        dir.display()
    );
    dir
}

/// This build's plugin library. `cargo test` leaves the freshly built cdylib beside the test
/// binary in `target/<profile>/deps` (only `cargo build` copies it up a level), so look there
/// first.
pub fn library() -> Arc<PluginLibrary> {
    let path = built_library("murmur_encoder").unwrap_or_else(|e| panic!("{e}"));
    PluginLibrary::open(&path).expect("the encoder plugin loads")
}

/// An encoder on `dir` with `config`, or the plugin's error message.
pub fn encoder_on(dir: &std::path::Path, config: &str) -> Result<EncoderInstance, String> {
    EncoderInstance::create(&library(), dir.to_str().expect("utf-8 path"), config)
        .map_err(|e| e.to_string())
}

/// Cosine similarity.
pub fn cosine(a: &[f32], b: &[f32]) -> f64 {
    let dot: f64 = a.iter().zip(b).map(|(x, y)| f64::from(*x) * f64::from(*y)).sum();
    let na: f64 = a.iter().map(|x| f64::from(*x).powi(2)).sum::<f64>().sqrt();
    let nb: f64 = b.iter().map(|x| f64::from(*x).powi(2)).sum::<f64>().sqrt();
    dot / (na * nb)
}

/// Direction-labelled sentences: every template (`{}` marks the place) with each of the four
/// edge directions, and their goals `[north, east]` flattened.
pub fn directions(templates: &[&str]) -> (Vec<String>, Vec<f32>) {
    let places = [
        ("north", [1.1f32, 0.0]),
        ("south", [-1.1, 0.0]),
        ("east", [0.0, 1.1]),
        ("west", [0.0, -1.1]),
    ];
    places_in(templates, &places)
}

/// Every template with each of `places` (phrase, goal `[north, east]`), and the goals
/// flattened.
pub fn places_in(templates: &[&str], places: &[(&str, [f32; 2])]) -> (Vec<String>, Vec<f32>) {
    let mut texts = Vec::new();
    let mut goals = Vec::new();
    for (p, g) in places {
        for t in templates {
            texts.push(t.replace("{}", p));
            goals.extend(g);
        }
    }
    (texts, goals)
}

/// A plugin's JSON report.
pub fn json(s: &str) -> serde_json::Value {
    serde_json::from_str(s).expect("a JSON report")
}
