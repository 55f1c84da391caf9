//! Max Q: the greedy target. Overextrapolates offline (the paper: diverges ~15k updates).

use murmur_policy_api::{Objective, PluginError, QView};
use serde::Deserialize;

use crate::config::{check_finite, parse};

/// `V(s') = max_a' Q(s', a')`.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaxQ {}

impl Objective for MaxQ {
    fn new(config: &str) -> Result<Self, PluginError> {
        parse("max-q", config)
    }

    fn next_value(&self, q: QView<'_>, out: &mut [f32]) -> Result<(), PluginError> {
        greedy(q, out)
    }
}

/// The greedy value per row (shared with CQL, whose target is Max Q).
pub(crate) fn greedy(q: QView<'_>, out: &mut [f32]) -> Result<(), PluginError> {
    for (i, (row, o)) in q.iter_rows().zip(out.iter_mut()).enumerate() {
        check_finite(i, row)?;
        *o = crate::rows::max(row) as f32;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn picks_the_row_maximum() {
        let q = [1.0, 5.0, -2.0, -3.0, -1.0, -7.0];
        let mut out = [0.0; 2];
        MaxQ::new("").unwrap().next_value(QView::new(&q, 2, 3).unwrap(), &mut out).unwrap();
        assert_eq!(out, [5.0, -1.0]);
    }

    #[test]
    fn refuses_nan_and_unknown_keys() {
        let q = [1.0, f32::NAN];
        let e = MaxQ::new("").unwrap().next_value(QView::new(&q, 1, 2).unwrap(), &mut [0.0]);
        assert!(e.unwrap_err().0.contains("row 0, action 1"));
        assert!(MaxQ::new("tau = 1.0").unwrap_err().0.contains("unknown field"));
    }
}
