//! The plugin's vectors equal sentence-transformers' (reference computed with that library:
//! `encode(normalize_embeddings=True)`), to 2e-6 per element, including an empty string,
//! unicode and an input longer than max_seq_length. The default path is the layered forward
//! pass (`layered.rs`), so this is its check against an independent implementation.
#![allow(clippy::unwrap_used)] // test helpers: a panic is the failure report

mod common;

use common::{cosine, encoder_on, model_dir};

fn reference() -> (Vec<String>, Vec<Vec<f32>>) {
    let text = include_str!("data/minilm_reference.json");
    let v: serde_json::Value = serde_json::from_str(text).unwrap();
    let items = v["items"].as_array().unwrap();
    let texts = items.iter().map(|i| i["text"].as_str().unwrap().to_string()).collect();
    let embs = items
        .iter()
        .map(|i| {
            i["embedding"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap() as f32).collect()
        })
        .collect();
    (texts, embs)
}

#[test]
fn matches_sentence_transformers_in_one_batch_and_one_by_one() {
    let (texts, want) = reference();
    assert!(texts.iter().any(String::is_empty), "reference has the empty string");
    assert!(texts.iter().any(|t| t.len() > 256 * 2), "reference has a long input");
    let mut enc = encoder_on(&model_dir(), "").unwrap();
    assert_eq!(enc.dim(), 384);
    let refs: Vec<&str> = texts.iter().map(String::as_str).collect();
    let batch = enc.encode(&refs).unwrap();
    for (i, (t, w)) in texts.iter().zip(&want).enumerate() {
        let got = &batch[i * 384..(i + 1) * 384];
        let c = cosine(got, w);
        assert!(c >= 0.9999, "item {i} ({t:.40?}): cosine {c}");
        let worst = got.iter().zip(w).map(|(a, b)| (a - b).abs()).fold(0f32, f32::max);
        assert!(worst < 2e-6, "item {i} ({t:.40?}): an element differs by {worst}");
        let norm: f32 = got.iter().map(|x| x * x).sum::<f32>().sqrt();
        assert!((norm - 1.0).abs() < 1e-4, "item {i} is L2-normalised (norm {norm})");
        // Alone (no padding) gives the same vector as in the padded batch.
        let single = enc.encode(&[t.as_str()]).unwrap();
        assert!(cosine(&single, got) > 0.99999, "item {i}: batch and single differ");
    }
}

#[test]
fn truncation_happens_at_max_seq_length() {
    let enc_default = encoder_on(&model_dir(), "").unwrap();
    let d: serde_json::Value = serde_json::from_str(&enc_default.describe().unwrap()).unwrap();
    assert_eq!(d["max_seq_length"], 256);
    let mut enc = enc_default;
    // Past 256 tokens nothing changes the vector; before it, everything does.
    let base = "a ".repeat(300);
    let longer = format!("{base} north east corner");
    let v = enc.encode(&[base.as_str(), longer.as_str()]).unwrap();
    assert!(cosine(&v[..384], &v[384..]) > 0.999999, "text past the limit is ignored");
    let mut short = encoder_on(&model_dir(), "max_seq_length = 8").unwrap();
    let texts = ["Agent, go to the west edge please", "Agent, go to the west", "Agent, go to the"];
    let v = short.encode(&texts).unwrap();
    // 8 tokens = [CLS] agent , go to the west [SEP]: the first two are the same input.
    assert!(cosine(&v[..384], &v[384..768]) > 0.999999, "cut after the 6th word-piece");
    assert!(cosine(&v[384..768], &v[768..]) < 0.999, "but the 6th one counts");
}

#[test]
fn describe_reports_a_content_hash_and_the_representation() {
    let enc = encoder_on(&model_dir(), "").unwrap();
    let d: serde_json::Value = serde_json::from_str(&enc.describe().unwrap()).unwrap();
    let id = d["model_id"].as_str().unwrap();
    assert_eq!(id.len(), 64);
    assert!(id.chars().all(|c| c.is_ascii_hexdigit()));
    assert_eq!(d["dim"], 384);
    assert_eq!(d["pooling"], "mean");
    assert_eq!(d["normalize"], true);
    // Same model, other representation: same model id, other cache key.
    let cls = encoder_on(&model_dir(), "pooling = \"cls\"").unwrap();
    let c: serde_json::Value = serde_json::from_str(&cls.describe().unwrap()).unwrap();
    assert_eq!(c["model_id"], d["model_id"]);
    assert_ne!(c["embedding_key"], d["embedding_key"]);
    let e = encoder_on(&model_dir(), "poolin = \"cls\"").unwrap_err();
    assert!(e.contains("encoder config") && e.contains("poolin"), "{e}");
}
