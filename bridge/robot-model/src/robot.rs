//! The robot itself: first-order velocity tracking, acceleration and speed limits, noise and
//! the arena geofence, integrated at a fixed step.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use crate::{ModelError, RobotConfig};

/// What a robot reports: position and velocity, `[north, east]`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RobotState {
    /// Position, metres.
    pub p: [f64; 2],
    /// Velocity, m/s.
    pub v: [f64; 2],
}

/// One simulated robot. Deterministic for a given seed and command sequence.
#[derive(Debug, Clone)]
pub struct Robot {
    cfg: RobotConfig,
    truth: RobotState,
    command: [f64; 2],
    rng: ChaCha8Rng,
    /// Time left over from the last `advance` that did not fill a whole integration step.
    carry: f64,
}

impl Robot {
    /// A robot at rest at `p`, with its own noise stream.
    pub fn new(cfg: RobotConfig, p: [f64; 2], seed: u64) -> Result<Self, ModelError> {
        cfg.validate()?;
        let p = cfg.arena.clamp(p, cfg.radius);
        Ok(Self {
            cfg,
            truth: RobotState { p, v: [0.0; 2] },
            command: [0.0; 2],
            rng: ChaCha8Rng::seed_from_u64(seed),
            carry: 0.0,
        })
    }

    /// The model parameters.
    pub fn config(&self) -> &RobotConfig {
        &self.cfg
    }

    /// Set the commanded velocity; it is held until the next command (as Freyja holds the
    /// last reference). Commands faster than `max_speed` are scaled down, direction kept.
    pub fn command(&mut self, v: [f64; 2]) {
        let v = if v.iter().all(|c| c.is_finite()) { v } else { [0.0; 2] };
        let speed = v[0].hypot(v[1]);
        let scale = if speed > self.cfg.max_speed { self.cfg.max_speed / speed } else { 1.0 };
        self.command = [v[0] * scale, v[1] * scale];
    }

    /// The command being tracked.
    pub fn current_command(&self) -> [f64; 2] {
        self.command
    }

    /// The noiseless state (for scoring).
    pub fn truth(&self) -> RobotState {
        self.truth
    }

    /// Place the robot at rest at `p` (clamped into the arena).
    pub fn reset(&mut self, p: [f64; 2]) {
        self.truth = RobotState { p: self.cfg.arena.clamp(p, self.cfg.radius), v: [0.0; 2] };
        self.command = [0.0; 2];
        self.carry = 0.0;
    }

    /// What the robot reports: the state plus measurement noise.
    pub fn measure(&mut self) -> RobotState {
        let pn = self.cfg.position_noise;
        let vn = self.cfg.velocity_noise;
        let mut s = self.truth;
        for i in 0..2 {
            s.p[i] += gaussian(&mut self.rng, pn);
            s.v[i] += gaussian(&mut self.rng, vn);
        }
        s
    }

    /// Advance simulated time by `seconds`, in whole integration steps (a remainder is
    /// carried into the next call, so many short calls equal one long one).
    pub fn advance(&mut self, seconds: f64) {
        if !(seconds.is_finite() && seconds > 0.0) {
            return;
        }
        self.carry += seconds;
        let dt = self.cfg.dt;
        while self.carry >= dt * (1.0 - 1e-9) {
            self.step(dt);
            self.carry -= dt;
        }
    }

    fn step(&mut self, dt: f64) {
        let c = &self.cfg;
        let sigma = c.process_noise * dt.sqrt();
        let max_dv = c.max_accel * dt;
        let mut v = self.truth.v;
        for (i, vi) in v.iter_mut().enumerate() {
            let wanted = (self.command[i] - *vi) * (dt / c.time_constant).min(1.0);
            *vi += wanted.clamp(-max_dv, max_dv);
        }
        for vi in v.iter_mut() {
            *vi += gaussian(&mut self.rng, sigma);
        }
        let moved = [self.truth.p[0] + v[0] * dt, self.truth.p[1] + v[1] * dt];
        let fenced = c.arena.clamp(moved, c.radius);
        // The geofence stops the robot: any velocity into the fence is lost.
        for i in 0..2 {
            if fenced[i] != moved[i] {
                v[i] = 0.0;
            }
        }
        self.truth = RobotState { p: fenced, v };
    }
}

fn gaussian(rng: &mut ChaCha8Rng, sigma: f64) -> f64 {
    match Normal::new(0.0, sigma) {
        Ok(d) if sigma > 0.0 => d.sample(rng),
        _ => 0.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quiet() -> RobotConfig {
        RobotConfig {
            process_noise: 0.0,
            position_noise: 0.0,
            velocity_noise: 0.0,
            ..Default::default()
        }
    }

    #[test]
    fn tracks_a_command_with_a_first_order_lag() {
        let mut r = Robot::new(quiet(), [0.0, 0.0], 1).unwrap();
        r.command([0.3, 0.0]);
        r.advance(0.3); // one time constant: about 63% (the accel limit does not bind at 0.3 m/s)
        let v = r.truth().v[0];
        assert!((0.17..0.21).contains(&v), "v after one tau = {v}");
        r.advance(3.0);
        assert!((r.truth().v[0] - 0.3).abs() < 1e-3);
        // 3.3 s at up to 0.3 m/s, minus the lag: ~0.9 m.
        let p = r.truth().p[0];
        assert!((0.85..0.95).contains(&p), "p = {p}");
    }

    #[test]
    fn acceleration_is_limited() {
        let cfg = RobotConfig { max_accel: 0.5, time_constant: 0.01, ..quiet() };
        let mut r = Robot::new(cfg, [0.0, 0.0], 1).unwrap();
        r.command([0.6, 0.0]);
        r.advance(0.4);
        assert!((r.truth().v[0] - 0.2).abs() < 1e-6, "{}", r.truth().v[0]);
    }

    #[test]
    fn geofence_stops_at_the_edge() {
        let mut r = Robot::new(quiet(), [1.5, 0.0], 1).unwrap();
        r.command([0.6, 0.0]);
        r.advance(10.0);
        assert!((r.truth().p[0] - 1.65).abs() < 1e-9);
        assert_eq!(r.truth().v[0], 0.0);
    }

    #[test]
    fn speed_limit_scales_commands_and_keeps_direction() {
        let mut r = Robot::new(quiet(), [0.0, 0.0], 1).unwrap();
        r.command([3.0, 4.0]);
        let c = r.current_command();
        assert!((c[0].hypot(c[1]) - 0.6).abs() < 1e-12);
        assert!((c[0] / c[1] - 0.75).abs() < 1e-12);
        r.command([f64::NAN, 0.0]);
        assert_eq!(r.current_command(), [0.0, 0.0]);
    }

    #[test]
    fn deterministic_for_a_seed_and_split_steps_equal_one() {
        let run = |steps: usize| {
            let mut r = Robot::new(RobotConfig::default(), [0.1, -0.2], 7).unwrap();
            r.command([0.2, 0.1]);
            for _ in 0..steps {
                r.advance(2.0 / steps as f64);
            }
            r.truth()
        };
        assert_eq!(run(1), run(1));
        let (a, b) = (run(1), run(100));
        assert!((a.p[0] - b.p[0]).abs() < 1e-9 && (a.p[1] - b.p[1]).abs() < 1e-9);
    }
}
