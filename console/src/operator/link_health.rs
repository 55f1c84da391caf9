//! The link's health as the status line shows it: how often the policy decides (on the
//! session's clock) and how long reading the states, deciding and sending the commands take
//! (on the wall clock), over the last decisions.

use std::collections::VecDeque;

use super::fleet_view::LinkView;

/// Decisions remembered.
const KEEP: usize = 64;

/// Recent decisions.
#[derive(Debug, Default)]
pub struct LinkMeter {
    at: VecDeque<f64>,
    latency_s: VecDeque<f64>,
}

impl LinkMeter {
    /// A decision at session time `clock` that took `latency_s` from states to commands.
    pub fn decided(&mut self, clock: f64, latency_s: f64) {
        if self.at.len() == KEEP {
            self.at.pop_front();
            self.latency_s.pop_front();
        }
        self.at.push_back(clock);
        self.latency_s.push_back(latency_s);
    }

    /// The view, with the oldest of the robots' state `ages`.
    pub fn view(&self, ages: &[Option<f64>]) -> LinkView {
        let rate_hz = match (self.at.front(), self.at.back()) {
            (Some(a), Some(b)) if b > a => Some((self.at.len() - 1) as f64 / (b - a)),
            _ => None,
        };
        let mut sorted: Vec<f64> = self.latency_s.iter().copied().collect();
        sorted.sort_by(f64::total_cmp);
        let latency_ms = sorted.get(sorted.len().saturating_sub(1) / 2).map(|s| s * 1e3);
        let state_age = ages.iter().flatten().copied().reduce(f64::max);
        LinkView { state_age, rate_hz, latency_ms }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rate_median_latency_and_oldest_state() {
        let mut m = LinkMeter::default();
        assert_eq!(m.view(&[]), LinkView::default());
        for (i, ms) in [1.0, 3.0, 2.0, 50.0, 2.5].iter().enumerate() {
            m.decided(i as f64 * 0.5, ms / 1e3);
        }
        let v = m.view(&[Some(0.02), None, Some(0.3)]);
        assert!((v.rate_hz.unwrap() - 2.0).abs() < 1e-9, "{v:?}");
        assert!((v.latency_ms.unwrap() - 2.5).abs() < 1e-9, "the median, not the spike: {v:?}");
        assert_eq!(v.state_age, Some(0.3));
        for i in 0..200 {
            m.decided(10.0 + f64::from(i), 0.001);
        }
        assert!((m.view(&[]).rate_hz.unwrap() - 1.0).abs() < 1e-9, "old decisions forgotten");
    }
}
