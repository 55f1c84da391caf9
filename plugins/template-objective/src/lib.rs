//! An example objective plugin built outside murmur's workspace: `median-q`,
//! V(s') = median_a' Q(s', a'), a target between Mean Q and Max Q that ignores one outlying
//! action value. Everything a plugin author writes is safe Rust: implement
//! [`murmur_policy_api::Objective`] and call the export macro once.

use murmur_policy_api::{Objective, PluginError, QView};

/// The median of each row of next-state Q values.
pub struct MedianQ;

impl Objective for MedianQ {
    /// This objective takes no settings; refuse any so a typo is not silently ignored.
    fn new(config: &str) -> Result<Self, PluginError> {
        let meaningful =
            config.lines().map(str::trim).any(|l| !l.is_empty() && !l.starts_with('#'));
        if meaningful {
            return Err(PluginError::msg(format!(
                "median-q takes no settings, got `{}`",
                config.trim()
            )));
        }
        Ok(MedianQ)
    }

    fn next_value(&self, q: QView<'_>, out: &mut [f32]) -> Result<(), PluginError> {
        let mut row_buf = Vec::with_capacity(q.actions);
        for (i, (row, o)) in q.iter_rows().zip(out.iter_mut()).enumerate() {
            if let Some(a) = row.iter().position(|v| !v.is_finite()) {
                return Err(PluginError::msg(format!("non-finite Q at row {i}, action {a}")));
            }
            row_buf.clear();
            row_buf.extend_from_slice(row);
            row_buf.sort_by(f32::total_cmp);
            let n = row_buf.len();
            *o = if n % 2 == 1 {
                row_buf[n / 2]
            } else {
                0.5 * (row_buf[n / 2 - 1] + row_buf[n / 2])
            };
        }
        Ok(())
    }
}

murmur_policy_api::export_objective!(
    MedianQ,
    name = "median-q",
    description = "Example out-of-tree objective: V = median over actions of Q",
);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_of_odd_and_even_rows() {
        let m = MedianQ::new("").unwrap();
        let mut out = [0.0; 2];
        m.next_value(QView::new(&[3.0, 1.0, 2.0, 9.0, -1.0, 4.0], 2, 3).unwrap(), &mut out)
            .unwrap();
        assert_eq!(out, [2.0, 4.0]);
        let mut out = [0.0];
        m.next_value(QView::new(&[1.0, 2.0, 3.0, 100.0], 1, 4).unwrap(), &mut out).unwrap();
        assert_eq!(out, [2.5]);
        assert!(MedianQ::new("tau = 1").is_err());
    }
}
