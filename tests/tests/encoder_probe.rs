//! The latent-space probe on the real catalogue and the real MiniLM vectors: it learns the
//! training tasks, does better than knowing nothing on the test tasks, saves, and answers
//! "where does this sentence point?" through the library call the console uses.
#![allow(clippy::unwrap_used)] // test helpers: a panic is the failure report

use std::path::Path;

use murmur_language::catalogue::{Catalogue, Task};
use murmur_language::embedding::{Embedder, EmbedderOptions};
use murmur_language::probe::{
    score, GoalData, GoalDecoder, Manifest, ProbeError, ProbeSettings, SentenceLocator,
};
use murmur_policy_api::host::Registry;
use murmur_policy_api::PluginKind;

fn registry() -> Registry {
    let dir = murmur_e2e::plugin_dir();
    assert!(dir.join("libmurmur_encoder.so").is_file(), "`cargo build -p murmur-encoder` first");
    Registry::scan(&[dir])
}

fn embedder(reg: &Registry, cache: &Path, config: &str) -> Embedder {
    let opts = EmbedderOptions {
        cache_dir: Some(cache.into()),
        encoder_config: config.into(),
        ..Default::default()
    };
    Embedder::open_with(reg, &opts).unwrap()
}

fn manifest(e: &Embedder, cat: &Catalogue) -> Manifest {
    Manifest {
        format: 1,
        embedding_key: e.info().cache_key.clone(),
        model_id: e.model_id().into(),
        dim: e.dim(),
        seeds: vec![],
        lr: 0.0,
        epochs: 0,
        trained_on: cat.source().into(),
        train_tasks: cat.train().len(),
    }
}

fn commands(tasks: &[Task]) -> Vec<&str> {
    tasks.iter().map(|t| t.command.as_str()).collect()
}

#[test]
fn the_probe_learns_the_catalogue_and_the_locator_uses_it() {
    let reg = registry();
    let cache = tempfile::tempdir().unwrap();
    let mut emb = embedder(&reg, cache.path(), "");
    let cat = Catalogue::builtin();
    let x_train = emb.embed(&commands(cat.train())).unwrap().concat();
    let x_test = emb.embed(&commands(cat.test())).unwrap().concat();
    let goals: Vec<[f64; 2]> = cat.train().iter().map(|t| t.goal).collect();
    let lib = reg.load(PluginKind::Encoder, "bert").unwrap();
    let settings = ProbeSettings { epochs: 100, ..Default::default() };
    let (mut dec, reports) = GoalDecoder::fit(
        &lib,
        &settings,
        &[0, 1],
        GoalData { dim: emb.dim(), x: &x_train, goals: &goals },
        None,
        manifest(&emb, &cat),
    )
    .unwrap();
    assert_eq!(reports.len(), 2);
    let train = score("train", &mut dec, cat.train(), &x_train).unwrap();
    let test = score("test", &mut dec, cat.test(), &x_test).unwrap();
    // Goals are 1.1-1.56 m from the centre: a probe that learned nothing is ~1.3 m off.
    assert!(train.mean_m < 0.1, "train error {:.3} m", train.mean_m);
    assert!(test.mean_m < 1.0, "test error {:.3} m", test.mean_m);
    // The held-out location with a seen template is the easy test case (PyTorch, trained
    // longer: 0.04 m).
    let reach =
        test.per_task.iter().find(|t| t.command == "Agent, reach the north east corner").unwrap();
    assert!(reach.mean_error_m < 0.5, "{reach:?}");
    assert_eq!(train.per_seed_mean_m.len(), 2);

    let dir = cache.path().join("probe");
    dec.save(&dir).unwrap();
    let mut loc = SentenceLocator::with_embedder(&reg, emb, Some(&dir)).unwrap();
    let e = loc.locate("Agent, navigate to the north west corner").unwrap();
    assert!((e.goal[0] - 1.1).abs() < 0.3 && (e.goal[1] + 1.1).abs() < 0.3, "{e:?}");
    assert!(e.spread_m.is_finite() && e.spread_m < 0.3, "{e:?}");
    let many = loc
        .locate_many(&["Agent, travel to the south edge", "Agent, move to the east edge"])
        .unwrap();
    assert!(many[0].goal[0] < -0.8 && many[1].goal[1] > 0.8, "{many:?}");

    // A probe trained on other vectors is refused, with what to do.
    let cls = embedder(&reg, cache.path(), "pooling = \"cls\"");
    let err = SentenceLocator::with_embedder(&reg, cls, Some(&dir)).unwrap_err();
    assert!(matches!(err, ProbeError::OtherEncoder { .. }), "{err}");
    assert!(err.to_string().contains("murmur probe"), "{err}");
    let empty = cache.path().join("nothing-here");
    let err = SentenceLocator::with_embedder(&reg, embedder(&reg, cache.path(), ""), Some(&empty))
        .unwrap_err();
    assert!(
        err.to_string().contains("no trained goal probe")
            && err.to_string().contains("murmur probe"),
        "{err}"
    );
}
