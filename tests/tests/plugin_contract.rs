//! The plugin contract end to end: real libraries loaded with libloading, checked, called.
#![allow(clippy::unwrap_used)] // test helpers: a panic is the failure report

use std::path::Path;
use std::process::Command;

use murmur_e2e::{build_out_of_tree, fixture_dir, fixture_lib, plugin_dir, plugin_lib};
use murmur_policy_api::host::{LoadError, ObjectiveInstance, PluginLibrary};
use murmur_policy_api::PluginKind;

fn objective(crate_name: &str, config: &str) -> ObjectiveInstance {
    let lib = PluginLibrary::open(&plugin_lib(crate_name)).unwrap();
    assert_eq!(lib.info().kind, Ok(PluginKind::Objective));
    ObjectiveInstance::create(&lib, config).unwrap()
}

// Two rows of three actions, chosen so that max, mean and softmax differ.
const Q: [f32; 6] = [1.0, 2.0, 3.0, -1.0, 0.0, 4.0];

#[test]
fn max_q_and_mean_q_compute_hand_values() {
    assert_eq!(objective("murmur_objective_max_q", "").next_value(&Q, 2, 3).unwrap(), [3.0, 4.0]);
    let mean = objective("murmur_objective_mean_q", "").next_value(&Q, 2, 3).unwrap();
    assert!((mean[0] - 2.0).abs() < 1e-6 && (mean[1] - 1.0).abs() < 1e-6, "{mean:?}");
}

#[test]
fn soft_q_through_the_library_matches_the_formula_and_its_limits() {
    let v = objective("murmur_objective_soft_q", "tau = 1.0").next_value(&Q, 2, 3).unwrap();
    for (row, got) in Q.chunks(3).zip(v) {
        let w: Vec<f64> = row.iter().map(|&q| f64::from(q).exp()).collect();
        let want =
            row.iter().zip(&w).map(|(&q, w)| f64::from(q) * w).sum::<f64>() / w.iter().sum::<f64>();
        assert!((f64::from(got) - want).abs() < 1e-5, "{got} vs {want}");
    }
    let cold = objective("murmur_objective_soft_q", "tau = 1e-6").next_value(&Q, 2, 3).unwrap();
    assert_eq!(cold, [3.0, 4.0]);
    let hot = objective("murmur_objective_soft_q", "tau = inf").next_value(&Q, 2, 3).unwrap();
    assert!((hot[0] - 2.0).abs() < 1e-6 && (hot[1] - 1.0).abs() < 1e-6);
    let huge = objective("murmur_objective_soft_q", "").next_value(&[3e38, -3e38], 1, 2).unwrap();
    assert!(huge[0].is_finite());
}

#[test]
fn cql_has_a_regulariser_with_the_right_gradient() {
    let cql = objective("murmur_objective_cql", "alpha = 1.0");
    assert!(cql.has_regularizer());
    assert!(!objective("murmur_objective_soft_q", "").has_regularizer());
    let (value, grad) = cql.regularizer(&Q, 2, 3, &[0, 2]).unwrap();
    let lse = |r: &[f32]| r.iter().map(|&q| f64::from(q).exp()).sum::<f64>().ln();
    let want = ((lse(&Q[..3]) - 1.0) + (lse(&Q[3..]) - 4.0)) / 2.0;
    assert!((f64::from(value) - want).abs() < 1e-5);
    // Gradients of each row sum to zero (softmax minus one-hot), scaled by alpha / rows.
    for g in grad.chunks(3) {
        assert!(g.iter().sum::<f32>().abs() < 1e-6);
    }
    assert!(grad[0] < 0.0 && grad[5] < 0.0, "data actions are pushed up: {grad:?}");
    let e = cql.regularizer(&Q, 2, 3, &[0, 7]).unwrap_err();
    assert!(e.message.contains("out of range"), "{e}");
}

#[test]
fn bad_config_is_an_error_not_a_crash() {
    let lib = PluginLibrary::open(&plugin_lib("murmur_objective_soft_q")).unwrap();
    let e = ObjectiveInstance::create(&lib, "tau = 0.0").unwrap_err().to_string();
    assert!(e.contains("soft-q") && e.contains("tau"), "{e}");
    let e = ObjectiveInstance::create(&lib, "temprature = 1").unwrap_err().to_string();
    assert!(e.contains("unknown field"), "{e}");
}

#[test]
fn a_plugin_for_another_contract_is_refused_naming_each_mismatch() {
    let e = PluginLibrary::open(&fixture_lib("murmur_fixture_plugin_bad_contract")).unwrap_err();
    let LoadError::Incompatible { name, mismatches, .. } = &e else { panic!("{e}") };
    assert_eq!(name, "bad-contract");
    let fields: Vec<_> = mismatches.iter().map(|m| m.field).collect();
    assert_eq!(fields, ["contract", "policy-api"]);
    let msg = e.to_string();
    assert!(msg.contains("built for contract v999, host speaks v1"), "{msg}");
    assert!(msg.contains("built for policy-api 9.0.0, host speaks 0.1.0"), "{msg}");
}

#[test]
fn a_panicking_plugin_returns_errors_and_the_host_keeps_running() {
    let lib = PluginLibrary::open(&fixture_lib("murmur_fixture_plugin_panics")).unwrap();
    let e = ObjectiveInstance::create(&lib, "panic").unwrap_err().to_string();
    assert!(e.contains("plugin panicked: asked to panic in new"), "{e}");
    let obj = ObjectiveInstance::create(&lib, "").unwrap();
    for _ in 0..3 {
        let e = obj.next_value(&Q, 2, 3).unwrap_err();
        assert!(e.message.contains("deliberate panic in next_value"), "{e}");
    }
    // Still alive and other plugins still work.
    assert_eq!(objective("murmur_objective_max_q", "").next_value(&Q, 2, 3).unwrap(), [3.0, 4.0]);
}

#[test]
fn an_encoder_built_before_an_entry_was_appended_keeps_the_older_entries_and_is_refused_the_new_by_name(
) {
    use murmur_policy_api::host::{EncoderInstance, InstanceError};
    let lib = PluginLibrary::open(&fixture_lib("murmur_fixture_plugin_old_encoder")).unwrap();
    let mut enc = EncoderInstance::create(&lib, "", "").unwrap();
    assert_eq!(enc.encode(&["a", "b"]).unwrap(), [1.0; 8]);
    assert_eq!(enc.unseen_share(&["a", "b"]).unwrap(), [0.25, 0.25]);
    let e = enc.set_aside(&["a"]).unwrap_err();
    let InstanceError::Load(LoadError::TableTooSmall { name, found, needed, .. }) = &e else {
        panic!("{e}")
    };
    assert_eq!(name, "old-encoder");
    assert!(found < needed, "{e}");
    let msg = e.to_string();
    assert!(msg.contains("plugin `old-encoder` has a") && msg.contains("rebuild it"), "{msg}");
    let e = enc.read_words(&["a"]).unwrap_err();
    assert!(matches!(e, InstanceError::Load(LoadError::TableTooSmall { .. })), "{e}");
}

#[test]
fn things_that_are_not_plugins_give_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let text = dir.path().join("libnotes.so");
    std::fs::write(&text, "just text").unwrap();
    let e = PluginLibrary::open(&text).unwrap_err();
    assert!(matches!(e, LoadError::NotALibrary { .. }), "{e}");
    let e = PluginLibrary::open(&dir.path().join("libmissing.so")).unwrap_err();
    assert!(e.to_string().ends_with("libmissing.so: no such file"), "{e}");
    let e = PluginLibrary::open(&fixture_lib("murmur_fixture_plugin_no_entry")).unwrap_err();
    assert!(e.to_string().contains("no `murmur_plugin_entry` symbol"), "{e}");
    // The entry's name exported as data: refused by name before anything is called (calling
    // it would crash this process).
    let e = PluginLibrary::open(&fixture_lib("murmur_fixture_plugin_data_entry")).unwrap_err();
    let LoadError::EntryNotCode { kind, .. } = &e else { panic!("{e}") };
    assert_eq!(kind, "Data", "{e}");
    assert!(e.to_string().contains("as Data, not as a function"), "{e}");
}

#[test]
fn a_plugin_of_the_wrong_kind_is_refused_by_the_typed_loader() {
    let lib = PluginLibrary::open(&plugin_lib("murmur_objective_max_q")).unwrap();
    let e = murmur_policy_api::host::ModelInstance::create(&lib, "").unwrap_err().to_string();
    assert!(e.contains("is a objective plugin, expected a policy-model plugin"), "{e}");
}

fn murmur(args: &[&str]) -> std::process::Output {
    Command::new(plugin_dir().join("murmur"))
        .args(args)
        .output()
        .expect("run murmur (cargo build --workspace first)")
}

#[test]
fn murmur_plugins_lists_names_kinds_versions_paths_and_refusals() {
    let fixtures = fixture_dir().to_str().unwrap();
    let out = murmur(&["plugins", "--json", "--plugin-path", fixtures]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let rows: Vec<serde_json::Value> = serde_json::from_slice(&out.stdout).unwrap();
    let find = |name: &str| rows.iter().find(|r| r["name"] == name).cloned();
    for name in ["max-q", "mean-q", "soft-q", "cql"] {
        let r = find(name).unwrap_or_else(|| panic!("{name} not listed: {rows:?}"));
        assert_eq!(r["kind"], "objective");
        assert_eq!(r["contract"], 1);
        assert!(r["path"].as_str().unwrap().ends_with(".so"));
    }
    let refused =
        rows.iter().find(|r| r["path"].as_str().unwrap().contains("bad_contract")).unwrap();
    assert_eq!(refused["ok"], false);
    assert!(refused["error"].as_str().unwrap().contains("contract v999"));
}

/// The template crate is what a plugin author copies: it must build as its own cargo project
/// against policy-api and load into the host.
#[test]
fn the_out_of_tree_template_builds_and_loads() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    let manifest = root.join("plugins/template-objective/Cargo.toml");
    let out = build_out_of_tree(&manifest, &plugin_dir().join("template-objective"));
    let so = out.join("libmurmur_objective_median_q.so");
    let lib = PluginLibrary::open(&so).unwrap();
    assert_eq!(lib.info().name, "median-q");
    let obj = ObjectiveInstance::create(&lib, "").unwrap();
    assert_eq!(obj.next_value(&[5.0, -9.0, 1.0, 2.0], 1, 4).unwrap(), [1.5]);
    // And `murmur plugins` finds it through --plugin-path.
    let dir = so.parent().unwrap().to_str().unwrap();
    let out = murmur(&["plugins", "--json", "--plugin-path", dir]);
    let rows: Vec<serde_json::Value> = serde_json::from_slice(&out.stdout).unwrap();
    assert!(rows.iter().any(|r| r["name"] == "median-q" && r["ok"] == true), "{rows:?}");
}
