//! The evaluation loop with scripted policies (no plugins): a goal-seeking oracle must succeed
//! and a policy that stands still must fail, in both simulators.
#![allow(clippy::unwrap_used)] // test helpers: a panic is the failure report

use murmur_console::collect::SimLink;
use murmur_dataset::actions;
use murmur_dataset::{load, DatasetWriter, Meta, Session};
use murmur_language::TaskTable;
use murmur_pipeline::evaluation::{
    evaluate, plot_trajectories, EvalSettings, GoalDraw, LearnedSim, LinearDynamics, RobotSim,
    Simulator,
};
use murmur_pipeline::policy::QPolicy;
use murmur_robot_model::RobotConfig;
use rand::SeedableRng;

/// Task vectors here are the goals themselves; Q = minus the distance after one step.
struct Oracle;

impl QPolicy for Oracle {
    fn q_values(
        &mut self,
        obs: &[f32],
        tasks: &[f32],
        n: usize,
        out: &mut [f32],
    ) -> anyhow::Result<()> {
        for i in 0..n {
            let (p, g) = (&obs[i * 4..i * 4 + 2], &tasks[i * 2..i * 2 + 2]);
            for a in 0..actions::COUNT {
                let v = actions::velocity(a).unwrap_or([0.0, 0.0]);
                let d = (f64::from(p[0]) + v[0] - f64::from(g[0]))
                    .hypot(f64::from(p[1]) + v[1] - f64::from(g[1]));
                out[i * actions::COUNT + a] = -d as f32;
            }
        }
        Ok(())
    }
}

struct Still;

impl QPolicy for Still {
    fn q_values(&mut self, _: &[f32], _: &[f32], n: usize, out: &mut [f32]) -> anyhow::Result<()> {
        out[..n * actions::COUNT].fill(0.0);
        for i in 0..n {
            out[i * actions::COUNT] = 1.0;
        }
        Ok(())
    }
}

fn tasks() -> TaskTable {
    let goals: Vec<[f64; 2]> = (0..8)
        .map(|k| {
            let t = k as f64 * std::f64::consts::FRAC_PI_4;
            [1.1 * t.cos(), 1.1 * t.sin()]
        })
        .collect();
    let vectors: Vec<Vec<f32>> = goals.iter().map(|g| vec![g[0] as f32, g[1] as f32]).collect();
    TaskTable::new(&vectors, goals).unwrap()
}

fn settings() -> EvalSettings {
    EvalSettings {
        agents: 3,
        episodes: 6,
        steps: 50,
        tau: 0.01,
        collision_radius: 0.4,
        success_distance: 0.25,
        start_limit: 1.5,
        seed: 7,
        goals: GoalDraw::Distinct,
        shield: None,
    }
}

fn learned() -> LinearDynamics {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("d.csv");
    let session =
        Session { source: "sim".into(), started_unix_s: 0, seed: 0, robot: serde_json::json!({}) };
    let mut w = DatasetWriter::create(&path, &Meta::current(1.0, 3.8), &session).unwrap();
    let mut link = SimLink::new(RobotConfig::default(), 5).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let opts = murmur_console::collect::DriveOptions { steps: 1200, rate_hz: 1.0 };
    murmur_console::collect::drive(&mut link, &mut w, opts, &mut rng, &mut |_| {}).unwrap();
    w.finish().unwrap();
    LinearDynamics::fit(&load(&path).unwrap().rows, 1.65).unwrap()
}

#[test]
fn an_oracle_succeeds_and_standing_still_fails_in_both_simulators() {
    let t = tasks();
    let set = settings();
    let sims: Vec<Box<dyn Simulator>> = vec![
        Box::new(RobotSim::new(RobotConfig::default(), 1.0, 3).unwrap()),
        Box::new(LearnedSim::new(learned())),
    ];
    for mut sim in sims {
        let (good, episodes) = evaluate(sim.as_mut(), &mut Oracle, &t, "train", &set).unwrap();
        assert_eq!(good.episodes, 6);
        assert!(good.success_rate >= 0.99, "{good:?}");
        assert!(good.final_distance < 0.2 && good.mean_distance > good.final_distance, "{good:?}");
        assert_eq!(episodes[0].trajectories[0].len(), 51);
        let (bad, _) = evaluate(sim.as_mut(), &mut Still, &t, "train", &set).unwrap();
        assert!(bad.success_rate < 0.2, "{bad:?}");
        assert!(bad.final_distance > 0.5, "{bad:?}");
    }
}

#[test]
fn evaluation_is_seeded_and_counts_collisions() {
    let t = tasks();
    let set = settings();
    let run = |seed| {
        let mut sim = RobotSim::new(RobotConfig::default(), 1.0, seed).unwrap();
        evaluate(&mut sim, &mut Oracle, &t, "train", &set).unwrap().0
    };
    assert_eq!(run(1), run(1));
    // Everyone at the centre with the same goal: every pair collides at every step.
    let same = TaskTable::new(&vec![vec![0.0, 0.0]; 3], vec![[0.0, 0.0]; 3]).unwrap();
    let mut sim = LearnedSim::new(learned());
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    let starts = [[0.0, 0.0], [0.1, 0.0], [0.0, 0.1]];
    let e = murmur_pipeline::evaluation::run_episode(
        &mut sim,
        &mut Still,
        &same,
        &[0, 1, 2],
        &starts,
        &set,
        &mut rng,
    )
    .unwrap();
    assert_eq!(e.collisions, 3 * 50);
    assert!(e.success);
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("t.svg");
    plot_trajectories(&e, &["a".into(), "b".into(), "c".into()], 3.8, 0.25, &file).unwrap();
    assert!(std::fs::read_to_string(&file).unwrap().starts_with("<svg"));
}

#[test]
fn too_few_tasks_for_the_agents_is_a_clear_error() {
    let t = TaskTable::new(&[vec![0.0, 0.0]], vec![[0.0, 0.0]]).unwrap();
    let mut sim = LearnedSim::new(learned());
    let e = evaluate(&mut sim, &mut Oracle, &t, "mine", &settings()).unwrap_err().to_string();
    assert!(e.contains("1 task(s) for 3 agents"), "{e}");
}
