//! Broken model directories give an error naming the file and what is wrong, never a panic.
#![allow(clippy::unwrap_used)] // test helpers: a panic is the failure report

mod common;

use std::path::Path;

use common::{encoder_on, model_dir};

/// A copy of the model directory (weights hard-linked or copied) with `change` applied.
fn broken(change: impl FnOnce(&Path)) -> (tempfile::TempDir, String) {
    let src = model_dir();
    let dir = tempfile::tempdir().unwrap();
    copy_dir(&src, dir.path());
    change(dir.path());
    let err = encoder_on(dir.path(), "").expect_err("a broken directory must not load");
    assert!(!err.contains("panicked"), "no panic: {err}");
    (dir, err)
}

/// Replace `from` by `to` in `file` of `dir`.
fn edit(dir: &Path, file: &str, from: &str, to: &str) {
    let text = std::fs::read_to_string(dir.join(file)).unwrap();
    assert!(text.contains(from), "{file} has no `{from}`");
    std::fs::write(dir.join(file), text.replace(from, to)).unwrap();
}

fn copy_dir(from: &Path, to: &Path) {
    for e in std::fs::read_dir(from).unwrap() {
        let p = e.unwrap().path();
        let target = to.join(p.file_name().unwrap());
        if p.is_dir() {
            std::fs::create_dir_all(&target).unwrap();
            copy_dir(&p, &target);
        } else if p.file_name().unwrap() != ".murmur-model-id.json" {
            std::fs::copy(&p, &target).unwrap();
        }
    }
}

#[test]
fn missing_files_are_named() {
    for name in [
        "config.json",
        "tokenizer.json",
        "model.safetensors",
        "sentence_bert_config.json",
        "1_Pooling/config.json",
    ] {
        let (_d, e) = broken(|d| std::fs::remove_file(d.join(name)).unwrap());
        assert!(e.contains(name) && e.contains("missing"), "{name}: {e}");
    }
    let e = encoder_on(Path::new("/nonexistent/model"), "").unwrap_err();
    assert!(e.contains("/nonexistent/model") && e.contains("missing"), "{e}");
}

#[test]
fn corrupt_files_are_named() {
    let (_d, e) = broken(|d| std::fs::write(d.join("config.json"), "{ not json").unwrap());
    assert!(e.contains("config.json") && e.contains("not valid JSON"), "{e}");
    let (_d, e) = broken(|d| std::fs::write(d.join("tokenizer.json"), "{}").unwrap());
    assert!(e.contains("tokenizer.json") && e.contains("not a tokenizers JSON"), "{e}");
    let (_d, e) = broken(|d| {
        let w = d.join("model.safetensors");
        let bytes = std::fs::read(&w).unwrap();
        std::fs::write(&w, &bytes[..bytes.len() / 2]).unwrap();
    });
    assert!(e.contains("model.safetensors") && e.contains("not a safetensors file"), "{e}");
    let (_d, e) = broken(|d| {
        std::fs::write(d.join("model.safetensors"), b"\x08\0\0\0\0\0\0\0{}      ").unwrap()
    });
    assert!(e.contains("model.safetensors"), "{e}");
    let (_d, e) = broken(|d| {
        edit(d, "config.json", "\"hidden_size\": 384", "\"hidden_size\": 512");
    });
    assert!(
        e.contains("model.safetensors")
            && e.contains("does not hold the BERT described by config.json"),
        "{e}"
    );
    let (_d, e) = broken(|d| {
        std::fs::write(d.join("1_Pooling/config.json"), "{\"pooling_mode_mean_tokens\": false}")
            .unwrap()
    });
    assert!(e.contains("1_Pooling/config.json") && e.contains("0 pooling modes"), "{e}");
    let (_d, e) = broken(|d| {
        std::fs::write(d.join("sentence_bert_config.json"), "{\"max_seq_length\": \"long\"}")
            .unwrap()
    });
    assert!(e.contains("sentence_bert_config.json") && e.contains("max_seq_length"), "{e}");
}

#[test]
fn non_bert_architectures_are_refused() {
    let (_d, e) = broken(|d| {
        edit(d, "config.json", "\"model_type\": \"bert\"", "\"model_type\": \"xlm-roberta\"");
    });
    assert!(
        e.contains("config.json")
            && e.contains("unsupported architecture")
            && e.contains("xlm-roberta"),
        "{e}"
    );
    let (_d, e) = broken(|d| {
        edit(d, "config.json", "\"hidden_act\": \"gelu\"", "\"hidden_act\": \"swish\"");
    });
    assert!(e.contains("config.json") && e.contains("swish"), "{e}");
}
