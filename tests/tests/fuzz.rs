//! Fuzzing on the stable toolchain: every parser a user or a peer can feed is given random
//! bytes and mutations of valid inputs (bytes inserted, deleted, replaced, slices repeated),
//! and must answer Ok or Err, never panic. A panic is caught by proptest and reported with the
//! smallest input that causes it.
//!
//! Targets: the CDR decoder (both Freyja messages), the console's command language (the
//! address, stated goals, team forms, sequences), the site, training, bridge and stage config
//! loaders, and the dataset reader. `MURMUR_FUZZ_CASES` sets the executions per target (CI:
//! the default below); `scripts/fuzz` runs a million each and reports.
#![allow(clippy::unwrap_used)] // test harness: a panic is the failure report

use std::path::Path;
use std::time::Instant;

use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};

use murmur_bridge::msg::{from_payload, CurrentState, ReferenceState};

/// Executions per target unless `MURMUR_FUZZ_CASES` says otherwise.
const CI_CASES: u32 = 3000;

fn cases() -> u32 {
    std::env::var("MURMUR_FUZZ_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(CI_CASES)
}

/// One edit of a seed input.
#[derive(Debug, Clone)]
enum Edit {
    Insert(usize, u8),
    Delete(usize),
    Replace(usize, u8),
    Repeat(usize, usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Edit::Insert(i, b)),
        any::<usize>().prop_map(Edit::Delete),
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Edit::Replace(i, b)),
        (any::<usize>(), 1usize..16).prop_map(|(i, n)| Edit::Repeat(i, n)),
    ]
}

fn apply(seed: &[u8], edits: &[Edit]) -> Vec<u8> {
    let mut v = seed.to_vec();
    for e in edits {
        let at = |i: usize, len: usize| if len == 0 { 0 } else { i % len };
        match *e {
            Edit::Insert(i, b) => {
                let k = at(i, v.len() + 1);
                v.insert(k, b);
            }
            Edit::Delete(i) if !v.is_empty() => {
                let k = at(i, v.len());
                v.remove(k);
            }
            Edit::Replace(i, b) if !v.is_empty() => {
                let k = at(i, v.len());
                v[k] = b;
            }
            Edit::Repeat(i, n) if !v.is_empty() => {
                let k = at(i, v.len());
                let end = (k + n).min(v.len());
                let piece = v[k..end].to_vec();
                v.splice(k..k, piece);
            }
            _ => {}
        }
    }
    v
}

/// Random bytes, or a seed from `corpus` with up to 8 edits.
fn inputs(corpus: Vec<Vec<u8>>) -> impl Strategy<Value = Vec<u8>> {
    let n = corpus.len();
    prop_oneof![
        prop::collection::vec(any::<u8>(), 0..256),
        (0..n, prop::collection::vec(edit(), 0..8)).prop_map(move |(k, e)| apply(&corpus[k], &e)),
    ]
}

/// Run `target` on `cases()` inputs; any panic fails with the smallest input found.
fn fuzz(name: &str, corpus: Vec<Vec<u8>>, target: impl Fn(&[u8])) {
    let cases = cases();
    let cfg = Config { cases, failure_persistence: None, ..Config::default() };
    let mut runner = TestRunner::new(cfg);
    let started = Instant::now();
    let result = runner.run(&inputs(corpus), |bytes| {
        target(&bytes);
        Ok(())
    });
    if let Err(e) = result {
        panic!("fuzz {name}: {e}");
    }
    eprintln!(
        "fuzz {name}: {cases} executions, 0 crashes, {:.1} s",
        started.elapsed().as_secs_f64()
    );
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

fn shipped(path: &str) -> Vec<u8> {
    std::fs::read(Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(path)).unwrap()
}

#[test]
fn the_cdr_decoder_never_panics() {
    let golden: serde_json::Value =
        serde_json::from_slice(&shipped("bridge/tests/data/freyja_golden.json")).unwrap();
    let hex = |k: &str| {
        let h = golden[k]["hex"].as_str().unwrap();
        (0..h.len()).step_by(2).map(|i| u8::from_str_radix(&h[i..i + 2], 16).unwrap()).collect()
    };
    let corpus: Vec<Vec<u8>> = vec![hex("ReferenceState"), hex("CurrentState")];
    // The seeds are valid inputs, so their mutations reach past the first check.
    assert!(from_payload::<ReferenceState>(&corpus[0]).is_ok());
    assert!(from_payload::<CurrentState>(&corpus[1]).is_ok());
    fuzz("cdr", corpus, |b| {
        let _ = from_payload::<ReferenceState>(b);
        let _ = from_payload::<CurrentState>(b);
    });
}

#[test]
fn the_command_language_never_panics() {
    let lines = [
        "robot 2, go to the north west corner",
        "robots 1-3, line up along the north edge",
        "all, spread out",
        "robot 1, go to 0.5, -0.3",
        "robot 1, move 30 cm left, then wait 5 s, then come back",
        "robot 2, patrol between the NE corner and the SW corner",
        "robot 3, follow robot 1",
        "swap robots 1 and 2",
        "stop robots 1 and 3",
        "cancel",
    ];
    for l in lines {
        assert!(murmur_console::operator::command::parse(l).is_ok(), "{l}");
    }
    let corpus = lines.iter().map(|l| l.as_bytes().to_vec()).collect();
    let catalogue = vec![("NE corner".to_string(), [1.1, 1.1])];
    let site = murmur_language::site::Site::parse(
        &text(&shipped("configs/site.toml")),
        "site.toml",
        &catalogue,
    )
    .unwrap();
    fuzz("command language", corpus, |b| {
        let line = text(b);
        let _ = murmur_console::operator::command::parse(&line);
        let _ = murmur_console::operator::command::instruction_start(&line);
        let _ = murmur_language::stated::parse(&line);
        let _ = murmur_language::sequence::parse(&line, 16);
        let _ = murmur_language::team_forms::parse(&line);
        let _ = site.find(&line);
        let _ = murmur_language::relations::doubt(&line);
        let _ = murmur_language::plain::plain(&line);
    });
}

#[test]
fn the_config_loaders_never_panic() {
    let corpus = vec![
        shipped("configs/ci-language.toml"),
        shipped("configs/bridge.toml"),
        shipped("configs/site.toml"),
        b"output = \"goal\"\n[decoder]\nepochs = 3\nseeds = 2\n".to_vec(),
    ];
    let catalogue = vec![("NE corner".to_string(), [1.1, 1.1])];
    let here = Path::new("fuzz.toml");
    let seed = |k: usize| text(&corpus[k]);
    murmur_pipeline::training::TrainConfig::parse(&seed(0), here).unwrap();
    murmur_bridge::BridgeConfig::parse(&seed(1), here).unwrap();
    murmur_language::site::Site::parse(&seed(2), "fuzz.toml", &catalogue).unwrap();
    murmur_language::representation::RepresentationConfig::parse(&seed(3)).unwrap();
    fuzz("config loaders", corpus, |b| {
        let t = text(b);
        let _ = murmur_pipeline::training::TrainConfig::parse(&t, here);
        let _ = murmur_bridge::BridgeConfig::parse(&t, here);
        let _ = murmur_language::site::Site::parse(&t, "fuzz.toml", &catalogue);
        let _ = murmur_language::representation::RepresentationConfig::parse(&t);
    });
}

#[test]
fn the_dataset_reader_never_panics() {
    let meta = r#"# meta {"format_version":1,"rate_hz":1.0,"arena_size":3.8,"actions":["stop","N","NE","E","SE","S","SW","W","NW"],"action_speed":0.3}"#;
    let session = r#"# session {"source":"sim","started_unix_s":1,"seed":0,"robot":{}}"#;
    let file = format!(
        "# murmur-dataset 1\n{meta}\n{}\n{session}\n0,0.1,0.2,0,0,3,0.1,0.5,0,0.3\n1,0.1,0.5,0,0.3,0,0.1,0.5,0,0\n",
        murmur_dataset::COLUMNS
    );
    let path = Path::new("fuzz.csv");
    let (_, _, rows) = murmur_dataset::parse_text(path, &file).unwrap();
    assert_eq!(rows.len(), 2);
    fuzz("dataset reader", vec![file.into_bytes()], |b| {
        let _ = murmur_dataset::parse_text(path, &text(b));
    });
}
