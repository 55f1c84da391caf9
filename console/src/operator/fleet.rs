//! The robots the console commands, behind one trait: simulated robots in this process (the
//! embedded default, simulated time) or a real fleet over Zenoh ([`super::ZenohFleet`]).

use murmur_robot_model::{Robot, RobotConfig};

/// A robot's state as the policy sees it: `[p_north, p_east, v_north, v_east]` (NED).
pub type State = [f64; 4];

/// The robots the console commands, in a fixed order (robot `i + 1` on screen is index `i`).
pub trait FleetBackend {
    /// What this fleet is, for the status line (`sim`, `zenoh tcp/127.0.0.1:7447`).
    fn describe(&self) -> String;
    /// Each robot's name (`robomaster_1`, `sim_1`).
    fn names(&self) -> Vec<String>;
    /// Each robot's latest state; `None` for one with no fresh state (never seen or stale).
    fn states(&mut self) -> Vec<Option<State>>;
    /// How old each robot's latest state is, seconds (`None`: never seen).
    fn state_ages(&self) -> Vec<Option<f64>>;
    /// Command one `[north, east]` velocity (m/s) per robot. The bridge's velocity limits,
    /// geofence and deadman apply after this.
    fn send(&mut self, velocities: &[[f64; 2]]) -> anyhow::Result<()>;
    /// Let `seconds` pass: a simulated fleet steps its physics; a real one has nothing to do.
    fn advance(&mut self, seconds: f64);
    /// Whether time is simulated (a script then runs as fast as it can).
    fn simulated(&self) -> bool;
}

/// Robots of the simulated robot model (the one `murmur collect` and `murmur eval` use).
#[derive(Debug)]
pub struct SimFleet {
    robots: Vec<Robot>,
}

impl SimFleet {
    /// `n` robots with `cfg`, spread on a ring so no two start together; `seed` drives their
    /// noise.
    pub fn new(cfg: &RobotConfig, n: usize, seed: u64) -> anyhow::Result<Self> {
        if n == 0 || n > 9 {
            anyhow::bail!("--robots must be 1 to 9 (the map draws each as one digit), got {n}");
        }
        cfg.validate()?;
        let robots = starts(cfg, n)
            .into_iter()
            .enumerate()
            .map(|(i, p)| Robot::new(cfg.clone(), p, seed.wrapping_mul(97).wrapping_add(i as u64)))
            .collect::<Result<_, _>>()?;
        Ok(Self { robots })
    }

    /// Put robot `i` at `at[i]`, standing (benchmarks start robots where they choose).
    pub fn place(&mut self, at: &[[f64; 2]]) -> anyhow::Result<()> {
        anyhow::ensure!(
            at.len() == self.robots.len(),
            "{} places for {} robots",
            at.len(),
            self.robots.len()
        );
        for (r, p) in self.robots.iter_mut().zip(at) {
            r.reset(*p);
        }
        Ok(())
    }

    /// True positions (the console shows measured ones, as it would a real fleet's).
    #[cfg(test)]
    fn positions(&self) -> Vec<[f64; 2]> {
        self.robots.iter().map(|r| r.truth().p).collect()
    }
}

/// Starts on a circle of half the arena's half-width, robot 1 at north, clockwise.
fn starts(cfg: &RobotConfig, n: usize) -> Vec<[f64; 2]> {
    let r = cfg.arena.half() * 0.5;
    (0..n)
        .map(|i| {
            let a = i as f64 * std::f64::consts::TAU / n as f64;
            if n == 1 {
                [0.0, 0.0]
            } else {
                [r * a.cos(), r * a.sin()]
            }
        })
        .collect()
}

impl FleetBackend for SimFleet {
    fn describe(&self) -> String {
        "sim".into()
    }

    fn names(&self) -> Vec<String> {
        (1..=self.robots.len()).map(|i| format!("sim_{i}")).collect()
    }

    fn states(&mut self) -> Vec<Option<State>> {
        self.robots
            .iter_mut()
            .map(|r| {
                let s = r.measure();
                Some([s.p[0], s.p[1], s.v[0], s.v[1]])
            })
            .collect()
    }

    fn state_ages(&self) -> Vec<Option<f64>> {
        // Measured when asked: never older than the step.
        vec![Some(0.0); self.robots.len()]
    }

    fn send(&mut self, velocities: &[[f64; 2]]) -> anyhow::Result<()> {
        if velocities.len() != self.robots.len() {
            anyhow::bail!("{} velocities for {} robots", velocities.len(), self.robots.len());
        }
        for (r, v) in self.robots.iter_mut().zip(velocities) {
            r.command(*v);
        }
        Ok(())
    }

    fn advance(&mut self, seconds: f64) {
        for r in &mut self.robots {
            r.advance(seconds);
        }
    }

    fn simulated(&self) -> bool {
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn robots_start_apart_and_move_as_commanded() {
        let cfg = RobotConfig::default();
        let mut f = SimFleet::new(&cfg, 3, 1).unwrap();
        let p0 = f.positions();
        for i in 0..3 {
            for j in 0..i {
                let d = (p0[i][0] - p0[j][0]).hypot(p0[i][1] - p0[j][1]);
                assert!(d > 0.8, "robots {i} and {j} start {d} m apart");
            }
        }
        f.send(&[[0.3, 0.0], [0.0, 0.0], [0.0, -0.3]]).unwrap();
        for _ in 0..20 {
            f.advance(0.1);
        }
        let p = f.positions();
        assert!(p[0][0] - p0[0][0] > 0.3, "robot 1 went north: {:?} -> {:?}", p0[0], p[0]);
        assert!((p[1][0] - p0[1][0]).hypot(p[1][1] - p0[1][1]) < 0.05, "robot 2 stayed");
        assert!(p0[2][1] - p[2][1] > 0.3, "robot 3 went west");
        assert!(f.send(&[[0.0; 2]]).is_err(), "one velocity per robot");
        assert!(SimFleet::new(&cfg, 0, 1).is_err() && SimFleet::new(&cfg, 10, 1).is_err());
    }
}
