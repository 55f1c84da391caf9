//! `murmur probe --variants` on a CI-sized file (tests/data/probe-variants-ci.toml): the real
//! encoder and probe, all four fold families, augmentation, post-processing, and the learned
//! attention pool and the fine-tuned encoder fitted per fold.
#![allow(clippy::unwrap_used)] // test helpers: a panic is the failure report

use std::process::Command;

#[test]
fn variant_benchmark_reports_every_split_per_variant() {
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/probe-variants-ci.toml");
    let tmp = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_murmur"))
        .args(["probe", "--variants", file, "--json"])
        .current_dir(tmp.path())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "murmur probe --variants failed: {stderr}");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let results = v["results"].as_array().unwrap();
    assert_eq!(results.len(), 4);
    for r in results {
        let names: Vec<&str> =
            r["splits"].as_array().unwrap().iter().map(|s| s["name"].as_str().unwrap()).collect();
        assert_eq!(names, ["train", "test", "paraphrases"]);
        let fams = r["validation"]["best_per_family"].as_array().unwrap();
        let fam_names: Vec<&str> = fams.iter().map(|f| f[0].as_str().unwrap()).collect();
        assert_eq!(fam_names, ["template", "location", "cross", "word"]);
        assert_eq!(r["validation"]["folds"].as_array().unwrap().len(), 10);
        let train = r["splits"][0]["mean_m"].as_f64().unwrap();
        let test = r["splits"][1]["mean_m"].as_f64().unwrap();
        assert!(train < 0.3 && test.is_finite(), "{}: train {train}, test {test}", r["name"]);
        assert_eq!(r["splits"][0]["per_seed_mean_m"].as_array().unwrap().len(), 2);
    }
    assert_eq!(results[0]["augmented_rows"], 0);
    // The fine-tuned encoder gives other vectors, so other decoded goals than the plain one.
    let test_of = |i: usize| results[i]["splits"][1]["mean_m"].as_f64().unwrap();
    assert_eq!(results[3]["name"], "tuned");
    assert_ne!(test_of(3), test_of(0));
    assert!(results[1]["augmented_rows"].as_u64().unwrap() > 50);
    // One variant by name, as the markdown table: a column per configured family.
    let out = Command::new(env!("CARGO_BIN_EXE_murmur"))
        .args(["probe", "--variants", file, "--only", "plain"])
        .current_dir(tmp.path())
        .output()
        .unwrap();
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(
        table.contains("| val | val template | val location | val cross | val word | train |"),
        "{table}"
    );
    let rows: Vec<&str> =
        table.lines().filter(|l| l.starts_with("| ") && !l.contains("---")).collect();
    assert_eq!(rows.len(), 2, "header and the one variant: {table}");
    assert!(rows[1].starts_with("| plain |") && rows[1].matches('|').count() == 13, "{}", rows[1]);
    let stderr = refused(&["probe", "--variants", file, "--only", "plain,nosuch"]);
    assert!(stderr.contains("--only nosuch") && stderr.contains("layer0-aug-post"), "{stderr}");
    // Bad file: a clear error naming it.
    let bad = tmp.path().join("bad.toml");
    std::fs::write(&bad, "[[variant]]\nname = \"x\"\ncolour = 1\n").unwrap();
    let stderr = refused(&["probe", "--variants", bad.to_str().unwrap()]);
    assert!(stderr.contains("bad.toml") && stderr.contains("colour"), "{stderr}");
    // A variant with the sense check: its folds could not score it, so it is refused.
    let sensing = "[[variant]]\nname = \"s\"\n[variant.representation]\noutput = \"goal\"\n\
                   [variant.representation.encoder.attention]\n[variant.representation.flags]\n\
                   [variant.representation.sense]\nlayer = 3\n";
    std::fs::write(&bad, sensing).unwrap();
    let stderr = refused(&["probe", "--variants", bad.to_str().unwrap()]);
    assert!(stderr.contains("variant s: [sense]") && stderr.contains("murmur eval"), "{stderr}");
}

/// Runs `murmur args`, which must fail; its stderr.
fn refused(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_murmur")).args(args).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(!out.status.success(), "murmur {args:?} succeeded: {stderr}");
    stderr
}
