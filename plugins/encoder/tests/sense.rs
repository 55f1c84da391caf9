//! The sense check through the real plugin and the real MiniLM: a pool fitted with `[sense]`
//! writes its table beside it (the pool itself unchanged), an encoder opened with
//! `sense = true` reads every fitted sentence as the plain one does and leaves out a
//! location word used in a sense the fitted sentences never show, and a missing or foreign
//! table is refused with what to do.
#![allow(clippy::unwrap_used)] // test helpers: a panic is the failure report

mod common;

use common::{encoder_on, json, model_dir, places_in};

const WORDS: [&str; 6] = ["top", "bottom", "left", "right", "corner", "edge"];

/// Corners and edges named by top/bottom/left/right in several templates.
fn data() -> (Vec<String>, Vec<f32>) {
    let places = [
        ("top right corner", [1.1f32, 1.1]),
        ("top left corner", [1.1, -1.1]),
        ("bottom right corner", [-1.1, 1.1]),
        ("bottom left corner", [-1.1, -1.1]),
        ("right edge", [0.0, 1.1]),
        ("left edge", [0.0, -1.1]),
        ("top edge", [1.1, 0.0]),
        ("bottom edge", [-1.1, 0.0]),
    ];
    let templates = [
        "Agent, go to the {}",
        "Agent, head for the {}",
        "Agent, your goal is the {}",
        "Agent, drive to the {} now",
        "Agent, {}",
    ];
    places_in(&templates, &places)
}

fn pool_toml(sense: bool) -> String {
    let words: Vec<String> = WORDS.iter().map(|w| format!("{w:?}")).collect();
    let table = format!("[sense]\nlayer = 3\nwords = [{}]\n", words.join(", "));
    format!(
        "hidden = 16\ngate = true\nunseen_weight = 0\n[train]\nepochs = 5\nlr = 3e-3\nblocks = 0\n{}",
        if sense { table.as_str() } else { "" }
    )
}

#[test]
fn a_word_in_a_sense_the_fitted_sentences_never_show_is_left_out() {
    let dir = model_dir();
    let tmp = tempfile::tempdir().unwrap();
    let (texts, goals) = data();
    let refs: Vec<&str> = texts.iter().map(String::as_str).collect();
    let mut base = encoder_on(&dir, "layers = [0]\npositions = false").unwrap();
    let (with, without) = (tmp.path().join("with"), tmp.path().join("without"));
    let report =
        json(&base.fit_pool(&pool_toml(true), &refs, &goals, with.to_str().unwrap()).unwrap());
    base.fit_pool(&pool_toml(false), &refs, &goals, without.to_str().unwrap()).unwrap();
    // The table is learned and reported; the pool is the one fitted without it.
    let s = &report["sense"];
    let threshold = s["threshold"].as_f64().unwrap();
    assert!(threshold > 0.0 && threshold < 1.0, "{report}");
    assert!(WORDS.contains(&s["closest"].as_str().unwrap()), "{report}");
    assert_eq!(s["words"], WORDS.len(), "every word is one token and fitted: {report}");
    assert_eq!(s["patterns"], 5, "one pattern per template: {report}");
    let bytes = |d: &std::path::Path, f: &str| std::fs::read(d.join(f)).unwrap();
    assert_eq!(bytes(&with, "pool.safetensors"), bytes(&without, "pool.safetensors"));
    // Its description too, but for the fit's duration.
    let described = |d: &std::path::Path| {
        let mut v: serde_json::Value = serde_json::from_slice(&bytes(d, "pool.json")).unwrap();
        v["report"]["seconds"] = serde_json::Value::Null;
        v
    };
    assert_eq!(described(&with), described(&without));
    assert!(with.join("sense.json").is_file() && !without.join("sense.json").exists());

    let settings = |pool: &std::path::Path, sense: bool| {
        format!(
            "layers = [0]\npositions = false\nattention_pool = {:?}\n{}",
            pool.display().to_string(),
            if sense { "sense = true\n" } else { "" }
        )
    };
    let mut plain = encoder_on(&dir, &settings(&with, false)).unwrap();
    let mut reader = encoder_on(&dir, &settings(&with, true)).unwrap();
    // Every fitted occurrence is closer to its word's centroid than the threshold (the
    // centroid holds it), so no fitted sentence loses a word.
    assert_eq!(reader.encode(&refs).unwrap(), plain.encode(&refs).unwrap());
    // "right" as a discourse word, which no fitted sentence shows: read as the sentence
    // without it. The same word as a direction, in new templates, stays.
    let cases = [
        ("Agent, right, now the top edge", "Agent, , now the top edge"),
        ("Agent, right away, the bottom edge", "Agent, away, the bottom edge"),
        ("Agent, please wait at the right edge", "Agent, please wait at the right edge"),
        ("Agent, the right corner at the top", "Agent, the right corner at the top"),
    ];
    for (said, read) in cases {
        let again = reader.encode(&[said]).unwrap();
        assert!(again == plain.encode(&[read]).unwrap(), "{said:?} should read as {read:?}");
    }
    assert!(
        plain.encode(&[cases[0].0]).unwrap() != plain.encode(&[cases[0].1]).unwrap(),
        "the plain encoder reads the word"
    );
    // The words it leaves out, named by the plugin itself: the same sentences, in one batch.
    let said: Vec<&str> = cases.iter().map(|c| c.0).collect();
    let right = vec!["right".to_string()];
    assert_eq!(reader.set_aside(&said).unwrap(), [right.clone(), right, vec![], vec![]]);
    assert!(plain.set_aside(&said).unwrap().iter().all(Vec::is_empty), "plain reads all");
    assert!(reader.set_aside(&refs).unwrap().iter().all(Vec::is_empty), "fitted keep all");
    // Its own embedding key: its vectors differ from the plain encoder's.
    let key = |e: &murmur_policy_api::host::EncoderInstance| {
        json(&e.describe().unwrap())["embedding_key"].as_str().unwrap().to_string()
    };
    assert_ne!(key(&reader), key(&plain));

    // Without the table, or with one for another encoder, it does not open, and says why.
    let e = encoder_on(&dir, &settings(&without, true)).unwrap_err();
    assert!(e.contains("sense.json") && e.contains("fit the stage again"), "{e}");
    let table = with.join("sense.json");
    let text = std::fs::read_to_string(&table).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let foreign = text.replace(v["model_id"].as_str().unwrap(), "0123456789abcdef");
    std::fs::write(&table, foreign).unwrap();
    let e = encoder_on(&dir, &settings(&with, true)).unwrap_err();
    assert!(e.contains("on encoder 0123456789ab"), "{e}");
    // And a pool's [sense] is refused when it cannot be learned from.
    let bad = pool_toml(false) + "[sense]\nlayer = 9\nwords = [\"right\"]\n";
    let e = base.fit_pool(&bad, &refs, &goals, tmp.path().join("bad").to_str().unwrap());
    assert!(e.unwrap_err().to_string().contains("layer 9"));
}
