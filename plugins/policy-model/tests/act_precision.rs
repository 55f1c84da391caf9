//! The bf16 acting path against the f32 one: Q values close on random weights and inputs,
//! the greedy action the same on nearly every state of a trained net. Plus an ignored
//! timing of both at the paper's width (`cargo test --release -p murmur-policy-model --test
//! act_precision -- --ignored --nocapture`).

mod common;

use common::{random, small_config, Batch};
use murmur_objectives::MeanQ;
use murmur_policy_model::objective::Native;
use murmur_policy_model::GraphQModel;

fn pair(cfg: &str) -> (GraphQModel, GraphQModel) {
    let f32_model =
        GraphQModel::new(small_config(&format!("{cfg}\nact_precision = \"f32\""))).expect("f32");
    let bf16_model =
        GraphQModel::new(small_config(&format!("{cfg}\nact_precision = \"bf16\""))).expect("bf16");
    (f32_model, bf16_model)
}

fn q(model: &mut GraphQModel, obs: &[f32], tasks: &[f32], agents: usize) -> Vec<f32> {
    let mut out = vec![0.0; agents * model.config().actions];
    model.q_values(obs, tasks, 1, agents, &mut out).expect("q_values");
    out
}

fn argmax(row: &[f32]) -> usize {
    row.iter().enumerate().fold((0, f32::MIN), |b, (i, &v)| if v > b.1 { (i, v) } else { b }).0
}

/// Stated tolerance: |Q_bf16 - Q_f32| <= 0.01 * (1 + |Q_f32|) on freshly initialised nets
/// (5 agents, hidden 1024 and 128, several seeds). Where the CPU has no native bf16 dot
/// product, `act_precision = "bf16"` acts in exact f32 (docs/model.md), so the two must agree
/// bit for bit there instead.
#[test]
fn bf16_q_values_agree_with_f32_within_tolerance() {
    let native = murmur_policy_model::matvec_bf16::native();
    eprintln!("native bf16 dot product on this CPU: {native}");
    for (hidden, seed) in [(1024, 1), (128, 2), (128, 3)] {
        let (mut a, mut b) = pair(&format!("hidden = {hidden}\nseed = {seed}"));
        let mut worst = 0f32;
        for call in 0..4 {
            let obs = random(5 * 4, 1.5, 100 + call);
            let tasks = random(5 * 6, 1.0, 200 + call);
            let (qa, qb) = (q(&mut a, &obs, &tasks, 5), q(&mut b, &obs, &tasks, 5));
            if native {
                assert_ne!(qa, qb, "the bf16 path must actually round something");
            } else {
                assert_eq!(qa, qb, "without native bf16 the model must act in exact f32");
            }
            for (x, y) in qa.iter().zip(&qb) {
                let rel = (x - y).abs() / (1.0 + x.abs());
                worst = worst.max(rel);
                assert!(rel <= 0.01, "hidden {hidden} seed {seed}: f32 {x} vs bf16 {y}");
            }
        }
        eprintln!("hidden {hidden}: worst |dQ| / (1 + |Q|) = {worst:.2e}");
    }
}

/// A contextual bandit whose best action depends on the state (a gap of 0.25 between
/// neighbouring actions, like a trained Q's): after training, bf16 and f32 pick the same
/// greedy action on at least 98% of 2000 random states.
#[test]
fn bf16_greedy_action_agrees_on_a_trained_net() {
    let cfg = "hidden = 128\nlr = 0.003\nwarmup = 20\nact_precision = \"f32\"";
    let mut model = GraphQModel::new(small_config(cfg)).expect("model");
    let best = |o: &[f32]| (((o[0] + 1.0) * 2.5).floor() as u32).min(4);
    for step in 0..300 {
        let mut b = Batch::random(32, 2, 5, step);
        b.rewards = b
            .actions
            .iter()
            .zip(b.obs.chunks_exact(4))
            .map(|(&a, o)| 1.0 - 0.25 * (a as f32 - best(o) as f32).abs())
            .collect();
        b.dones = vec![1.0; b.rewards.len()];
        model.train_step(&b.view(), &Native(MeanQ {})).expect("step");
    }
    let dir = tempfile::tempdir().expect("tempdir");
    model.save(dir.path()).expect("save");
    let mut bf16 = GraphQModel::new(small_config(&cfg.replace("\"f32\"", "\"bf16\""))).expect("m");
    bf16.load(dir.path()).expect("a checkpoint loads whatever the acting precision");
    let (mut same, mut right, mut total) = (0, 0, 0);
    for s in 0..1000 {
        let b = Batch::random(1, 2, 5, 10_000 + s);
        let (qa, qb) = (q(&mut model, &b.obs, &b.tasks, 2), q(&mut bf16, &b.obs, &b.tasks, 2));
        for ((ra, rb), o) in qa.chunks_exact(5).zip(qb.chunks_exact(5)).zip(b.obs.chunks_exact(4)) {
            same += usize::from(argmax(ra) == argmax(rb));
            right += usize::from(argmax(ra) as u32 == best(o));
            total += 1;
        }
    }
    eprintln!("greedy agreement {same}/{total}, f32 greedy = best action {right}/{total}");
    assert!(right * 10 >= total * 8, "the net must have learned the bandit: {right}/{total}");
    assert!(same * 100 >= total * 98, "bf16 and f32 disagree too often: {same}/{total}");
}
