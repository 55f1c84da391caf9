//! Pooling chosen layers (`layers`, `layer_mix`): the last layer named alone is the default
//! vector (which tests/reference.rs checks against sentence-transformers), earlier layers give
//! other vectors, mixes have the promised width, and each choice has its own embedding key.
#![allow(clippy::unwrap_used)] // test helpers: a panic is the failure report

mod common;

use common::{cosine, encoder_on, model_dir};

const TEXTS: [&str; 4] = [
    "Agent, go to the upper left corner",
    "",
    "Agent, navigate to the west edge",
    "a longer sentence with several words in it, so that the batch is padded",
];

fn key(enc: &murmur_policy_api::host::EncoderInstance) -> serde_json::Value {
    serde_json::from_str(&enc.describe().unwrap()).unwrap()
}

#[test]
fn last_layer_alone_equals_the_default_without_normalisation() {
    let dir = model_dir();
    for extra in ["", "pooling = \"cls\"\n", "pooling = \"max\"\n"] {
        let mut base = encoder_on(&dir, &format!("normalize = false\n{extra}")).unwrap();
        let mut layered =
            encoder_on(&dir, &format!("normalize = false\nlayers = [6]\n{extra}")).unwrap();
        let a = base.encode(&TEXTS).unwrap();
        let b = layered.encode(&TEXTS).unwrap();
        let worst = a.iter().zip(&b).map(|(x, y)| (x - y).abs()).fold(0f32, f32::max);
        assert!(worst < 1e-5, "{extra:?}: layered last layer differs by {worst}");
        assert_ne!(key(&base)["embedding_key"], key(&layered)["embedding_key"]);
    }
}

#[test]
fn earlier_layers_and_mixes_differ_and_have_their_width() {
    let dir = model_dir();
    let mut last = encoder_on(&dir, "").unwrap();
    let mut l0 = encoder_on(&dir, "layers = [0]").unwrap();
    let mut mean = encoder_on(&dir, "layers = [0, 6]\nlayer_mix = \"mean\"").unwrap();
    let mut cat = encoder_on(&dir, "layers = [0, 6]\nlayer_mix = \"concat\"").unwrap();
    assert_eq!((l0.dim(), mean.dim(), cat.dim()), (384, 384, 768));
    let a = last.encode(&TEXTS[..1]).unwrap();
    let b = l0.encode(&TEXTS[..1]).unwrap();
    let c = cat.encode(&TEXTS[..1]).unwrap();
    let m = mean.encode(&TEXTS[..1]).unwrap();
    assert!(cosine(&a, &b) < 0.9, "layer 0 is not the last layer: cos {}", cosine(&a, &b));
    // concat = [normalised layer 0, normalised layer 6] / sqrt(2).
    let s = std::f32::consts::FRAC_1_SQRT_2;
    let want: Vec<f32> = b.iter().chain(&a).map(|x| x * s).collect();
    assert!(cosine(&c, &want) > 0.99999, "concat is the two layers side by side");
    let avg: Vec<f32> = b.iter().zip(&a).map(|(x, y)| x + y).collect();
    assert!(cosine(&m, &avg) > 0.99999, "mean is the average of the normalised layers");
    let keys: Vec<_> =
        [&last, &l0, &mean, &cat].iter().map(|e| key(e)["embedding_key"].clone()).collect();
    for i in 0..4 {
        for j in i + 1..4 {
            assert_ne!(keys[i], keys[j], "encoders {i} and {j} share a cache key");
        }
    }
    assert_eq!(key(&cat)["layers"], serde_json::json!([0, 6]));
    assert_eq!(key(&cat)["layer_mix"], "concat");
}

#[test]
fn bad_layer_settings_are_refused() {
    let dir = model_dir();
    for (cfg, needle) in [
        ("layers = [7]", "past the model's 6 layers"),
        ("layers = []", "distinct"),
        ("layers = [1, 1]", "distinct"),
        ("layer_mix = \"concat\"", "needs `layers`"),
        ("layer_mix = \"sum\"\nlayers = [1]", "unknown variant"),
        ("positions = false", "needs layers = [0]"),
        ("positions = false\nlayers = [0, 6]", "needs layers = [0]"),
    ] {
        let err = encoder_on(&dir, cfg).err().unwrap();
        assert!(err.contains(needle), "{cfg}: {err}");
    }
}

/// Layer 0 without positions is a bag of words: reordering a sentence's words leaves its
/// mean-pooled vector unchanged (with positions it changes), and it has its own key.
#[test]
fn layer_zero_without_positions_does_not_depend_on_word_order() {
    let dir = model_dir();
    let mut with = encoder_on(&dir, "layers = [0]").unwrap();
    let mut without = encoder_on(&dir, "layers = [0]\npositions = false").unwrap();
    let texts = ["go to the north edge", "edge north the to go"];
    let (a, b) = (without.encode(&texts[..1]).unwrap(), without.encode(&texts[1..]).unwrap());
    let worst = a.iter().zip(&b).map(|(x, y)| (x - y).abs()).fold(0f32, f32::max);
    assert!(worst < 1e-5, "reordered words moved the vector by {worst}");
    let (c, d) = (with.encode(&texts[..1]).unwrap(), with.encode(&texts[1..]).unwrap());
    let moved = c.iter().zip(&d).map(|(x, y)| (x - y).abs()).fold(0f32, f32::max);
    assert!(moved > 1e-3, "with positions the order shows: {moved}");
    let off = a.iter().zip(&c).map(|(x, y)| (x - y).abs()).fold(0f32, f32::max);
    assert!(off > 1e-3, "leaving positions out changes the vectors: {off}");
    assert_ne!(key(&with)["embedding_key"], key(&without)["embedding_key"]);
}
