//! Training learns a known Q, a regulariser's gradient reaches the network, runs are
//! deterministic.

mod common;

use common::{probe_q, small_config, Batch};
use murmur_objectives::{Cql, MeanQ};
use murmur_policy_model::objective::Native;
use murmur_policy_model::GraphQModel;

/// One-step bandit: done = 1, reward depends on the action only, so Q(s, a) must converge to
/// the reward of a, whatever the state or task.
#[test]
fn one_step_bandit_q_converges_to_the_reward() {
    let reward = |a: u32| 0.25 * a as f32 - 0.5;
    let mut model =
        GraphQModel::new(small_config("lr = 0.003\nwarmup = 20\nhidden = 32")).expect("model");
    let mut first = None;
    let mut last = 0.0;
    for step in 0..400 {
        let mut b = Batch::random(32, 2, 5, step);
        b.rewards = b.actions.iter().map(|&a| reward(a)).collect();
        b.dones = vec![1.0; b.rewards.len()];
        let m = model.train_step(&b.view(), &Native(MeanQ {})).expect("step");
        first.get_or_insert(m.td_loss);
        last = m.td_loss;
    }
    let first = first.unwrap_or_default();
    assert!(last < first * 0.05, "TD loss must fall: {first} -> {last}");
    let q = probe_q(&mut model);
    for (i, v) in q.iter().enumerate() {
        let want = reward((i % 5) as u32);
        assert!((v - want).abs() < 0.05, "Q[{i}] = {v}, reward {want}");
    }
}

/// CQL pushes down the actions the data never takes: with every reward zero and the data
/// always choosing action 2, action 2 ends up with the highest Q.
#[test]
fn regulariser_gradient_reaches_the_network() {
    let mut model = GraphQModel::new(small_config("lr = 0.003\nwarmup = 0")).expect("model");
    let cql = Native(Cql { alpha: 1.0 });
    let mut reg = Vec::new();
    for step in 0..60 {
        let mut b = Batch::random(16, 2, 5, step);
        b.actions = vec![2; b.actions.len()];
        b.dones = vec![1.0; b.dones.len()];
        let m = model.train_step(&b.view(), &cql).expect("step");
        reg.push(m.reg.expect("CQL reports its regulariser"));
    }
    assert!(reg[59] < reg[0], "regulariser must fall: {} -> {}", reg[0], reg[59]);
    let q = probe_q(&mut model);
    for row in q.chunks_exact(5) {
        let best = row
            .iter()
            .enumerate()
            .fold((0, f32::MIN), |b, (i, &v)| if v > b.1 { (i, v) } else { b });
        assert_eq!(best.0, 2, "{row:?}");
    }
}

fn run(seed: u64, steps: u64) -> Vec<f32> {
    let mut model =
        GraphQModel::new(small_config(&format!("seed = {seed}\nlr = 0.001"))).expect("model");
    for step in 0..steps {
        let mut b = Batch::random(8, 3, 5, 100 + step);
        b.rewards = b.obs.iter().step_by(4).copied().collect();
        model.train_step(&b.view(), &Native(MeanQ {})).expect("step");
    }
    probe_q(&mut model)
}

#[test]
fn same_seed_same_q_after_training() {
    let (a, b) = (run(3, 5), run(3, 5));
    assert_eq!(a, b, "same seed and batches must give bit-identical Q");
    assert_ne!(a, run(4, 5), "another seed must give other weights");
}
