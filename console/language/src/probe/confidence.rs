//! Knowing when the decoder does not understand: the ensemble's spread as a flag and, for a
//! pool that keeps its vocabulary, the share of the pool's weight on words it never saw (how
//! far the sentence is from the training support: leaving such words out also leaves out
//! the ensemble's disagreement about them). The thresholds are chosen on validation folds of
//! the training tasks (held-out sentences decoded by an ensemble trained without them), never
//! on the test tasks or paraphrases; then [`FlagCounts`] reports how often they flag
//! sentences that decode badly and well. Where the encoder says which words it read, the
//! place evidence ([`PlaceWords`]) joins the spread and the unseen share is left out: words
//! that name no place are no reason to ask.

use std::sync::Arc;

use murmur_policy_api::host::PluginLibrary;
use serde::{Deserialize, Serialize};

use super::decoder::{distance, GoalData, GoalDecoder, Manifest};
use super::scoring::SplitScore;
use super::validation::{Fold, FoldData, FoldFamily};
use super::{ProbeError, ProbeSettings};
use crate::place_words::PlaceWords;

/// The calibration beside a saved probe (`murmur probe --calibrate`).
pub const CONFIDENCE_FILE: &str = "confidence.json";

/// A sentence decoding farther than this from its goal counts as misunderstood, metres.
pub const BAD_ERROR_M: f64 = 0.5;

/// A chosen threshold and what it did on the validation folds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Calibration {
    /// Flag a sentence when the ensemble spread exceeds this, metres.
    pub threshold_m: f64,
    /// Also flag it when the share of the pool's weight on words the pool never saw exceeds
    /// this (0..1); `None`: the spread alone (no share on the folds, or it did not help).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unseen_share: Option<f64>,
    /// Also flag it when its place words doubt the decoded goal
    /// ([`crate::place_words::PlaceVerdict::doubts`]), with these words learned from the
    /// stage's training sentences; `None`: the encoder does not say which words it read.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub places: Option<PlaceWords>,
    /// On the validation folds' held-out sentences.
    pub validation: FlagCounts,
}

impl Calibration {
    /// Whether a sentence decoded with `spread_m`, `unseen` share and (when known) a
    /// `place_doubt` is flagged.
    pub fn flags(&self, spread_m: f64, unseen: Option<f64>, place_doubt: Option<bool>) -> bool {
        spread_m > self.threshold_m
            || over(self.unseen_share, unseen)
            || (self.places.is_some() && place_doubt == Some(true))
    }

    /// Each row's place doubt (a stage's `[n, 3]` `outputs`: goal, spread), when this uses
    /// place words and the encoder said which `words` each row has.
    pub fn place_doubts(
        &self,
        outputs: &[f32],
        words: Option<&[Vec<String>]>,
    ) -> Option<Vec<bool>> {
        let (places, words) = self.places.as_ref().zip(words)?;
        let goals = outputs.chunks_exact(3).map(|r| [f64::from(r[0]), f64::from(r[1])]);
        Some(words.iter().zip(goals).map(|(w, g)| places.verdict(w, g).doubts()).collect())
    }

    /// "flag threshold 0.144 m", "flag threshold 0.011 m or unseen share 0.30" or "flag
    /// threshold 0.050 m or place words in doubt".
    pub fn rule(&self) -> String {
        let share = self.unseen_share.map_or(String::new(), |u| format!(" or unseen share {u:.2}"));
        let places = if self.places.is_some() { " or place words in doubt" } else { "" };
        format!("flag threshold {:.3} m{share}{places}", self.threshold_m)
    }
}

/// Whether a share is above a limit (false when either is absent).
fn over(limit: Option<f64>, share: Option<f64>) -> bool {
    matches!((limit, share), (Some(l), Some(s)) if s > l)
}

/// One held-out sentence as a fold's ensemble read it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FoldRead {
    /// The members' spread, metres.
    pub spread_m: f64,
    /// The share of the pool's weight on words its fold never saw, if the pool reports one.
    pub unseen: Option<f64>,
    /// Whether its place words (learned from the fold's training rows) doubt its decoded
    /// goal, if the encoder says which words it read.
    pub place_doubt: Option<bool>,
    /// Distance of the ensemble's goal from the sentence's goal, metres.
    pub error_m: f64,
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
        Self::tally(points.iter().map(|&(spread, err)| (spread > threshold, err)))
    }

    /// Count `(flagged, error)` pairs.
    pub fn tally(items: impl IntoIterator<Item = (bool, f64)>) -> Self {
        let mut c = Self::default();
        for (flagged, err) in items {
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
        Self::tally(
            s.per_task.iter().map(|t| (t.estimate.spread_m > threshold, t.ensemble_error_m)),
        )
    }

    /// [`Self::of_split`] against `c`, with each sentence's unseen share when the pool
    /// reports one.
    pub fn of_split_by(s: &SplitScore, c: &Calibration, shares: Option<&[f64]>) -> Self {
        Self::tally(s.per_task.iter().enumerate().map(|(i, t)| {
            let unseen = shares.and_then(|u| u.get(i).copied());
            (c.flags(t.estimate.spread_m, unseen, None), t.ensemble_error_m)
        }))
    }

    fn youden(&self) -> f64 {
        let rate = |a: usize, b: usize| if b == 0 { 0.0 } else { a as f64 / b as f64 };
        rate(self.bad_flagged, self.bad) - rate(self.good_flagged, self.good)
    }
}

/// The threshold that best separates bad from good points (largest true-positive rate
/// minus false-positive rate; ties: the larger threshold, fewer questions to the operator).
pub fn choose_threshold(points: &[(f64, f64)]) -> f64 {
    let reads: Vec<FoldRead> = points
        .iter()
        .map(|&(spread_m, error_m)| FoldRead { spread_m, unseen: None, place_doubt: None, error_m })
        .collect();
    choose_rule(&reads).threshold_m
}

/// Most unseen-share limits tried (quantiles of the folds' shares), so the joint choice
/// stays quick on a thousand sentences.
const SHARE_CANDIDATES: usize = 100;

/// What [`choose_rule`] chose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rule {
    /// The spread threshold, metres.
    pub threshold_m: f64,
    /// The unseen-share limit, if the share is used.
    pub unseen_share: Option<f64>,
    /// Whether the place words' doubt is used.
    pub places: bool,
}

/// The rule that best separates bad from good reads (flagged when any of its parts says so;
/// the largest true-positive minus false-positive rate). When every read has a place verdict,
/// it is the place doubt with the spread threshold that best joins it, and the unseen share
/// is not used. Otherwise the spread, and the share only when every read has one and it
/// separates strictly better than the spread alone. Ties keep the larger limit (fewer
/// questions to the operator).
pub fn choose_rule(reads: &[FoldRead]) -> Rule {
    let places = !reads.is_empty() && reads.iter().all(|r| r.place_doubt.is_some());
    let youden = |t: f64, u: Option<f64>| {
        FlagCounts::tally(reads.iter().map(|r| {
            let doubt = places && r.place_doubt == Some(true);
            (doubt || r.spread_m > t || over(u, r.unseen), r.error_m)
        }))
        .youden()
    };
    let mut spreads: Vec<f64> = reads.iter().map(|r| r.spread_m).collect();
    spreads.push(0.0);
    spreads.sort_by(f64::total_cmp);
    spreads.dedup();
    // The best spread threshold with limit `u` (ties: the larger threshold, up to the
    // largest spread, which flags nothing: the other parts may do best alone).
    let best_spread = |u: Option<f64>| {
        spreads.iter().map(|&t| (t, youden(t, u))).fold(
            (f64::INFINITY, f64::NEG_INFINITY),
            |best, (t, j)| if j >= best.1 { (t, j) } else { best },
        )
    };
    let (plain, plain_j) = best_spread(None);
    let rule = |threshold_m, unseen_share| Rule { threshold_m, unseen_share, places };
    if places {
        return rule(plain, None);
    }
    let Some(mut shares) = reads.iter().map(|r| r.unseen).collect::<Option<Vec<f64>>>() else {
        return rule(plain, None);
    };
    shares.sort_by(f64::total_cmp);
    shares.dedup();
    let step = shares.len().div_ceil(SHARE_CANDIDATES).max(1);
    let mut best = (plain, None, plain_j);
    for &u in shares.iter().rev().step_by(step) {
        let (t, j) = best_spread(Some(u));
        if j > best.2 + 1e-12 {
            best = (t, Some(u), j);
        }
    }
    rule(best.0, best.1)
}

/// Train an ensemble of `seeds` on each fold (data from `data`) and collect each held-out
/// sentence's spread, unseen share (when the fold data has it) and error; choose the rule on
/// them ([`choose_rule`]).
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
    let mut reads = Vec::new();
    let folds: Vec<&Fold> = families.iter().flat_map(|f| &f.folds).collect();
    let started = std::time::Instant::now();
    for (k, fold) in folds.iter().enumerate() {
        // A fold fitted from an empty cache takes tens of seconds: say where the fit is.
        eprintln!(
            "murmur:   flag calibration: fold {} / {} ({:.0} s so far) ...",
            k + 1,
            folds.len(),
            started.elapsed().as_secs_f64()
        );
        let d = data(fold)?;
        let manifest = Manifest::unsaved(d.dim, "calibration fold");
        let train = GoalData { dim: d.dim, x: &d.train_x, goals: &d.train_goals };
        let (mut dec, _) = GoalDecoder::fit(lib, settings, seeds, train, None, manifest)?;
        let est = dec.estimate(&d.val_x)?;
        let lexicon =
            d.train_words.as_ref().map(|w| PlaceWords::learn(w, &d.train_goals, &d.places));
        reads.extend(est.iter().zip(&d.val_goals).enumerate().map(|(i, (e, g))| {
            FoldRead {
                spread_m: e.spread_m,
                unseen: d.val_unseen.as_ref().and_then(|u| u.get(i).copied()),
                place_doubt: lexicon
                    .as_ref()
                    .zip(d.val_words.as_ref().and_then(|w| w.get(i)))
                    .map(|(l, words)| l.verdict(words, e.goal).doubts()),
                error_m: distance(e.goal, *g),
            }
        }));
    }
    let r = choose_rule(&reads);
    // The words themselves are learned from the whole catalogue when the stage is fitted.
    let places = r.places.then(PlaceWords::default);
    let c = Calibration {
        threshold_m: r.threshold_m,
        unseen_share: r.unseen_share,
        places,
        validation: FlagCounts::default(),
    };
    let validation = FlagCounts::tally(
        reads.iter().map(|r| (c.flags(r.spread_m, r.unseen, r.place_doubt), r.error_m)),
    );
    Ok(Calibration { validation, ..c })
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

    fn read(spread_m: f64, unseen: f64, error_m: f64) -> FoldRead {
        FoldRead { spread_m, unseen: Some(unseen), place_doubt: None, error_m }
    }

    #[test]
    fn the_unseen_share_is_used_only_where_it_separates_what_the_spread_cannot() {
        // Two bad reads the members agree on (spread 0.01) but whose words were unseen, one
        // bad read with a large spread, and good reads with some unseen words and small spreads.
        let reads = [
            read(0.01, 0.6, 1.2),
            read(0.012, 0.5, 0.9),
            read(0.3, 0.0, 0.8),
            read(0.01, 0.2, 0.1),
            read(0.02, 0.3, 0.05),
            read(0.011, 0.0, 0.02),
            read(0.015, 0.1, 0.2),
        ];
        let Rule { threshold_m: t, unseen_share: u, places } = choose_rule(&reads);
        assert!(!places, "no read has a place verdict");
        let c = Calibration {
            threshold_m: t,
            unseen_share: u,
            places: None,
            validation: FlagCounts::default(),
        };
        let counts = FlagCounts::tally(
            reads.iter().map(|r| (c.flags(r.spread_m, r.unseen, None), r.error_m)),
        );
        assert_eq!(
            counts,
            FlagCounts { bad: 3, bad_flagged: 3, good: 4, good_flagged: 0 },
            "{c:?}"
        );
        assert!(
            u.is_some_and(|u| (0.3..0.5).contains(&u)),
            "the largest limit that separates: {u:?}"
        );
        assert!((0.02..0.3).contains(&t), "{t}");
        assert_eq!(
            c.rule(),
            format!("flag threshold {t:.3} m or unseen share {:.2}", u.unwrap_or(0.0))
        );
        // The same reads without shares, or with shares that add nothing: the spread alone.
        let blind: Vec<FoldRead> = reads.iter().map(|r| FoldRead { unseen: None, ..*r }).collect();
        assert_eq!(choose_rule(&blind).unseen_share, None);
        let flat: Vec<FoldRead> =
            reads.iter().map(|r| FoldRead { unseen: Some(0.2), ..*r }).collect();
        assert_eq!(choose_rule(&flat), choose_rule(&blind));
        let mut one_missing = reads.to_vec();
        one_missing[3].unseen = None;
        assert_eq!(
            choose_rule(&one_missing).unseen_share,
            None,
            "a share for every read or none is used"
        );
    }

    #[test]
    fn with_place_verdicts_the_place_doubt_joins_the_spread_and_the_share_is_left_out() {
        // Two bad reads whose place words doubt them, one bad read only its spread shows,
        // good reads with unseen words (which must not matter) and one with a place doubt.
        let read = |spread_m, unseen, doubt, error_m| FoldRead {
            spread_m,
            unseen: Some(unseen),
            place_doubt: Some(doubt),
            error_m,
        };
        let reads = [
            read(0.01, 0.1, true, 1.2),
            read(0.012, 0.0, true, 0.9),
            read(0.3, 0.0, false, 0.8),
            read(0.01, 0.9, false, 0.1),
            read(0.02, 0.8, false, 0.05),
            read(0.011, 0.0, true, 0.02),
            read(0.015, 0.7, false, 0.2),
        ];
        let r = choose_rule(&reads);
        assert!(r.places && r.unseen_share.is_none(), "{r:?}");
        assert!((0.02..0.3).contains(&r.threshold_m), "{r:?}");
        // Place doubt alone catches every bad read: the spread threshold goes above them all.
        let alone: Vec<FoldRead> =
            reads.iter().map(|r| FoldRead { place_doubt: Some(r.error_m > 0.5), ..*r }).collect();
        assert_eq!(choose_rule(&alone).threshold_m, 0.3, "the largest spread: nothing added");
    }
}
