//! The representation stage on the real catalogue and the real MiniLM through the real
//! `bert` plugin: fit, apply, save/load round trips, the goal output, and bad input.
#![allow(clippy::unwrap_used)] // test helpers: a panic is the failure report

mod common;

use std::sync::Arc;

use common::SENSE_SENTENCES;

use murmur_language::catalogue::Catalogue;
use murmur_language::embedding::Embedder;
use murmur_language::representation::{
    Representation, RepresentationConfig, DECODER_DIR, POOL_DIR, STAGE_FILE,
};
use murmur_policy_api::host::PluginLibrary;
use murmur_policy_api::host::Registry;
use murmur_policy_api::PluginKind;

const SENTENCES: [&str; 3] =
    ["Agent, navigate to the west edge", "Agent, go to the upper left corner", "hello"];

fn open(cfg: &RepresentationConfig, cache: &std::path::Path) -> (Embedder, Arc<PluginLibrary>) {
    let registry = Registry::scan(&[]);
    let mut opts = cfg.embedder_options(None, None);
    opts.cache_dir = Some(cache.to_path_buf());
    let embedder = Embedder::open_with(&registry, &opts).unwrap_or_else(|e| {
        panic!("{e} (needs `scripts/setup` and `cargo build -p murmur-encoder`)")
    });
    (embedder, registry.load(PluginKind::Encoder, "bert").unwrap())
}

#[test]
fn vector_stage_fits_applies_and_round_trips() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = RepresentationConfig::parse(
        "[augment]\nkinds = [\"location\"]\n[post]\ncenter = true\nremove_within_goal = 3\n",
    )
    .unwrap();
    let (mut emb, lib) = open(&cfg, tmp.path());
    let cat = Catalogue::builtin();
    let mut rep = Representation::fit(&cfg, &cat, &mut emb, &lib).unwrap();
    assert_eq!((rep.input_dim(), rep.dim()), (384, 384));
    let x = emb.embed(&SENTENCES).unwrap().concat();
    let y = rep.apply(&x).unwrap();
    assert_eq!(y.len(), 3 * 384);
    assert_ne!(x, y, "centering and projection change the vectors");
    let dir = tmp.path().join("stage");
    rep.save(&dir).unwrap();
    let mut back = Representation::load(&dir, &lib).unwrap();
    assert_eq!(back.key(), rep.key());
    assert_eq!(back.apply(&x).unwrap(), y);
    // Another setting, another key.
    let mut other = cfg.clone();
    other.post.remove_within_goal = 2;
    assert_ne!(other.key(emb.info().cache_key.as_str(), cat.source()), rep.key());
    // Wrong width.
    let e = rep.apply(&x[..100]).unwrap_err().to_string();
    assert!(e.contains("width 384"), "{e}");
    // A corrupt file names itself.
    std::fs::write(dir.join(STAGE_FILE), "{ not json").unwrap();
    let e = Representation::load(&dir, &lib).unwrap_err().to_string();
    assert!(e.contains(STAGE_FILE) && e.contains("fit again"), "{e}");
    let e = Representation::load(&tmp.path().join("nowhere"), &lib).unwrap_err().to_string();
    assert!(e.contains("nowhere") && e.contains("fit the representation first"), "{e}");
}

#[test]
fn goal_stage_outputs_the_decoded_goal_and_spread() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = RepresentationConfig::parse(
        "output = \"goal\"\n[decoder]\nlr = 3e-3\nepochs = 60\nseeds = 2\n",
    )
    .unwrap();
    let (mut emb, lib) = open(&cfg, tmp.path());
    let mut rep = Representation::fit(&cfg, &Catalogue::builtin(), &mut emb, &lib).unwrap();
    assert_eq!(rep.dim(), 3);
    let x = emb.embed(&SENTENCES[..1]).unwrap().concat();
    let y = rep.apply(&x).unwrap();
    let err = (f64::from(y[0]) - 0.0).hypot(f64::from(y[1]) + 1.1);
    assert!(err < 0.3, "a training sentence decodes near its goal: {y:?}");
    assert!(y[2] >= 0.0, "spread is a distance");
    let dir = tmp.path().join("goal-stage");
    rep.save(&dir).unwrap();
    let mut back = Representation::load(&dir, &lib).unwrap();
    assert_eq!(back.apply(&x).unwrap(), y);
    // The decoder belongs to its stage: a stage file from another fit is refused.
    let mut cfg2 = cfg.clone();
    cfg2.decoder.epochs = 5;
    let other = Representation::fit(&cfg2, &Catalogue::builtin(), &mut emb, &lib).unwrap();
    let dir2 = tmp.path().join("other");
    other.save(&dir2).unwrap();
    std::fs::copy(dir2.join(STAGE_FILE), dir.join(STAGE_FILE)).unwrap();
    let e = Representation::load(&dir, &lib).unwrap_err().to_string();
    assert!(e.contains("another stage"), "{e}");
}

#[test]
fn attention_stage_fits_its_pool_saves_it_and_needs_it_to_load() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg =
        RepresentationConfig::parse("[encoder.attention]\nepochs = 2\nhidden = 16\n").unwrap();
    let (mut emb, lib) = open(&cfg, tmp.path());
    let plain_key = emb.info().cache_key.clone();
    let plain = emb.embed(&SENTENCES).unwrap().concat();
    let cat = Catalogue::builtin();
    let rep = Representation::fit(&cfg, &cat, &mut emb, &lib).unwrap();
    assert_ne!(emb.info().cache_key, plain_key, "fit hands back the pooled embedder");
    assert_eq!(rep.embedding_key(), emb.info().cache_key);
    let pooled = emb.embed(&SENTENCES).unwrap().concat();
    assert_eq!(pooled.len(), plain.len());
    assert_ne!(pooled, plain, "the learned pool is not mean pooling");
    let cached = rep.pool().unwrap().to_path_buf();
    assert!(cached.starts_with(tmp.path()), "pools live beside the embedder's cache");

    let dir = tmp.path().join("stage");
    rep.save(&dir).unwrap();
    let back = Representation::load(&dir, &lib).unwrap();
    assert_eq!(back.pool(), Some(dir.join(POOL_DIR).as_path()));
    // The saved copy reproduces the vectors, also with the cache gone.
    std::fs::remove_dir_all(&cached).unwrap();
    let registry = Registry::scan(&[]);
    let mut opts = cfg.embedder_options(None, back.pool());
    opts.no_cache = true;
    let mut again = Embedder::open_with(&registry, &opts).unwrap();
    assert_eq!(again.info().cache_key, rep.embedding_key());
    let worst = again
        .embed(&SENTENCES)
        .unwrap()
        .concat()
        .iter()
        .zip(&pooled)
        .map(|(a, b)| (a - b).abs())
        .fold(0f32, f32::max);
    // Equal up to float rounding (batches padded differently).
    assert!(worst < 1e-5, "the saved pool gives the same vectors: {worst}");
    // A refit is deterministic (same seed, same sentences: the same pool).
    let (mut emb2, _) = open(&cfg, tmp.path());
    let refit = Representation::fit(&cfg, &cat, &mut emb2, &lib).unwrap();
    assert_eq!(refit.key(), rep.key());
    assert_eq!(emb2.info().cache_key, rep.embedding_key());
    // A damaged cached pool is fitted again, not an error.
    std::fs::write(refit.pool().unwrap().join("pool.safetensors"), b"garbage").unwrap();
    let (mut emb3, _) = open(&cfg, tmp.path());
    let healed = Representation::fit(&cfg, &cat, &mut emb3, &lib).unwrap();
    assert_eq!(healed.key(), rep.key());
    let weights = std::fs::read(healed.pool().unwrap().join("pool.safetensors")).unwrap();
    assert_ne!(weights, b"garbage");
    // Neither the removal of the damaged pool nor the refit leaves anything behind.
    let pools = healed.pool().unwrap().parent().unwrap();
    let left: Vec<String> = std::fs::read_dir(pools)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(left.len(), 1, "{left:?}");
    // Without its pool the stage does not load, and says what is missing.
    std::fs::remove_file(dir.join(POOL_DIR).join("pool.json")).unwrap();
    let e = Representation::load(&dir, &lib).unwrap_err().to_string();
    assert!(e.contains("pool.json") && e.contains("fit the stage again"), "{e}");
}

#[test]
fn gated_goal_stage_decodes_with_bounded_linear_readouts_and_round_trips() {
    let tmp = tempfile::tempdir().unwrap();
    // The shipped stage's shape (configs/ci-language.toml) with CI-sized schedules.
    let cfg = RepresentationConfig::parse(
        "output = \"goal\"\n[encoder]\nlayers = [0]\n\
         [encoder.attention]\nepochs = 5\nhidden = 16\ngate = true\nblocks = 0\nunseen_weight = 0\n\
         stems = true\ntypos = true\ninitials = true\nwhole_words = true\n\
         [decoder]\nlr = 3e-3\nepochs = 40\nseeds = 2\nblocks = 0\nbounded = true\n",
    )
    .unwrap();
    let (mut emb, lib) = open(&cfg, tmp.path());
    let mut rep = Representation::fit(&cfg, &Catalogue::builtin(), &mut emb, &lib).unwrap();
    assert_eq!(rep.dim(), 3);
    let described: serde_json::Value = serde_json::from_str(&emb.info().json).unwrap();
    assert_eq!(described["whole_words"], 1, "the plugin reads with the key: {described}");
    let x = emb.embed(&SENTENCES[..2]).unwrap().concat();
    let norm: f32 = x[..384].iter().map(|v| v * v).sum::<f32>().sqrt();
    assert!((norm - 1.0).abs() > 0.05, "gated sums are not normalised: {norm}");
    let y = rep.apply(&x).unwrap();
    let err = (f64::from(y[0]) - 0.0).hypot(f64::from(y[1]) + 1.1);
    assert!(err < 0.3, "a training sentence decodes near its goal: {y:?}");
    let dir = tmp.path().join("gated");
    rep.save(&dir).unwrap();
    let mut back = Representation::load(&dir, &lib).unwrap();
    assert_eq!(back.apply(&x).unwrap(), y);
    // The saved decoder members are linear readouts, as configured.
    let member = dir.join(DECODER_DIR).join("seed-0").join("decoder.json");
    let meta = std::fs::read_to_string(&member).unwrap();
    assert!(meta.contains("\"blocks\": 0"), "{meta}");
    assert!(meta.contains("\"bounded\": true"), "{meta}");
    // Bounded: a word said thirty times casts thirty votes, and the goal still stays in the
    // box of the training goals (+-1.1 m), as every decode does.
    let loud = format!("Agent, go to the {}edge", "north ".repeat(30));
    let far = back.apply(&emb.embed(&[loud.as_str()]).unwrap().concat()).unwrap();
    for g in [&y[..2], &y[3..5], &far[..2]] {
        assert!(g.iter().all(|v| v.abs() <= 1.1 + 1e-6), "outside the training goals: {g:?}");
    }
    assert!(far[0] > 1.0, "thirty norths point north, to the box's edge: {far:?}");
    // Its pool keeps its vocabulary: a training sentence's words were all taught.
    let shares = emb.unseen_share(&[SENTENCES[0], "Agent, zebra giraffe to the north edge"]);
    let shares = shares.unwrap();
    assert!(shares[0] == 0.0 && shares[1] > 0.0, "{shares:?}");
    // Words the catalogue has in another spelling are read through the fitted words: a form
    // ("northern"), a slip ("nrth"), a closed compound ("northeast": "north east corner"
    // is a test phrase, so no fitted sentence spells it closed) and a letter the catalogue
    // abbreviates with ("NE corner" beside "north east corner"), and an abbreviation by
    // dropped letters ("btm"). Each decodes exactly as the catalogue's own words do.
    let pairs = [
        ("Agent, go to the northern edge", "Agent, go to the north edge"),
        ("Agent, go to the nrth edge", "Agent, go to the north edge"),
        ("Agent, go to the northeast corner", "Agent, go to the north east corner"),
        ("Agent, go to the W edge", "Agent, go to the west edge"),
        ("Agent, go to the btm edge", "Agent, go to the bottom edge"),
    ];
    for (said, meant) in pairs {
        let v = emb.embed(&[said, meant]).unwrap().concat();
        let (a, b) = (back.apply(&v[..384]).unwrap(), back.apply(&v[384..]).unwrap());
        assert!((a[0] - b[0]).abs() < 1e-4 && (a[1] - b[1]).abs() < 1e-4, "{said}: {a:?} {b:?}");
    }
    // ("go", of the test template, is the one word left unseen in both.)
    for (said, meant) in pairs {
        let unseen = emb.unseen_share(&[said, meant]).unwrap();
        assert_eq!(unseen[0], unseen[1], "{said} counts as the words it is read as");
        // And the plugin says so: it reports the words it read, the same for both.
        let words = emb.read_words(&[said, meant]).unwrap();
        assert_eq!(words[0], words[1], "{said} is read as {meant}");
    }
    // A word the vocabulary splits into pieces keeps its first ("thx": "th", "##x").
    let words = emb.read_words(&["Agent, go to the northeast corner, thx!"]).unwrap();
    assert_eq!(words[0], ["agent", "go", "to", "the", "north", "east", "corner", "th"]);

    // The table of initials travels with the saved stage: reopened from it alone, with no
    // cache, "W" still reads as "west".
    let registry = Registry::scan(&[]);
    let mut opts = cfg.embedder_options(None, back.pool());
    opts.no_cache = true;
    let mut saved = Embedder::open_with(&registry, &opts).unwrap();
    assert_eq!(saved.info().cache_key, rep.embedding_key());
    let v = saved.embed(&[pairs[3].0]).unwrap().concat();
    let (a, b) =
        (back.apply(&v).unwrap(), back.apply(&emb.embed(&[pairs[3].1]).unwrap().concat()).unwrap());
    assert!((a[0] - b[0]).abs() < 1e-4 && (a[1] - b[1]).abs() < 1e-4, "{a:?} {b:?}");
    // A table that cannot be written is that error, naming it; the cached pool is not taken
    // for damaged, so it is neither removed nor fitted again.
    let cached = rep.pool().unwrap().to_path_buf();
    let table = cached.join("initials.json");
    std::fs::remove_file(&table).unwrap();
    std::fs::create_dir_all(table.join("in-the-way")).unwrap();
    let weights = std::fs::read(cached.join("pool.safetensors")).unwrap();
    let (mut emb4, _) = open(&cfg, tmp.path());
    let e = Representation::fit(&cfg, &Catalogue::builtin(), &mut emb4, &lib).unwrap_err();
    assert!(e.to_string().contains("initials.json"), "{e}");
    assert_eq!(std::fs::read(cached.join("pool.safetensors")).unwrap(), weights);
}

#[test]
fn with_sense_the_encoder_rereads_exactly_the_flagged_sentences_that_lose_a_word_and_names_it() {
    use murmur_language::catalogue::Task;
    use murmur_language::{SentenceReader, TasksConfig};
    // The shipped stage's shape with CI-sized schedules, flags and the sense check.
    let cfg = RepresentationConfig::parse(
        "output = \"goal\"\n[encoder]\nlayers = [0]\n\
         [encoder.attention]\nepochs = 5\nhidden = 16\ngate = true\nblocks = 0\nunseen_weight = 0\n\
         [decoder]\nlr = 3e-3\nepochs = 40\nseeds = 2\nblocks = 0\nbounded = true\n\
         [flags]\nfolds = 2\n[sense]\nlayer = 3\n",
    )
    .unwrap();
    let tasks_cfg = TasksConfig { representation: Some(cfg.clone()), ..Default::default() };
    let registry = Registry::scan(&[]);
    let cat = Catalogue::builtin();
    let mut enc = SentenceReader::open(&registry, &tasks_cfg, &cat, None).unwrap();
    let stage = enc.stage().unwrap();
    let pool = stage.pool().unwrap().to_path_buf();
    let calibration = stage.calibration().unwrap().clone();
    assert!(pool.join("sense.json").is_file(), "the table is fitted with the pool");
    let mut plain =
        Embedder::open_with(&registry, &cfg.embedder_options(None, Some(&pool))).unwrap();
    let mut reader = plain.reopen(&cfg.encoder.to_reader_toml(&pool)).unwrap();
    let tasks: Vec<Task> = SENSE_SENTENCES
        .iter()
        .map(|s| Task { command: (*s).to_string(), goal: [0.0; 2] })
        .collect();
    let reading = enc.read(&tasks).unwrap();
    // The reader reads each in the catalogue's words (`plain`): so does this check.
    let said: Vec<String> =
        SENSE_SENTENCES.iter().map(|s| murmur_language::plain::plain(s).into_owned()).collect();
    let said: Vec<&str> = said.iter().map(String::as_str).collect();
    let first = enc.apply_stage(plain.embed(&said).unwrap().concat()).unwrap();
    let shares = plain.unseen_share(&said).unwrap();
    let words = plain.read_words(&said).unwrap();
    // The calibration learned place words from the training sentences as read: "north" says
    // north, "corner" both axes off the centre, a template's word nothing.
    let p = calibration.places.as_ref().expect("an encoder that reports words: place words");
    assert_eq!(p.words["north"].north, Some(1.1));
    assert_eq!(p.words["corner"].off_centre, Some(2));
    assert!(!p.words.contains_key("go") && !p.words.contains_key("the"), "{:?}", p.words);
    let doubts = calibration.place_doubts(&first, Some(&words));
    let mut changed = 0;
    for (i, s) in said.iter().enumerate() {
        let row = &first[i * 3..i * 3 + 3];
        let doubt = doubts.as_ref().map(|d| d[i]);
        let doubted = calibration.flags(f64::from(row[2]), Some(shares[i]), doubt);
        let again = reader.embed(&[s]).unwrap().concat();
        // Read differently = moved past float noise: one sentence alone and in a batch (or
        // from the cache) differ by ~1e-7 on some CPUs; a word left out moves it by ~1.
        let single = plain.embed(&[s]).unwrap().concat();
        let gap = again.iter().zip(&single).map(|(a, b)| (a - b).abs()).fold(0f32, f32::max);
        let differs = doubted && gap > 1e-4;
        let want = if differs { enc.apply_stage(again).unwrap() } else { row.to_vec() };
        let got = reading.table.vector(i);
        let close = got.iter().zip(&want).all(|(a, b)| (a - b).abs() < 1e-4);
        assert!(close, "{s:?} (doubted: {doubted}, read differently: {differs}): {got:?} {want:?}");
        // The plugin names what it left out; the vectors above are the independent check.
        let aside = &reading.set_aside[i];
        assert_eq!(!aside.is_empty(), differs, "{s:?}: {aside:?}");
        let words: Vec<String> =
            s.to_lowercase().split(|c: char| !c.is_alphanumeric()).map(str::to_string).collect();
        assert!(aside.iter().all(|w| words.contains(w)), "{s:?}: {aside:?} are not its words");
        changed += usize::from(differs);
    }
    assert!(
        changed > 0,
        "no sentence was both doubted and read differently: the test tests nothing"
    );
    // A stage with the check must have its table: loading one without it says what is missing.
    let dir = tempfile::tempdir().unwrap();
    enc.stage().unwrap().save(dir.path()).unwrap();
    let lib = registry.load(PluginKind::Encoder, "bert").unwrap();
    assert!(Representation::load(dir.path(), &lib).is_ok());
    std::fs::remove_file(dir.path().join(POOL_DIR).join("sense.json")).unwrap();
    let e = Representation::load(dir.path(), &lib).unwrap_err().to_string();
    assert!(e.contains("sense.json"), "{e}");
}
