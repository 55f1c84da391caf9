//! Soft Q: the Boltzmann policy's value, between Max Q (tau -> 0) and Mean Q (tau -> inf).
//! Training default tau = 1.0: the paper saw overextrapolation at 0.1 and, less, at 0.5.

use murmur_policy_api::{Objective, PluginError, QView};
use serde::Deserialize;

use crate::config::{check_finite, parse};

/// `V(s') = sum_a' softmax(Q/tau)_a' Q(s', a')`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SoftQ {
    /// Temperature, > 0 (`inf` allowed: the mean).
    pub tau: f64,
}

impl Default for SoftQ {
    fn default() -> Self {
        Self { tau: 1.0 }
    }
}

impl Objective for SoftQ {
    fn new(config: &str) -> Result<Self, PluginError> {
        let s: SoftQ = parse("soft-q", config)?;
        if s.tau.is_nan() || s.tau <= 0.0 {
            return Err(PluginError(format!(
                "soft-q config: tau = {} must be > 0 (use max-q for the greedy limit)",
                s.tau
            )));
        }
        Ok(s)
    }

    fn next_value(&self, q: QView<'_>, out: &mut [f32]) -> Result<(), PluginError> {
        let mut w = Vec::with_capacity(q.actions);
        for (i, (row, o)) in q.iter_rows().zip(out.iter_mut()).enumerate() {
            check_finite(i, row)?;
            let total = crate::rows::soft_weights(row, self.tau, &mut w);
            let m = crate::rows::max(row);
            // Shifted by the max so that huge Q values cannot overflow the weighted sum.
            let shifted: f64 = row.iter().zip(&w).map(|(&v, wi)| wi * (f64::from(v) - m)).sum();
            *o = (m + shifted / total) as f32;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn value(tau: &str, q: &[f32]) -> f32 {
        let s = SoftQ::new(tau).unwrap();
        let mut out = [0.0];
        s.next_value(QView::new(q, 1, q.len()).unwrap(), &mut out).unwrap();
        out[0]
    }

    #[test]
    fn matches_a_hand_computed_value() {
        // q = [0, 1], tau = 1: weights 1 : e, V = e / (1 + e) = 0.7310586
        assert!((value("tau = 1.0", &[0.0, 1.0]) - 0.731_058_6).abs() < 1e-6);
        // q = [1, 2, 3], tau = 0.5: weights e^-4, e^-2, 1.
        let (a, b) = ((-4f64).exp(), (-2f64).exp());
        let want = (a + 2.0 * b + 3.0) / (a + b + 1.0);
        assert!((f64::from(value("tau = 0.5", &[1.0, 2.0, 3.0])) - want).abs() < 1e-6);
    }

    #[test]
    fn limits_are_max_and_mean_without_nan() {
        let q = [0.3, -2.0, 1.7, 1.6];
        assert_eq!(value("tau = 1e-30", &q), 1.7);
        assert!((value("tau = 1e-4", &q) - 1.7).abs() < 1e-6);
        assert!((value("tau = inf", &q) - 0.4).abs() < 1e-6);
        assert!((value("tau = 1e12", &q) - 0.4).abs() < 1e-5);
        let huge = [3e38, -3e38, 1e38];
        let v = value("tau = 1.0", &huge);
        assert!(v.is_finite() && v == 3e38);
        let v = value("tau = 1e39", &huge);
        assert!(v.is_finite(), "{v}");
    }

    #[test]
    fn refuses_bad_tau() {
        for bad in ["tau = 0.0", "tau = -1.0", "tau = nan"] {
            let e = SoftQ::new(bad).unwrap_err();
            assert!(e.0.contains("tau"), "{bad}: {e}");
        }
        assert!(SoftQ::new("temperature = 1.0").is_err());
        assert_eq!(SoftQ::new("").unwrap().tau, 1.0);
    }
}
