//! Knowing when the decoder does not understand: the ensemble's spread as a flag. The
//! threshold is chosen on validation folds of the training tasks (held-out sentences decoded
//! by an ensemble trained without them), never on the test tasks or paraphrases; then
//! [`FlagCounts`] reports how often it flags sentences that decode badly and well.

use std::sync::Arc;

use murmur_policy_api::host::PluginLibrary;
use serde::{Deserialize, Serialize};

use super::decoder::{distance, GoalData, GoalDecoder, Manifest};
use super::scoring::SplitScore;
use super::validation::{Fold, FoldData, FoldFamily};
use super::{ProbeError, ProbeSettings};

/// The calibration beside a saved probe (`murmur probe --calibrate`).
pub const CONFIDENCE_FILE: &str = "confidence.json";

/// A sentence decoding farther than this from its goal counts as misunderstood, metres.
pub const BAD_ERROR_M: f64 = 0.5;

/// A chosen threshold and what it did on the validation folds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Calibration {
    /// Flag a sentence when the ensemble spread exceeds this, metres.
    pub threshold_m: f64,
    /// On the validation folds' held-out sentences.
    pub validation: FlagCounts,
}

/// How a threshold sorts sentences.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct FlagCounts {
    /// Sentences decoding > [`BAD_ERROR_M`] off.
    pub bad: usize,
    /// Of those, flagged.
    pub bad_flagged: usize,
    /// Sentences decoding within [`BAD_ERROR_M`].
    pub good: usize,
    /// Of those, flagged.
    pub good_flagged: usize,
}

/// "flagged 7 / 8 decoding > 0.5 m off, 19 / 40 within": every report's wording.
impl std::fmt::Display for FlagCounts {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "flagged {} / {} decoding > {BAD_ERROR_M} m off, {} / {} within",
            self.bad_flagged, self.bad, self.good_flagged, self.good
        )
    }
}

impl FlagCounts {
    /// Count `(spread, error)` points against `threshold`.
    pub fn of(points: &[(f64, f64)], threshold: f64) -> Self {
        let mut c = Self::default();
        for &(spread, err) in points {
            let flagged = spread > threshold;
            if err > BAD_ERROR_M {
                c.bad += 1;
                c.bad_flagged += usize::from(flagged);
            } else {
                c.good += 1;
                c.good_flagged += usize::from(flagged);
            }
        }
        c
    }

    /// The ensemble estimates of a scored split: spread against the ensemble's error.
    pub fn of_split(s: &SplitScore, threshold: f64) -> Self {
        let points: Vec<(f64, f64)> =
            s.per_task.iter().map(|t| (t.estimate.spread_m, t.ensemble_error_m)).collect();
        Self::of(&points, threshold)
    }

    fn youden(&self) -> f64 {
        let rate = |a: usize, b: usize| if b == 0 { 0.0 } else { a as f64 / b as f64 };
        rate(self.bad_flagged, self.bad) - rate(self.good_flagged, self.good)
    }
}

/// The threshold that best separates bad from good points (largest true-positive rate
/// minus false-positive rate; ties: the larger threshold, fewer questions to the operator).
pub fn choose_threshold(points: &[(f64, f64)]) -> f64 {
    let mut candidates: Vec<f64> = points.iter().map(|p| p.0).collect();
    candidates.push(0.0);
    candidates.sort_by(f64::total_cmp);
    candidates
        .iter()
        .map(|&t| (t, FlagCounts::of(points, t).youden()))
        .fold(
            (f64::INFINITY, f64::NEG_INFINITY),
            |best, (t, j)| if j >= best.1 { (t, j) } else { best },
        )
        .0
}

/// Train an ensemble of `seeds` on each fold (data from `data`) and collect each held-out
/// sentence's `(spread, error)`; choose the threshold on them.
pub fn calibrate(
    lib: &Arc<PluginLibrary>,
    settings: &ProbeSettings,
    seeds: &[u64],
    families: &[FoldFamily],
    data: &mut dyn FnMut(&Fold) -> Result<FoldData, ProbeError>,
) -> Result<Calibration, ProbeError> {
    if seeds.len() < 2 {
        return Err(ProbeError::Invalid("a spread needs at least 2 seeds".into()));
    }
    super::validation::check_trainable(families)?;
    let (families, _) = super::repeats::distinct_folds(families);
    let mut points = Vec::new();
    for fold in families.iter().flat_map(|f| &f.folds) {
        let d = data(fold)?;
        let manifest = Manifest::unsaved(d.dim, "calibration fold");
        let train = GoalData { dim: d.dim, x: &d.train_x, goals: &d.train_goals };
        let (mut dec, _) = GoalDecoder::fit(lib, settings, seeds, train, None, manifest)?;
        let est = dec.estimate(&d.val_x)?;
        points
            .extend(est.iter().zip(&d.val_goals).map(|(e, g)| (e.spread_m, distance(e.goal, *g))));
    }
    let threshold_m = choose_threshold(&points);
    Ok(Calibration { threshold_m, validation: FlagCounts::of(&points, threshold_m) })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn threshold_separates_bad_from_good() {
        let pts = [(0.05, 0.1), (0.1, 0.2), (0.3, 0.9), (0.4, 1.5), (0.12, 0.3), (0.35, 0.4)];
        let t = choose_threshold(&pts);
        assert!((0.12..0.3).contains(&t), "threshold {t}");
        let c = FlagCounts::of(&pts, t);
        assert_eq!(c, FlagCounts { bad: 2, bad_flagged: 2, good: 4, good_flagged: 1 });
        assert_eq!(c.to_string(), "flagged 2 / 2 decoding > 0.5 m off, 1 / 4 within");
        // Nothing bad: flag nothing.
        let t = choose_threshold(&[(0.1, 0.1), (0.2, 0.1)]);
        assert_eq!(FlagCounts::of(&[(0.1, 0.1), (0.2, 0.1)], t).good_flagged, 0);
    }
}
