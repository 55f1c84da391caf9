//! The learned attention pooling through the real plugin and the real MiniLM: `fit_pool`
//! learns (its joint decoder's goal error falls well below what the untrained mean pool
//! starts from), an encoder opened with the pool gives other vectors of the same width and
//! its own embedding key, a refit with the same seed is identical, and a pool is refused by
//! an encoder whose token states differ from the ones it was trained on.
#![allow(clippy::unwrap_used)] // test helpers: a panic is the failure report

mod common;

use common::{directions, encoder_on, json, model_dir};

/// A small direction-labelled set: several phrasings per goal.
fn data() -> (Vec<String>, Vec<f32>) {
    directions(&["Agent, go to the {} edge", "robot, head {}", "move to the {} side please", "{}"])
}

/// The joint training's loss curve from a fit report.
fn train_loss(report: &serde_json::Value) -> Vec<f64> {
    report["train_loss"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect()
}

fn key(enc: &murmur_policy_api::host::EncoderInstance) -> String {
    let v: serde_json::Value = serde_json::from_str(&enc.describe().unwrap()).unwrap();
    v["embedding_key"].as_str().unwrap().to_string()
}

/// Fit a small pool on [`data`] into `dir/name`: `settings` are pool keys, `train` keys of
/// its `[train]` table beside a short schedule.
fn fit_small(
    base: &mut murmur_policy_api::host::EncoderInstance,
    dir: &std::path::Path,
    settings: &str,
    train: &str,
    name: &str,
) -> Result<std::path::PathBuf, murmur_policy_api::host::InstanceError> {
    let (texts, goals) = data();
    let refs: Vec<&str> = texts.iter().map(String::as_str).collect();
    let cfg = format!(
        "hidden = 16\n{settings}\n[train]\n{train}epochs = 20\nlr = 3e-3\nbatch_size = 8\n"
    );
    let p = dir.join(name);
    base.fit_pool(&cfg, &refs, &goals, p.to_str().unwrap()).map(|_| p)
}

#[test]
fn fit_pool_learns_saves_and_loads_deterministically() {
    let dir = model_dir();
    let tmp = tempfile::tempdir().unwrap();
    let (texts, goals) = data();
    let refs: Vec<&str> = texts.iter().map(String::as_str).collect();
    let cfg = "hidden = 16\n[train]\nepochs = 60\nlr = 3e-3\nbatch_size = 8\n";
    let mut base = encoder_on(&dir, "").unwrap();
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    let r = json(&base.fit_pool(cfg, &refs, &goals, a.to_str().unwrap()).unwrap());
    assert_eq!(r["rows"], 16);
    let loss = train_loss(&r);
    assert!(loss.last().unwrap() < &(loss[0] * 0.5), "the joint training learns: {loss:?}");
    assert!(r["final_train_mean_dist"].as_f64().unwrap() < 0.3, "{r}");
    base.fit_pool(cfg, &refs, &goals, b.to_str().unwrap()).unwrap();
    let bytes = |d: &std::path::Path| std::fs::read(d.join("pool.safetensors")).unwrap();
    assert_eq!(bytes(&a), bytes(&b), "same seed, same pool");

    let mut pooled =
        encoder_on(&dir, &format!("attention_pool = {:?}", a.to_str().unwrap())).unwrap();
    assert_eq!(pooled.dim(), base.dim());
    assert_ne!(key(&pooled), key(&base));
    let (x, y) = (base.encode(&refs[..2]).unwrap(), pooled.encode(&refs[..2]).unwrap());
    assert_ne!(x, y, "a trained pool is not mean pooling");
    let norm: f32 = y[..384].iter().map(|v| v * v).sum::<f32>().sqrt();
    assert!((norm - 1.0).abs() < 1e-4, "still L2-normalised: {norm}");
    let again = encoder_on(&dir, &format!("attention_pool = {:?}", b.to_str().unwrap())).unwrap();
    assert_eq!(key(&again), key(&pooled), "the key is the pool's content, not its path");
}

#[test]
fn a_pool_is_refused_on_other_token_states_and_bad_input_is_named() {
    let dir = model_dir();
    let tmp = tempfile::tempdir().unwrap();
    let (texts, goals) = data();
    let refs: Vec<&str> = texts.iter().map(String::as_str).collect();
    let mut l0 = encoder_on(&dir, "layers = [0]").unwrap();
    let p = tmp.path().join("p");
    l0.fit_pool("[train]\nepochs = 1\n", &refs, &goals, p.to_str().unwrap()).unwrap();
    let e = encoder_on(&dir, &format!("attention_pool = {:?}", p.to_str().unwrap())).unwrap_err();
    assert!(e.contains("pool.json") && e.contains("other token states"), "{e}");
    let ok = encoder_on(&dir, &format!("layers = [0]\nattention_pool = {:?}", p.to_str().unwrap()));
    assert!(ok.is_ok(), "{:?}", ok.err());
    let e = encoder_on(&dir, "attention_pool = \"/nowhere\"").unwrap_err();
    assert!(e.contains("/nowhere/pool.json") && e.contains("missing"), "{e}");
    let e = l0.fit_pool("", &refs, &goals[..5], p.to_str().unwrap()).unwrap_err().to_string();
    assert!(e.contains("5 target values for 16 texts"), "{e}");
    let e = l0.fit_pool("heads = 3", &refs, &goals, p.to_str().unwrap()).unwrap_err().to_string();
    assert!(e.contains("attention pool") && e.contains("heads"), "{e}");
}

#[test]
fn plain_layers_keep_mean_pooling_and_token_dropout_changes_the_fit() {
    let dir = model_dir();
    let tmp = tempfile::tempdir().unwrap();
    let (texts, _) = data();
    let refs: Vec<&str> = texts.iter().map(String::as_str).collect();
    let concat = "layers = [0, 6]\nlayer_mix = \"concat\"\n";
    let mut base = encoder_on(&dir, concat).unwrap();
    let fit = |base: &mut murmur_policy_api::host::EncoderInstance, extra: &str, name: &str| {
        fit_small(base, tmp.path(), extra, "", name)
    };
    let open = |p: &std::path::Path| {
        encoder_on(&dir, &format!("{concat}attention_pool = {:?}", p.to_str().unwrap())).unwrap()
    };
    let mut plain = open(&fit(&mut base, "plain_layers = [0]", "plain").unwrap());
    let (x, y) = (base.encode(&refs[..3]).unwrap(), plain.encode(&refs[..3]).unwrap());
    for row in 0..3 {
        // The concat is [layer 0, layer 6], each half L2-normalised, then the whole.
        let half = |v: &[f32], h: usize| v[row * 768 + h * 384..row * 768 + (h + 1) * 384].to_vec();
        let close = |a: &[f32], b: &[f32]| a.iter().zip(b).all(|(p, q)| (p - q).abs() < 1e-5);
        assert!(close(&half(&x, 0), &half(&y, 0)), "layer 0 stays mean-pooled");
        assert!(!close(&half(&x, 1), &half(&y, 1)), "layer 6 gets the learned weights");
    }
    let weighted = fit(&mut base, "", "weighted").unwrap();
    // A few sentences pool on plain arrays, a batch of more with candle: the same vectors.
    let shared = fit(&mut base, "mean_share = 0.5", "shared").unwrap();
    for pool in [&weighted, &shared, &tmp.path().join("plain")] {
        let mut enc = open(pool);
        let batch = enc.encode(&refs).unwrap();
        assert!(refs.len() > 8, "the batch takes candle's path");
        for (i, text) in refs.iter().enumerate() {
            let alone = enc.encode(&[text]).unwrap();
            let worst = alone
                .iter()
                .zip(&batch[i * 768..])
                .map(|(a, b)| (a - b).abs())
                .fold(0f32, f32::max);
            assert!(worst < 1e-5, "{}: {text}: {worst}", pool.display());
        }
    }
    let dropped = fit(&mut base, "token_dropout = 0.3", "dropped").unwrap();
    let bytes = |d: &std::path::Path| std::fs::read(d.join("pool.safetensors")).unwrap();
    assert_ne!(bytes(&weighted), bytes(&dropped), "dropout changes the training");
    let again = fit(&mut base, "token_dropout = 0.3", "again").unwrap();
    assert_eq!(bytes(&dropped), bytes(&again), "and is seeded");
    for (bad, says) in [("plain_layers = [3]", "layer 3"), ("plain_layers = [0, 6]", "no layer")] {
        let e = fit(&mut base, bad, "bad").unwrap_err().to_string();
        assert!(e.contains("plain_layers") && e.contains(says), "{e}");
        assert!(!tmp.path().join("bad").exists(), "nothing written on refusal");
    }
}

#[test]
fn a_gated_pool_sums_unnormalised_votes_read_by_a_linear_decoder() {
    let dir = model_dir();
    let tmp = tempfile::tempdir().unwrap();
    let (texts, goals) = data();
    let refs: Vec<&str> = texts.iter().map(String::as_str).collect();
    let mut base = encoder_on(&dir, "layers = [0]").unwrap();
    let p = tmp.path().join("gated");
    let cfg =
        "hidden = 16\ngate = true\n[train]\nblocks = 0\nepochs = 60\nlr = 3e-3\nbatch_size = 8\n";
    let r = json(&base.fit_pool(cfg, &refs, &goals, p.to_str().unwrap()).unwrap());
    let loss = train_loss(&r);
    assert!(loss.last().unwrap() < &(loss[0] * 0.5), "gates and votes learn: {loss:?}");
    let meta = std::fs::read_to_string(p.join("pool.json")).unwrap();
    assert!(meta.contains("\"gate\": true"), "{meta}");
    let mut gated =
        encoder_on(&dir, &format!("layers = [0]\nattention_pool = {:?}", p.to_str().unwrap()))
            .unwrap();
    assert_eq!(gated.dim(), 384);
    let batch = gated.encode(&refs).unwrap();
    assert!(refs.len() > 8, "the batch takes candle's path");
    for (i, text) in refs.iter().enumerate() {
        let row = &batch[i * 384..(i + 1) * 384];
        let norm: f32 = row.iter().map(|v| v * v).sum::<f32>().sqrt();
        assert!((norm - 1.0).abs() > 0.05, "{text}: a sum of gated states, not normalised");
        let alone = gated.encode(&[text]).unwrap();
        let worst = alone.iter().zip(row).map(|(a, b)| (a - b).abs()).fold(0f32, f32::max);
        assert!(worst < 1e-4 * (1.0 + norm), "{text}: plain path {worst}");
    }
    let e = base
        .fit_pool("gate = true\nmean_share = 0.5", &refs, &goals, p.to_str().unwrap())
        .unwrap_err()
        .to_string();
    assert!(e.contains("gate") && e.contains("mean_share"), "{e}");
}

/// `unseen_weight`: the fit is the same, the pool keeps the ids it was fitted on, and a
/// word in none of its sentences adds nothing to a sentence's vector at 0 (on both the plain
/// and the batched path), half its gated state at 0.5, and all of it at 1 (the default).
#[test]
fn unseen_weight_scales_what_words_the_pool_never_saw_add_to_the_vector() {
    let dir = model_dir();
    let tmp = tempfile::tempdir().unwrap();
    let (texts, goals) = data();
    let refs: Vec<&str> = texts.iter().map(String::as_str).collect();
    // Without positions a token's state does not depend on where it stands, so a gated sum
    // with a word left out is exactly the sum without it.
    let layer0 = "layers = [0]\npositions = false\n";
    let mut base = encoder_on(&dir, layer0).unwrap();
    let mut fit = |extra: &str, name: &str| {
        fit_small(&mut base, tmp.path(), &format!("gate = true\n{extra}"), "blocks = 0\n", name)
            .unwrap()
    };
    let silent = fit("unseen_weight = 0", "silent");
    let half = fit("unseen_weight = 0.5", "half");
    let scored = fit("", "scored");
    let bytes = |d: &std::path::Path| std::fs::read(d.join("pool.safetensors")).unwrap();
    assert_eq!(bytes(&silent), bytes(&scored), "the fit itself is the same");
    let meta = std::fs::read_to_string(silent.join("pool.json")).unwrap();
    assert!(meta.contains("\"vocabulary\"") && meta.contains("unseen_weight"), "{meta}");
    assert!(!std::fs::read_to_string(scored.join("pool.json")).unwrap().contains("vocabulary"));
    let open = |p: &std::path::Path| {
        encoder_on(&dir, &format!("{layer0}attention_pool = {:?}", p.to_str().unwrap())).unwrap()
    };
    let (mut s, mut h, mut v) = (open(&silent), open(&half), open(&scored));
    assert_ne!(key(&s), key(&v), "its own embedding key");
    assert_ne!(key(&s), key(&h));
    let (seen, with_new) = ("Agent, go to the north edge", "Agent, go to the zebra north edge");
    // What the unseen word adds to each pool's vector.
    let added = |enc: &mut murmur_policy_api::host::EncoderInstance| -> (Vec<f32>, Vec<f32>) {
        let (a, b) = (enc.encode(&[seen]).unwrap(), enc.encode(&[with_new]).unwrap());
        (a.clone(), b.iter().zip(&a).map(|(x, y)| x - y).collect())
    };
    let largest = |d: &[f32]| d.iter().fold(0f32, |m, x| m.max(x.abs()));
    let ((base_s, add_s), (base_h, add_h), (base_v, add_v)) =
        (added(&mut s), added(&mut h), added(&mut v));
    assert!(
        largest(&add_s) < 1e-5,
        "an unseen word moved a silent pool's vector: {}",
        largest(&add_s)
    );
    assert!(largest(&add_v) > 1e-3, "a scored pool reads it: {}", largest(&add_v));
    let off_half: Vec<f32> = add_h.iter().zip(&add_v).map(|(x, y)| x - 0.5 * y).collect();
    assert!(largest(&off_half) < 1e-5, "half the gated state at 0.5: {}", largest(&off_half));
    for other in [&base_h, &base_v] {
        let d: Vec<f32> = base_s.iter().zip(other).map(|(x, y)| x - y).collect();
        assert!(largest(&d) < 1e-5, "a sentence of seen words is read the same by all");
    }
    let mut batch: Vec<&str> = refs.clone();
    batch.push(with_new);
    assert!(batch.len() > 8, "the batch takes candle's path");
    for (enc, alone) in [
        (&mut s, base_s.clone()),
        (&mut h, base_h.iter().zip(&add_h).map(|(x, y)| x + y).collect()),
    ] {
        let all = enc.encode(&batch).unwrap();
        let d: Vec<f32> =
            all[(batch.len() - 1) * 384..].iter().zip(&alone).map(|(x, y)| x - y).collect();
        assert!(largest(&d) < 1e-5, "and so does the batched path: {}", largest(&d));
    }

    let broken = tmp.path().join("broken");
    std::fs::create_dir(&broken).unwrap();
    std::fs::copy(silent.join("pool.safetensors"), broken.join("pool.safetensors")).unwrap();
    // The description without its vocabulary: the pool would read every word again.
    let mut v: serde_json::Value = serde_json::from_str(&meta).unwrap();
    v.as_object_mut().unwrap().remove("vocabulary");
    std::fs::write(broken.join("pool.json"), v.to_string()).unwrap();
    let e = encoder_on(&dir, &format!("{layer0}attention_pool = {:?}", broken.to_str().unwrap()))
        .unwrap_err();
    assert!(e.contains("pool.json") && e.contains("has no vocabulary"), "{e}");
    let e = base
        .fit_pool("unseen_weight = 0.5", &refs, &goals, broken.to_str().unwrap())
        .unwrap_err()
        .to_string();
    assert!(e.contains("unseen_weight") && e.contains("gate"), "{e}");
}

#[test]
fn the_unseen_share_is_the_gate_mass_of_the_words_the_pool_never_saw() {
    let dir = model_dir();
    let tmp = tempfile::tempdir().unwrap();
    // Without positions a token's gate does not depend on where it stands (see above).
    let layer0 = "layers = [0]\npositions = false\n";
    let mut base = encoder_on(&dir, layer0).unwrap();
    let mut fit = |extra: &str, name: &str| {
        fit_small(&mut base, tmp.path(), &format!("gate = true\n{extra}"), "blocks = 0\n", name)
            .unwrap()
    };
    let (silent, half, scored) =
        (fit("unseen_weight = 0", "silent"), fit("unseen_weight = 0.5", "half"), fit("", "sc"));
    let open = |p: &std::path::Path| {
        encoder_on(&dir, &format!("{layer0}attention_pool = {:?}", p.to_str().unwrap())).unwrap()
    };
    let (mut s, mut h) = (open(&silent), open(&half));
    let texts = [
        "Agent, go to the north edge",
        "Agent, go to the zebra north edge",
        "Agent, go to the zebra zebra north edge",
    ];
    let shares = s.unseen_share(&texts).unwrap();
    assert_eq!(shares[0], 0.0, "every word taught: {shares:?}");
    assert!(shares[1] > 0.0 && shares[1] < 1.0, "{shares:?}");
    // One "zebra" carries g of the seen words' S; two carry 2g: the share goes from
    // g / (S + g) to 2g / (S + 2g).
    let r = f64::from(shares[1]) / (1.0 - f64::from(shares[1]));
    let two = 2.0 * r / (1.0 + 2.0 * r);
    assert!((f64::from(shares[2]) - two).abs() < 1e-4, "{shares:?}, expected {two}");
    assert_eq!(h.unseen_share(&texts).unwrap(), shares, "counted fully at every weight");
    let many: Vec<&str> = texts.iter().cycle().take(40).copied().collect();
    let all = s.unseen_share(&many).unwrap();
    assert!(all.iter().zip(shares.iter().cycle()).all(|(a, b)| (a - b).abs() < 1e-6));
    // After encoding, the pass's own shares are handed back (in any order, for any of its
    // sentences), and they are the ones computed afresh; for sentences it did not encode
    // they are computed.
    let mut fresh = open(&silent);
    fresh.encode(&texts).unwrap();
    let back = [texts[2], texts[0]];
    assert_eq!(fresh.unseen_share(&back).unwrap(), [shares[2], shares[0]]);
    fresh.encode(&texts[..1]).unwrap();
    assert_eq!(fresh.unseen_share(&texts).unwrap(), shares, "not all encoded last: computed");
    fresh.encode(&many).unwrap();
    let again = fresh.unseen_share(&many).unwrap();
    assert!(again.iter().zip(&all).all(|(a, b)| (a - b).abs() < 1e-6), "{again:?}");
    let e = open(&scored).unseen_share(&texts).unwrap_err().to_string();
    assert!(e.contains("keeps no vocabulary") && e.contains("unseen_weight"), "{e}");
    let e = base.unseen_share(&texts).unwrap_err().to_string();
    assert!(e.contains("no learned pool"), "{e}");
}

/// Layer 0 without positions: a token's state is the same wherever it stands.
const LAYER0: &str = "layers = [0]\npositions = false\n";

/// A silent gated pool (`unseen_weight = 0`) fitted on [`data`], opened as fitted (`plain`)
/// and with the encoder keys `extra` (`reading`).
struct Readers {
    dir: std::path::PathBuf,
    tmp: tempfile::TempDir,
    base: murmur_policy_api::host::EncoderInstance,
    plain: murmur_policy_api::host::EncoderInstance,
    reading: murmur_policy_api::host::EncoderInstance,
}

fn silent_pool_read_with(extra: &str) -> Readers {
    let dir = model_dir();
    let tmp = tempfile::tempdir().unwrap();
    let mut base = encoder_on(&dir, LAYER0).unwrap();
    let silent =
        fit_small(&mut base, tmp.path(), "gate = true\nunseen_weight = 0", "blocks = 0\n", "s")
            .unwrap();
    let plain = opened(&dir, &silent, "").unwrap();
    let reading = opened(&dir, &silent, extra).unwrap();
    Readers { dir, tmp, base, plain, reading }
}

/// The encoder over [`LAYER0`] with the pool in `pool` and the keys `extra`.
fn opened(
    dir: &std::path::Path,
    pool: &std::path::Path,
    extra: &str,
) -> Result<murmur_policy_api::host::EncoderInstance, String> {
    encoder_on(dir, &format!("{LAYER0}{extra}attention_pool = {:?}", pool.to_str().unwrap()))
}

/// Row `i` of 384-wide vectors `v`.
fn row(v: &[f32], i: usize) -> Vec<f32> {
    v[i * 384..(i + 1) * 384].to_vec()
}

/// The largest element-wise difference.
fn gap(a: &[f32], b: &[f32]) -> f32 {
    a.iter().zip(b).fold(0f32, |m, (x, y)| m.max((x - y).abs()))
}

#[test]
fn with_stems_a_word_the_pool_never_saw_is_read_as_the_seen_word_it_begins_with() {
    let Readers { dir, tmp, mut base, mut plain, reading: mut stemmed } =
        silent_pool_read_with("stems = true\n");
    let scored = fit_small(&mut base, tmp.path(), "gate = true", "blocks = 0\n", "v").unwrap();
    // "northern" and "western" are single tokens of MiniLM's vocabulary, in no fitted sentence.
    let texts = [
        "Agent, go to the north edge",
        "Agent, go to the northern edge",
        "Agent, go to the west edge",
        "Agent, go to the western zebra edge",
        "Agent, go to the north east edge",
        // One token of the vocabulary, in no fitted sentence: read as both its parts.
        "Agent, go to the northeast edge",
    ];
    let (p, s) = (plain.encode(&texts).unwrap(), stemmed.encode(&texts).unwrap());
    assert!(gap(&row(&s, 1), &row(&s, 0)) < 1e-5, "\"northern\" read as \"north\"");
    assert!(gap(&row(&s, 3), &row(&s, 2)) < 1e-5, "\"western\" as \"west\", \"zebra\" left out");
    assert!(gap(&row(&s, 5), &row(&s, 4)) < 1e-5, "\"northeast\" as \"north east\"");
    assert!(gap(&row(&p, 1), &row(&p, 0)) > 1e-3, "without stems the word is left out");
    assert!(gap(&row(&p, 0), &row(&s, 0)) < 1e-5, "seen words are read the same either way");
    let shares = stemmed.unseen_share(&texts).unwrap();
    assert_eq!(&shares[..3], &[0.0, 0.0, 0.0], "a word read by its stem is not unseen");
    assert!(shares[3] > 0.0, "\"zebra\" has no stem: {shares:?}");
    assert!(plain.unseen_share(&texts).unwrap()[1] > 0.0);
    let many: Vec<&str> = texts.iter().cycle().take(40).copied().collect();
    let all = stemmed.encode(&many).unwrap();
    assert!(gap(&all[..texts.len() * 384], &s) < 1e-5, "the batched path reads stems too");
    let d: serde_json::Value = serde_json::from_str(&stemmed.describe().unwrap()).unwrap();
    assert!(d["stems"].as_u64().unwrap() > 10, "{d}");
    assert_ne!(key(&plain), key(&stemmed), "other words, other vectors: another key");

    // A compound adds a token; the sequence still ends at max_seq_length with [SEP]:
    // [CLS] agent , go to the northeast [SEP] (8) reads as ... the north east [SEP], cut to
    // ... the north [SEP].
    let short = "max_seq_length = 8\nstems = true\n";
    let mut cut = opened(&dir, &tmp.path().join("s"), short).unwrap();
    let v = cut.encode(&["Agent, go to the northeast edge", "Agent, go to the north"]).unwrap();
    assert!(gap(&row(&v, 0), &row(&v, 1)) < 1e-5, "cut to the sequence length");

    let e = opened(&dir, &scored, "stems = true\n").unwrap_err();
    assert!(e.contains("keeps its vocabulary") && e.contains("unseen_weight"), "{e}");
    let e = encoder_on(&dir, &format!("{LAYER0}stems = true")).unwrap_err();
    assert!(e.contains("attention_pool"), "{e}");
}

#[test]
fn with_typos_a_split_word_one_edit_from_a_fitted_word_is_read_as_it() {
    let Readers { dir, tmp, mut plain, reading: mut typed, .. } =
        silent_pool_read_with("typos = true\n");
    let texts = [
        "Agent, go to the north edge",
        "Agent, go to the nrth edge",
        "Agent, go to the south edge",
        "Agent, go to the sotuh edge",
        "Agent, go to the edge",
        // "mouth" is one edit from "south" but a word the tokenizer knows: left out.
        "Agent, go to the mouth edge",
        // "sth" ("st" "##h") abbreviates "south".
        "Agent, go to the sth edge",
    ];
    let (p, t) = (plain.encode(&texts).unwrap(), typed.encode(&texts).unwrap());
    assert!(gap(&row(&t, 1), &row(&t, 0)) < 1e-5, "\"nrth\" read as \"north\"");
    assert!(gap(&row(&t, 3), &row(&t, 2)) < 1e-5, "\"sotuh\" read as \"south\"");
    assert!(gap(&row(&t, 5), &row(&t, 4)) < 1e-5, "\"mouth\" left out, not read as south");
    assert!(gap(&row(&t, 6), &row(&t, 2)) < 1e-5, "\"sth\" read as \"south\"");
    assert!(gap(&row(&p, 6), &row(&p, 2)) > 1e-3, "without typos it is left out");
    assert!(gap(&row(&p, 1), &row(&p, 0)) > 1e-3, "without typos the slip is left out");
    let shares = typed.unseen_share(&texts).unwrap();
    assert_eq!(&shares[..4], &[0.0; 4], "a slip read as a fitted word is not unseen");
    assert!(shares[5] > 0.0, "{shares:?}");
    let d: serde_json::Value = serde_json::from_str(&typed.describe().unwrap()).unwrap();
    assert_eq!(d["typos"], 3, "the rule's version: {d}");
    assert_ne!(key(&plain), key(&typed));
    // With stems too, a slip may be of a word the stems read: "norhteast" is one swap from
    // "northeast" (a token in no fitted sentence), read as "north east".
    let pool = tmp.path().join("s");
    let mut both = opened(&dir, &pool, "stems = true\ntypos = true\n").unwrap();
    let pair = ["Agent, go to the norhteast edge", "Agent, go to the north east edge"];
    let (t, b) = (typed.encode(&pair).unwrap(), both.encode(&pair).unwrap());
    assert!(gap(&row(&b, 0), &row(&b, 1)) < 1e-5, "\"norhteast\" read as \"north east\"");
    assert!(gap(&row(&t, 0), &row(&t, 1)) > 1e-3, "without stems it is no fitted word's slip");
    let e = encoder_on(&dir, &format!("{LAYER0}typos = true")).unwrap_err();
    assert!(e.contains("typos") && e.contains("attention_pool"), "{e}");
}

#[test]
fn with_initials_a_lone_letter_is_read_as_the_word_the_table_beside_the_pool_gives() {
    let Readers { dir, tmp, mut plain, .. } = silent_pool_read_with("");
    let pool = tmp.path().join("s");
    let e = opened(&dir, &pool, "initials = true\n").unwrap_err();
    assert!(e.contains("initials.json") && e.contains("fit the stage again"), "{e}");
    // What the host learns from "NE corner" beside "north east corner"; "x" is no token's
    // word here (the pool never saw "corner"), so a table of another pool is refused.
    let table = |letters: &str| {
        std::fs::write(
            pool.join("initials.json"),
            format!(r#"{{"rule": 1, "letters": {letters}}}"#),
        )
        .unwrap()
    };
    table(r#"{"x": "corner"}"#);
    let e = opened(&dir, &pool, "initials = true\n").unwrap_err();
    assert!(e.contains("another pool"), "{e}");
    table(r#"{"n": "north", "s": "south"}"#);
    let mut read = opened(&dir, &pool, "initials = true\n").unwrap();
    let texts = [
        "Agent, go to the north edge",
        "Agent, go to the N edge",
        "Agent, go to the n. edge",
        "Agent, go to the edge",
        // After an apostrophe a letter belongs to the word before it: left out.
        "Agent, go to the robot's edge",
        "Agent, go to the robot edge",
        // "e" has no word in this table.
        "Agent, go to the E edge",
    ];
    let (p, r) = (plain.encode(&texts).unwrap(), read.encode(&texts).unwrap());
    assert!(gap(&row(&r, 1), &row(&r, 0)) < 1e-5, "\"N\" read as \"north\"");
    assert!(gap(&row(&r, 2), &row(&r, 0)) < 1e-5, "\"n.\" read as \"north\"");
    assert!(gap(&row(&r, 4), &row(&r, 5)) < 1e-5, "the \"s\" of \"robot's\" is not south");
    assert!(gap(&row(&r, 6), &row(&r, 3)) < 1e-5, "\"E\" left out");
    assert!(gap(&row(&p, 1), &row(&p, 0)) > 1e-3, "without initials the letter is left out");
    let shares = read.unseen_share(&texts).unwrap();
    assert_eq!(&shares[..2], &[0.0; 2], "a letter read as a fitted word is not unseen");
    assert!(shares[6] > 0.0, "{shares:?}");
    let d: serde_json::Value = serde_json::from_str(&read.describe().unwrap()).unwrap();
    assert_eq!(d["initials"], 2, "{d}");
    let before = key(&read);
    assert_ne!(key(&plain), before);
    table(r#"{"n": "north"}"#);
    assert_ne!(key(&opened(&dir, &pool, "initials = true\n").unwrap()), before, "another table");
    let e = encoder_on(&dir, &format!("{LAYER0}initials = true")).unwrap_err();
    assert!(e.contains("initials") && e.contains("attention_pool"), "{e}");
}

#[test]
fn with_whole_words_a_fitted_piece_inside_a_word_the_pool_never_saw_casts_no_vote() {
    let dir = model_dir();
    let tmp = tempfile::tempdir().unwrap();
    let mut base = encoder_on(&dir, LAYER0).unwrap();
    // "leftlower" is "left ##lowe ##r": its pieces are fitted. "ctr" is "ct ##r": "ct" is not.
    let (texts, goals) =
        directions(&["Agent, go to the {} edge", "robot, head {} leftlower", "{}"]);
    let refs: Vec<&str> = texts.iter().map(String::as_str).collect();
    let cfg = "hidden = 16\ngate = true\nunseen_weight = 0\n[train]\nblocks = 0\nepochs = 20\nlr = 3e-3\nbatch_size = 8\n";
    let pool = tmp.path().join("w");
    base.fit_pool(cfg, &refs, &goals, pool.to_str().unwrap()).unwrap();
    let mut plain = opened(&dir, &pool, "").unwrap();
    let mut whole = opened(&dir, &pool, "whole_words = true\n").unwrap();
    let said = [
        "Agent, go to the north edge",
        "Agent, go to the north edge ctr",
        "robot, head west leftlower",
        "Agent, go to the zzz edge",
    ];
    let (p, w) = (plain.encode(&said).unwrap(), whole.encode(&said).unwrap());
    assert!(gap(&row(&w, 1), &row(&w, 0)) < 1e-5, "\"ctr\" casts no vote");
    assert!(gap(&row(&p, 1), &row(&p, 0)) > 1e-3, "without the rule its \"##r\" votes");
    assert!(gap(&row(&w, 2), &row(&p, 2)) < 1e-5, "a fitted compound reads the same");
    assert!(gap(&row(&w, 3), &row(&p, 3)) < 1e-5, "an unseen whole word was left out anyway");
    let (sp, sw) = (plain.unseen_share(&said).unwrap(), whole.unseen_share(&said).unwrap());
    assert_eq!((sw[0], sw[2]), (0.0, 0.0), "{sw:?}");
    assert!(sw[1] > sp[1], "the piece now counts as unseen: {sp:?} {sw:?}");
    let many: Vec<&str> = said.iter().cycle().take(40).copied().collect();
    let all = whole.encode(&many).unwrap();
    assert!(gap(&all[..said.len() * 384], &w) < 1e-5, "the batched path reads it the same");
    let d: serde_json::Value = serde_json::from_str(&whole.describe().unwrap()).unwrap();
    assert_eq!(d["whole_words"], 1, "the rule's version: {d}");
    assert_ne!(key(&plain), key(&whole), "other vectors: another key");
    let e = encoder_on(&dir, &format!("{LAYER0}whole_words = true")).unwrap_err();
    assert!(e.contains("whole_words") && e.contains("attention_pool"), "{e}");
}
