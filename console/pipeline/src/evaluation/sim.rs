//! The two evaluation simulators behind one trait: the simulated robot model (n independent
//! robots, closest to the real world here) and n copies of the learned transition model.

use murmur_robot_model::{Robot, RobotConfig};

use super::LinearDynamics;
use murmur_dataset::actions;

/// Which simulator `murmur eval` and periodic evaluation use.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize, clap::ValueEnum,
)]
#[serde(rename_all = "lowercase")]
pub enum SimKind {
    /// The simulated robot model (`murmur-robot-model`).
    Robot,
    /// The transition model learned from the dataset.
    Learned,
}

/// n agents stepped together at the policy rate.
pub trait Simulator {
    /// Put the agents at rest at `starts` (one per agent).
    fn reset(&mut self, starts: &[[f64; 2]]) -> anyhow::Result<()>;
    /// What the policy observes: `[p_north, p_east, v_north, v_east]` per agent.
    fn observe(&mut self) -> Vec<[f64; 4]>;
    /// Apply one action per agent for one period.
    fn step(&mut self, actions: &[usize]);
    /// True positions, for scoring.
    fn positions(&self) -> Vec<[f64; 2]>;
}

/// n simulated robots, each with its own noise stream.
#[derive(Debug)]
pub struct RobotSim {
    cfg: RobotConfig,
    seed: u64,
    period: f64,
    robots: Vec<Robot>,
    episodes: u64,
}

impl RobotSim {
    /// Robots with `cfg`, stepped every `period` seconds.
    pub fn new(cfg: RobotConfig, period: f64, seed: u64) -> anyhow::Result<Self> {
        cfg.validate()?;
        Ok(Self { cfg, seed, period, robots: Vec::new(), episodes: 0 })
    }
}

impl Simulator for RobotSim {
    fn reset(&mut self, starts: &[[f64; 2]]) -> anyhow::Result<()> {
        self.episodes += 1;
        let base = self.seed.wrapping_mul(1_000_003).wrapping_add(self.episodes * 64);
        self.robots = starts
            .iter()
            .enumerate()
            .map(|(i, p)| Robot::new(self.cfg.clone(), *p, base + i as u64))
            .collect::<Result<_, _>>()?;
        Ok(())
    }

    fn observe(&mut self) -> Vec<[f64; 4]> {
        self.robots
            .iter_mut()
            .map(|r| {
                let s = r.measure();
                [s.p[0], s.p[1], s.v[0], s.v[1]]
            })
            .collect()
    }

    fn step(&mut self, acts: &[usize]) {
        for (r, a) in self.robots.iter_mut().zip(acts) {
            r.command(actions::velocity(*a).unwrap_or([0.0, 0.0]));
            r.advance(self.period);
        }
    }

    fn positions(&self) -> Vec<[f64; 2]> {
        self.robots.iter().map(|r| r.truth().p).collect()
    }
}

/// n copies of the learned transition model (noise-free).
#[derive(Debug, Clone)]
pub struct LearnedSim {
    model: LinearDynamics,
    states: Vec<[f64; 4]>,
}

impl LearnedSim {
    /// Step copies of `model`.
    pub fn new(model: LinearDynamics) -> Self {
        Self { model, states: Vec::new() }
    }
}

impl Simulator for LearnedSim {
    fn reset(&mut self, starts: &[[f64; 2]]) -> anyhow::Result<()> {
        let l = self.model.limit;
        self.states =
            starts.iter().map(|p| [p[0].clamp(-l, l), p[1].clamp(-l, l), 0.0, 0.0]).collect();
        Ok(())
    }

    fn observe(&mut self) -> Vec<[f64; 4]> {
        self.states.clone()
    }

    fn step(&mut self, acts: &[usize]) {
        for (s, a) in self.states.iter_mut().zip(acts) {
            *s = self.model.predict(*s, *a);
        }
    }

    fn positions(&self) -> Vec<[f64; 2]> {
        self.states.iter().map(|s| [s[0], s[1]]).collect()
    }
}
