//! The learned single-robot transition model: least-squares linear dynamics
//! `s' = W^T [s, onehot(a)]` fitted on the dataset, plus the arena clamp. At 1 Hz the robot's
//! first-order velocity lag has settled (tau 0.3 s), so s' is nearly linear in s and a away from
//! the fence; the fence itself is modelled by the clamp, so rows that ended against it are left
//! out of the fit.

use serde::{Deserialize, Serialize};

use super::solve::solve;
use murmur_dataset::actions;
use murmur_dataset::Transition;

const FEATURES: usize = 4 + actions::COUNT;
/// Ridge term on the normal equations (keeps rare actions well-posed).
const RIDGE: f64 = 1e-6;

/// Fitted linear dynamics with the geofence.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinearDynamics {
    /// `[FEATURES, 4]`, row-major: feature k's contribution to each output.
    pub weights: Vec<f64>,
    /// Largest |north| or |east| of the robot's centre (arena half-size minus robot radius).
    pub limit: f64,
    /// Transitions the fit used.
    pub fitted_on: usize,
}

impl LinearDynamics {
    /// Fit on `rows`; `limit` is the geofence bound on the robot centre.
    pub fn fit(rows: &[Transition], limit: f64) -> anyhow::Result<Self> {
        let free: Vec<&Transition> = rows.iter().filter(|t| !at_fence(t.next, limit)).collect();
        if free.len() < 2 * FEATURES {
            anyhow::bail!(
                "{} transitions away from the fence: too few to fit a transition model",
                free.len()
            );
        }
        let mut xtx = vec![0.0; FEATURES * FEATURES];
        let mut xty = vec![0.0; FEATURES * 4];
        for t in &free {
            let x = features(t.s, usize::from(t.a));
            for i in 0..FEATURES {
                for j in 0..FEATURES {
                    xtx[i * FEATURES + j] += x[i] * x[j];
                }
                for k in 0..4 {
                    xty[i * 4 + k] += x[i] * t.next[k];
                }
            }
        }
        for i in 0..FEATURES {
            xtx[i * FEATURES + i] += RIDGE * free.len() as f64;
        }
        let weights = solve(xtx, xty, FEATURES, 4).ok_or_else(|| {
            anyhow::anyhow!(
                "the dataset does not determine a transition model (some action never occurs?)"
            )
        })?;
        Ok(Self { weights, limit, fitted_on: free.len() })
    }

    /// The predicted next state, fenced: a clamped coordinate loses its velocity.
    pub fn predict(&self, s: [f64; 4], a: usize) -> [f64; 4] {
        let x = features(s, a);
        let mut y = [0.0; 4];
        for (k, yk) in y.iter_mut().enumerate() {
            *yk = (0..FEATURES).map(|i| x[i] * self.weights[i * 4 + k]).sum();
        }
        for i in 0..2 {
            let clamped = y[i].clamp(-self.limit, self.limit);
            if clamped != y[i] {
                y[i] = clamped;
                y[i + 2] = 0.0;
            }
        }
        y
    }

    /// Root-mean-square error per state component on `rows`.
    pub fn rmse(&self, rows: &[Transition]) -> [f64; 4] {
        let mut e = [0.0; 4];
        for t in rows {
            let p = self.predict(t.s, usize::from(t.a));
            for k in 0..4 {
                e[k] += (p[k] - t.next[k]).powi(2);
            }
        }
        e.map(|x| (x / rows.len().max(1) as f64).sqrt())
    }
}

fn features(s: [f64; 4], a: usize) -> [f64; FEATURES] {
    let mut x = [0.0; FEATURES];
    x[..4].copy_from_slice(&s);
    x[4 + a.min(actions::COUNT - 1)] = 1.0;
    x
}

fn at_fence(p: [f64; 4], limit: f64) -> bool {
    p[0].abs() >= limit - 0.02 || p[1].abs() >= limit - 0.02
}
