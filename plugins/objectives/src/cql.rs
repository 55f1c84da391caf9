//! Conservative Q-learning: the Max Q target plus a regulariser that pushes Q down on actions
//! the data did not take: `alpha * mean_rows(logsumexp_a Q(s,a) - Q(s, a_data))`.

use murmur_policy_api::{Objective, PluginError, QView};
use serde::Deserialize;

use crate::config::{check_finite, parse};

/// CQL(H) on discrete actions.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Cql {
    /// Regulariser weight, >= 0.
    pub alpha: f64,
}

impl Default for Cql {
    fn default() -> Self {
        Self { alpha: 1.0 }
    }
}

impl Objective for Cql {
    fn new(config: &str) -> Result<Self, PluginError> {
        let c: Cql = parse("cql", config)?;
        if !(c.alpha.is_finite() && c.alpha >= 0.0) {
            return Err(PluginError(format!("cql config: alpha = {} must be >= 0", c.alpha)));
        }
        Ok(c)
    }

    fn next_value(&self, q: QView<'_>, out: &mut [f32]) -> Result<(), PluginError> {
        crate::max_q::greedy(q, out)
    }

    fn has_regularizer(&self) -> bool {
        true
    }

    fn regularizer(
        &self,
        q: QView<'_>,
        data_actions: &[u32],
        grad: &mut [f32],
    ) -> Result<f32, PluginError> {
        let scale = self.alpha / q.rows.max(1) as f64;
        let mut total = 0.0;
        for (i, (row, g)) in q.iter_rows().zip(grad.chunks_exact_mut(q.actions)).enumerate() {
            check_finite(i, row)?;
            let a = data_actions[i] as usize;
            let lse = crate::rows::logsumexp(row);
            total += lse - f64::from(row[a]);
            // d lse / dq = softmax(q); d q[a] / dq = one-hot(a).
            for (j, (gj, &qj)) in g.iter_mut().zip(row).enumerate() {
                let soft = (f64::from(qj) - lse).exp();
                let onehot = if j == a { 1.0 } else { 0.0 };
                *gj = (scale * (soft - onehot)) as f32;
            }
        }
        Ok((total * scale) as f32)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regulariser_value_and_gradient_by_hand() {
        // One row q = [0, ln 3], data action 0: lse = ln 4, value = ln 4 - 0.
        // softmax = [1/4, 3/4]; grad = alpha * ([1/4, 3/4] - [1, 0]) = 2 * [-3/4, 3/4].
        let c = Cql::new("alpha = 2.0").unwrap();
        let q = [0.0, 3f32.ln()];
        let mut g = [0.0; 2];
        let v = c.regularizer(QView::new(&q, 1, 2).unwrap(), &[0], &mut g).unwrap();
        assert!((v - 2.0 * 4f32.ln()).abs() < 1e-6);
        assert!((g[0] + 1.5).abs() < 1e-6 && (g[1] - 1.5).abs() < 1e-6);
    }

    #[test]
    fn gradient_matches_finite_differences_and_is_averaged_over_rows() {
        let c = Cql::new("alpha = 0.7").unwrap();
        let q = [0.2f32, -1.0, 0.5, 2.0, 1.0, -0.3];
        let acts = [2, 0];
        let mut g = [0.0; 6];
        let v0 = c.regularizer(QView::new(&q, 2, 3).unwrap(), &acts, &mut g).unwrap();
        for k in 0..6 {
            let mut qp = q;
            qp[k] += 1e-3;
            let mut scratch = [0.0; 6];
            let v1 = c.regularizer(QView::new(&qp, 2, 3).unwrap(), &acts, &mut scratch).unwrap();
            let fd = (v1 - v0) / 1e-3;
            assert!((fd - g[k]).abs() < 2e-3, "k={k}: fd {fd} vs {}", g[k]);
        }
    }

    #[test]
    fn huge_values_stay_finite() {
        let c = Cql::default();
        let q = [3e38f32, -3e38, 0.0];
        let mut g = [0.0; 3];
        let v = c.regularizer(QView::new(&q, 1, 3).unwrap(), &[1], &mut g).unwrap();
        assert!(g.iter().all(|x| x.is_finite()));
        assert!(v.is_infinite() || v.is_finite()); // 6e38 exceeds f32: reported as inf, not NaN
        assert!(!v.is_nan());
        let mut out = [0.0];
        c.next_value(QView::new(&q, 1, 3).unwrap(), &mut out).unwrap();
        assert_eq!(out[0], 3e38);
        assert!(Cql::new("alpha = -1.0").is_err());
    }
}
