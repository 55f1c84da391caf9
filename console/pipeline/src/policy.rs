//! The policy step the console's control loop and evaluation share: Q values per agent from a
//! policy ([`QPolicy`]) and Boltzmann acting.

use murmur_policy_api::host::ModelInstance;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

use murmur_dataset::actions;

/// Q values for one step of n agents.
pub trait QPolicy {
    /// `obs` `[agents, 4]`, `tasks` `[agents, task_dim]`; writes `[agents, actions]` into `out`.
    fn q_values(
        &mut self,
        obs: &[f32],
        tasks: &[f32],
        agents: usize,
        out: &mut [f32],
    ) -> anyhow::Result<()>;
}

/// A policy-model plugin instance.
impl QPolicy for ModelInstance {
    fn q_values(
        &mut self,
        obs: &[f32],
        tasks: &[f32],
        agents: usize,
        out: &mut [f32],
    ) -> anyhow::Result<()> {
        Ok(ModelInstance::q_values(self, obs, tasks, 1, agents, out)?)
    }
}

/// Sample an action from softmax(q / tau); `tau <= 0` is greedy.
pub fn boltzmann(q: &[f32], tau: f64, rng: &mut ChaCha8Rng) -> usize {
    let best = (0..q.len()).max_by(|&a, &b| q[a].total_cmp(&q[b])).unwrap_or(0);
    if tau <= 0.0 || q.len() < 2 {
        return best;
    }
    let top = f64::from(q[best]);
    let w: Vec<f64> = q.iter().map(|x| ((f64::from(*x) - top) / tau).exp()).collect();
    let total: f64 = w.iter().sum();
    let mut u = rng.gen::<f64>() * total;
    for (a, wa) in w.iter().enumerate() {
        u -= wa;
        if u <= 0.0 {
            return a;
        }
    }
    best.min(actions::COUNT - 1)
}

/// A scripted policy for the control mechanics' tests here and in the console (the real
/// policy is tested end to end).
pub mod testing {
    use super::QPolicy;
    use murmur_dataset::actions;

    /// Prefers the action towards the goal written in the task vector (`[north, east]`),
    /// standing still once the goal is within reach of a step.
    pub struct Towards;

    impl QPolicy for Towards {
        fn q_values(
            &mut self,
            obs: &[f32],
            tasks: &[f32],
            n: usize,
            out: &mut [f32],
        ) -> anyhow::Result<()> {
            for i in 0..n {
                let d = [tasks[2 * i] - obs[4 * i], tasks[2 * i + 1] - obs[4 * i + 1]];
                for a in 0..actions::COUNT {
                    let v = actions::velocity(a).unwrap_or([0.0; 2]);
                    let along = (v[0] as f32) * d[0] + (v[1] as f32) * d[1];
                    out[i * actions::COUNT + a] = if a == 0 { 0.05 } else { along };
                }
            }
            Ok(())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn low_temperature_is_nearly_greedy_and_high_is_spread() {
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let q = [0.0, 1.0, 0.5, 0.2];
        assert!((0..200).all(|_| boltzmann(&q, 0.01, &mut rng) == 1));
        let mut seen = [0usize; 4];
        for _ in 0..2000 {
            seen[boltzmann(&q, 100.0, &mut rng)] += 1;
        }
        assert!(seen.iter().all(|c| *c > 300), "{seen:?}");
    }
}
