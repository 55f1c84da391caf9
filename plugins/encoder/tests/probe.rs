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
