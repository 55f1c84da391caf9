//! The probe learns a mapping, is reproducible from its seed, and survives save/load.
#![allow(clippy::unwrap_used)] // test helpers: a panic is the failure report

mod common;

use murmur_policy_api::encoder::ProbeDataView;
use murmur_policy_api::host::ProbeInstance;
use rand::{Rng, SeedableRng};

/// Points on a noisy 2-D function of random 16-d inputs: y = (x0 + x1, x2 - x3) * 0.5.
fn data(n: usize, seed: u64) -> (Vec<f32>, Vec<f32>) {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let x: Vec<f32> = (0..n * 16).map(|_| rng.gen_range(-1.0..1.0)).collect();
    let y = x.chunks(16).flat_map(|r| [(r[0] + r[1]) * 0.5, (r[2] - r[3]) * 0.5]).collect();
    (x, y)
}

fn view<'a>(x: &'a [f32], y: &'a [f32], vx: &'a [f32], vy: &'a [f32]) -> ProbeDataView<'a> {
    ProbeDataView { in_dim: 16, out_dim: 2, x, y, val_x: vx, val_y: vy }
}

#[test]
fn fits_generalises_reproduces_and_round_trips() {
    let lib = common::library();
    let (x, y) = data(256, 1);
    let (vx, vy) = data(64, 2);
    let cfg = "epochs = 60\nhidden = 64\nseed = 7";
    let (mut p, report) = ProbeInstance::fit(&lib, cfg, &view(&x, &y, &vx, &vy)).unwrap();
    assert_eq!((p.in_dim(), p.out_dim()), (16, 2));
    let r: serde_json::Value = serde_json::from_str(&report).unwrap();
    let val = r["val_mean_dist"].as_array().unwrap();
    let last = val.last().unwrap().as_f64().unwrap();
    // Targets have a mean norm of ~0.5 (what predicting zero scores); a probe that learned
    // nothing stays there.
    assert!(last < 0.25, "validation error {last}");
    assert!(r["final_train_mean_dist"].as_f64().unwrap() < 0.1, "{report}");
    // Same seed, same probe; another seed, another one.
    let (mut q, _) = ProbeInstance::fit(&lib, cfg, &view(&x, &y, &[], &[])).unwrap();
    let (mut other, _) =
        ProbeInstance::fit(&lib, "epochs = 60\nhidden = 64\nseed = 8", &view(&x, &y, &[], &[]))
            .unwrap();
    let (a, b, c) = (p.predict(&vx).unwrap(), q.predict(&vx).unwrap(), other.predict(&vx).unwrap());
    assert_eq!(a, b);
    assert_ne!(a, c);
    // A row alone goes through the plugin's plain path (f16 weights), the 64-row batch
    // through candle (f32): the same decoder, to the weights' rounding.
    for (r, row) in vx.chunks(16).enumerate().take(8) {
        let one = p.predict(row).unwrap();
        for (g, w) in one.iter().zip(&a[r * 2..r * 2 + 2]) {
            assert!((g - w).abs() < 1e-3 * (1.0 + w.abs()), "row {r}: {g} vs {w}");
        }
    }
    let dir = tempfile::tempdir().unwrap();
    p.save(dir.path().to_str().unwrap()).unwrap();
    let mut loaded = ProbeInstance::load(&lib, dir.path().to_str().unwrap()).unwrap();
    assert_eq!(loaded.predict(&vx).unwrap(), a);
    let d: serde_json::Value = serde_json::from_str(&loaded.describe().unwrap()).unwrap();
    assert_eq!(d["config"]["hidden"], 64);
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let lib = common::library();
    let (x, y) = data(8, 1);
    let e = ProbeInstance::fit(&lib, "", &view(&x, &y[..3], &[], &[])).unwrap_err().to_string();
    assert!(e.contains("probe data"), "{e}");
    let e = ProbeInstance::fit(&lib, "epoch = 3", &view(&x, &y, &[], &[])).unwrap_err().to_string();
    assert!(e.contains("probe") && e.contains("epoch"), "{e}");
    let e = ProbeInstance::fit(&lib, "lr = -1.0", &view(&x, &y, &[], &[])).unwrap_err().to_string();
    assert!(e.contains("lr -1"), "{e}");
    let (mut p, _) = ProbeInstance::fit(&lib, "epochs = 1", &view(&x, &y, &[], &[])).unwrap();
    let e = p.predict(&x[..5]).unwrap_err().to_string();
    assert!(e.contains("do not fit widths 16 -> 2"), "{e}");
    let dir = tempfile::tempdir().unwrap();
    let e = ProbeInstance::load(&lib, dir.path().to_str().unwrap()).unwrap_err().to_string();
    assert!(e.contains("decoder.json") && e.contains("missing"), "{e}");
    p.save(dir.path().to_str().unwrap()).unwrap();
    std::fs::write(dir.path().join("decoder.safetensors"), "garbage").unwrap();
    let e = ProbeInstance::load(&lib, dir.path().to_str().unwrap()).unwrap_err().to_string();
    assert!(e.contains("decoder.safetensors") && e.contains("not a safetensors file"), "{e}");
}

/// Clamp row-major 2-wide `v` to the per-column range of `y`.
fn clamped_to_range_of(v: &[f32], y: &[f32]) -> Vec<f32> {
    let col = |j: usize| y.iter().skip(j).step_by(2).copied();
    let lo = [0, 1].map(|j| col(j).fold(f32::INFINITY, f32::min));
    let hi = [0, 1].map(|j| col(j).fold(f32::NEG_INFINITY, f32::max));
    v.chunks(2).flat_map(|r| [r[0].clamp(lo[0], hi[0]), r[1].clamp(lo[1], hi[1])]).collect()
}

#[test]
fn a_bounded_probe_predicts_the_unbounded_one_clamped_to_its_training_targets() {
    let lib = common::library();
    let (x, y) = data(256, 1);
    // Inputs three times as far out as any training input: raw outputs leave the range.
    let (vx, vy) = data(64, 2);
    let far: Vec<f32> = vx.iter().map(|v| v * 3.0).collect();
    let inside = clamped_to_range_of(&vy, &y);
    let base = "epochs = 40\nhidden = 32\nseed = 3";
    let fit = |cfg: &str| ProbeInstance::fit(&lib, cfg, &view(&x, &y, &far, &inside)).unwrap();
    let (mut raw, raw_report) = fit(base);
    let (mut bounded, report) = fit(&format!("{base}\nbounded = true"));
    let (r, b) = (raw.predict(&far).unwrap(), bounded.predict(&far).unwrap());
    assert_ne!(r, clamped_to_range_of(&r, &y), "the raw probe stays inside: no test");
    // Training is the same (same seed, loss on raw outputs); only the prediction is clamped.
    assert_eq!(b, clamped_to_range_of(&r, &y));
    // One row at a time goes through the plain path (f16 weights): clamped as well.
    for row in far.chunks(16) {
        let one = raw.predict(row).unwrap();
        assert_eq!(bounded.predict(row).unwrap(), clamped_to_range_of(&one, &y));
    }
    // The report scores what it predicts: never worse towards targets inside the box.
    let last = |rep: &str| {
        let v: serde_json::Value = serde_json::from_str(rep).unwrap();
        v["val_mean_dist"].as_array().unwrap().last().unwrap().as_f64().unwrap()
    };
    assert!(last(&report) < last(&raw_report), "{report} vs {raw_report}");
    let dir = tempfile::tempdir().unwrap();
    bounded.save(dir.path().to_str().unwrap()).unwrap();
    let mut loaded = ProbeInstance::load(&lib, dir.path().to_str().unwrap()).unwrap();
    assert_eq!(loaded.predict(&far).unwrap(), b);
    let d: serde_json::Value = serde_json::from_str(&loaded.describe().unwrap()).unwrap();
    assert_eq!(d["config"]["bounded"], true);
    assert_eq!(d["bounds"]["lo"].as_array().unwrap().len(), 2);
    // A decoder.json that says bounded but lost its box is refused, naming the file.
    let meta = dir.path().join("decoder.json");
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&meta).unwrap()).unwrap();
    v.as_object_mut().unwrap().remove("bounds");
    std::fs::write(&meta, v.to_string()).unwrap();
    let e = ProbeInstance::load(&lib, dir.path().to_str().unwrap()).unwrap_err().to_string();
    assert!(e.contains("decoder.json") && e.contains("no bounds"), "{e}");
}
