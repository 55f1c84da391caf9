//! Mean Q: the data policy's (uniform) value. One of the two best in the paper.

use murmur_policy_api::{Objective, PluginError, QView};
use serde::Deserialize;

use crate::config::{check_finite, parse};

/// `V(s') = mean_a' Q(s', a')`.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeanQ {}

impl Objective for MeanQ {
    fn new(config: &str) -> Result<Self, PluginError> {
        parse("mean-q", config)
    }

    fn next_value(&self, q: QView<'_>, out: &mut [f32]) -> Result<(), PluginError> {
        for (i, (row, o)) in q.iter_rows().zip(out.iter_mut()).enumerate() {
            check_finite(i, row)?;
            *o = crate::rows::mean(row) as f32;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn averages_each_row_even_for_huge_values() {
        let q = [1.0, 2.0, 6.0, 3e38, 3e38, 3e38];
        let mut out = [0.0; 2];
        MeanQ::new("").unwrap().next_value(QView::new(&q, 2, 3).unwrap(), &mut out).unwrap();
        assert_eq!(out[0], 3.0);
        assert!(out[1].is_finite() && (out[1] - 3e38).abs() / 3e38 < 1e-6);
    }
}
