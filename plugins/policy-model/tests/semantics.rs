//! Dueling head, ensemble min, Polyak averaging, warm-up, the acting path.

mod common;

use candle_core::{Device, Tensor};
use common::{random, small_config, Batch};
use murmur_objectives::MeanQ;
use murmur_policy_model::objective::Native;
use murmur_policy_model::target::polyak_average;
use murmur_policy_model::GraphQModel;

#[test]
fn dueling_head_is_value_plus_centred_advantage() {
    let model = GraphQModel::new(small_config("")).expect("model");
    let mut net = model.online().clone();
    // Member 0: value row 0 weights pick feature 0; advantages pick features 1..=5.
    let (e, a1, h) = (2, 6, 16);
    let mut w = vec![0f32; e * a1 * h];
    for m in 0..e {
        for r in 0..a1 {
            w[(m * a1 + r) * h + r] = 1.0 + m as f32;
        }
    }
    net.head_weight = Tensor::from_vec(w, (e, a1, h), &Device::Cpu).expect("w");
    net.head_bias = Tensor::from_vec(vec![0.5f32; e * a1], (e, a1), &Device::Cpu).expect("b");
    let x: Vec<f32> = random(e * 3 * h, 2.0, 11);
    let q = net
        .dueling(&Tensor::from_vec(x.clone(), (e, 3, h), &Device::Cpu).expect("x"))
        .expect("head");
    let q = q.to_vec3::<f32>().expect("vec");
    for m in 0..e {
        for r in 0..3 {
            let f = |k: usize| (1.0 + m as f32) * x[(m * 3 + r) * h + k] + 0.5;
            let adv: Vec<f32> = (1..=5).map(f).collect();
            let mean = adv.iter().sum::<f32>() / 5.0;
            for a in 0..5 {
                let want = f(0) + adv[a] - mean;
                assert!((q[m][r][a] - want).abs() < 1e-5, "member {m} row {r} action {a}");
            }
        }
    }
}

#[test]
fn q_values_are_the_ensemble_min_and_the_acting_path_matches_candle() {
    // The f32 acting path is exact; bf16 has its own tolerance test (act_precision.rs).
    let mut model =
        GraphQModel::new(small_config("seed = 5\nact_precision = \"f32\"")).expect("model");
    let b = Batch::random(2, 3, 5, 8);
    let all = model.q_all(&b.obs, &b.tasks, 2, 3).expect("all").to_vec3::<f32>().expect("vec");
    let mut out = vec![0.0; 30];
    model.q_values(&b.obs, &b.tasks, 2, 3, &mut out).expect("q");
    assert_ne!(all[0], all[1], "members must differ for the test to mean anything");
    for r in 0..6 {
        for a in 0..5 {
            let want = all[0][r][a].min(all[1][r][a]);
            assert!(
                (out[r * 5 + a] - want).abs() < 1e-5,
                "row {r} action {a}: {} vs {want}",
                out[r * 5 + a]
            );
        }
    }
    // Second call hits the task cache and must give the same numbers.
    let mut again = vec![0.0; 30];
    model.q_values(&b.obs, &b.tasks, 2, 3, &mut again).expect("q");
    assert_eq!(out, again);
    let distinct: std::collections::HashSet<Vec<u32>> =
        b.tasks.chunks_exact(6).map(|t| t.iter().map(|x| x.to_bits()).collect()).collect();
    assert_eq!(model.cached_tasks(), distinct.len(), "one cache entry per distinct task vector");
}

#[test]
fn polyak_average_math() {
    let mut t = vec![1.0, 2.0, -4.0];
    polyak_average(&mut t, &[3.0, 2.0, 0.0], 0.25);
    assert_eq!(t, vec![1.5, 2.0, -3.0]);
}

#[test]
fn target_follows_online_by_polyak_after_a_step() {
    let mut model =
        GraphQModel::new(small_config("polyak = 0.1\nlr = 0.01\nwarmup = 0")).expect("model");
    let before: Vec<f32> =
        model.target().tensors()["q.block1.weight"].flatten_all().expect("f").to_vec1().expect("v");
    let mut b = Batch::random(4, 2, 5, 3);
    b.rewards = random(8, 1.0, 4);
    model.train_step(&b.view(), &Native(MeanQ {})).expect("step");
    let online: Vec<f32> =
        model.online().blocks[0].weight.flatten_all().expect("f").to_vec1().expect("v");
    let after: Vec<f32> =
        model.target().tensors()["q.block1.weight"].flatten_all().expect("f").to_vec1().expect("v");
    assert_ne!(before, online, "the update must move the online weights");
    for ((t0, o), t1) in before.iter().zip(&online).zip(&after) {
        assert!((t1 - (0.9 * t0 + 0.1 * o)).abs() < 1e-6);
    }
}

#[test]
fn learning_rate_warms_up_linearly() {
    let model = GraphQModel::new(small_config("lr = 0.001\nwarmup = 4")).expect("model");
    let lrs: Vec<f64> = (1..=6).map(|s| model.lr_at(s)).collect();
    let want = [0.00025, 0.0005, 0.00075, 0.001, 0.001, 0.001];
    for (a, b) in lrs.iter().zip(want) {
        assert!((a - b).abs() < 1e-12, "{lrs:?}");
    }
}

#[test]
fn bad_inputs_are_refused_with_the_reason() {
    let mut model = GraphQModel::new(small_config("")).expect("model");
    let mut b = Batch::random(2, 2, 5, 1);
    b.actions[0] = 9;
    let e = model.train_step(&b.view(), &Native(MeanQ {})).expect_err("action out of range");
    assert!(e.to_string().contains("action 9"), "{e}");
    let mut out = vec![0.0; 10];
    let e = model.q_values(&[0.0; 3], &[0.0; 6], 1, 2, &mut out).expect_err("short obs");
    assert!(e.to_string().contains("observation"), "{e}");
}

/// More rows than the acting path takes go through candle; the result is the same min.
#[test]
fn large_batches_use_candle_with_the_same_result() {
    let mut model = GraphQModel::new(small_config("seed = 9")).expect("model");
    let b = Batch::random(20, 2, 5, 21);
    let all = model.q_all(&b.obs, &b.tasks, 20, 2).expect("all").to_vec3::<f32>().expect("vec");
    let mut out = vec![0.0; 40 * 5];
    model.q_values(&b.obs, &b.tasks, 20, 2, &mut out).expect("q");
    for (i, v) in out.iter().enumerate() {
        assert_eq!(*v, all[0][i / 5][i % 5].min(all[1][i / 5][i % 5]));
    }
}
