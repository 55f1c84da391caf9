//! How a decoding stage read a split's sentences before any robot moved: the decoded goals'
//! error and how often its flag would have made the console ask (docs/language.md,
//! "Confidence: when the console asks"). `murmur eval` prints it beside each split's success, so a paraphrase
//! file's flags are measured on the very checkpoint an operator loads.

use serde::Serialize;

use crate::probe::{distance, Calibration, FlagCounts};
use crate::TaskTable;

/// One split, as the stage's decoders read it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SplitUnderstanding {
    /// `train`, `test` or the task file's name.
    pub split: String,
    /// Mean distance of the decoded goal from the sentence's goal, metres.
    pub mean_error_m: f64,
    /// The stage's flag threshold (`None`: fitted without `[flags]`, nothing counted flagged).
    pub threshold_m: Option<f64>,
    /// The stage's unseen-share limit, when its calibration chose one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub unseen_share_limit: Option<f64>,
    /// Whether its calibration also asks when place words doubt the decoded goal.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub places: bool,
    /// Sentences decoding more / less than 0.5 m off, and how many of each were flagged.
    pub flags: FlagCounts,
    /// Every sentence, as read.
    pub sentences: Vec<SentenceRead>,
}

/// One sentence, as the stage read it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SentenceRead {
    /// The sentence (with the catalogue's prefix).
    pub command: String,
    /// Its goal, `[north, east]` metres.
    pub goal: [f64; 2],
    /// The ensemble's goal.
    pub decoded: [f64; 2],
    /// The members' spread, metres.
    pub spread_m: f64,
    /// The share of the pool's weight on words it never saw (when the stage's pool keeps its
    /// vocabulary).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub unseen_share: Option<f64>,
    /// Distance from `decoded` to `goal`, metres.
    pub error_m: f64,
    /// Whether the console would ask before moving (spread or unseen share above the limits,
    /// or place words in doubt).
    pub flagged: bool,
    /// Why its place words doubt the decoded goal, when the stage's calibration uses them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub place_doubt: Option<String>,
    /// Whether the stage read it again, without a location word used in a sense the
    /// catalogue never shows (`[sense]`): it was flagged as first read, and `decoded`,
    /// `spread_m` and `unseen_share` are the second reading's.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub reread: bool,
    /// The words it was read again without.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub set_aside: Vec<String>,
}

impl SplitUnderstanding {
    /// From the stage's raw output rows `[north, east, spread]` (before standardisation),
    /// their goals and sentences, the stage's calibration and each sentence's unseen share
    /// (when its pool reports one) and why its place words doubt each (when the calibration
    /// uses them and the encoder says which words it read: [`crate::Reading::place_doubts`]);
    /// `None` when the rows are not a decoder's (another width) or empty.
    pub fn of(
        split: &str,
        commands: &[String],
        raw: &TaskTable,
        calibration: Option<&Calibration>,
        shares: Option<&[f64]>,
        place_doubts: Option<&[Option<String>]>,
    ) -> Option<Self> {
        if raw.dim != 3 || raw.goals.is_empty() || commands.len() != raw.goals.len() {
            return None;
        }
        let sentences: Vec<SentenceRead> = raw
            .vectors
            .chunks_exact(3)
            .zip(&raw.goals)
            .zip(commands)
            .enumerate()
            .map(|(i, ((v, g), c))| {
                let decoded = [f64::from(v[0]), f64::from(v[1])];
                let spread_m = f64::from(v[2]);
                let unseen_share = shares.and_then(|u| u.get(i).copied());
                let place_doubt = place_doubts.and_then(|d| d.get(i).cloned());
                let doubt = place_doubt.as_ref().map(Option::is_some);
                SentenceRead {
                    command: c.clone(),
                    goal: *g,
                    decoded,
                    spread_m,
                    unseen_share,
                    error_m: distance(decoded, *g),
                    flagged: calibration.is_some_and(|c| c.flags(spread_m, unseen_share, doubt)),
                    place_doubt: place_doubt.flatten(),
                    reread: false,
                    set_aside: Vec::new(),
                }
            })
            .collect();
        let mean_error_m =
            sentences.iter().map(|r| r.error_m).sum::<f64>() / sentences.len() as f64;
        let flags = FlagCounts::tally(sentences.iter().map(|r| (r.flagged, r.error_m)));
        Some(Self {
            split: split.to_string(),
            mean_error_m,
            threshold_m: calibration.map(|c| c.threshold_m),
            unseen_share_limit: calibration.and_then(|c| c.unseen_share),
            places: calibration.is_some_and(|c| c.places.is_some()),
            flags,
            sentences,
        })
    }

    /// Mark the sentences the stage read again: `set_aside[i]`, the words sentence `i` was
    /// read without (empty: read once).
    pub fn with_set_aside(mut self, set_aside: &[Vec<String>]) -> Self {
        for (r, words) in self.sentences.iter_mut().zip(set_aside) {
            r.reread = !words.is_empty();
            r.set_aside.clone_from(words);
        }
        self
    }

    /// The words set aside over every sentence, most often first: `"right" (3), "east" (1)`.
    fn set_aside_words(&self) -> String {
        let mut counts: Vec<(&str, usize)> = Vec::new();
        for w in self.sentences.iter().flat_map(|r| &r.set_aside) {
            match counts.iter_mut().find(|(c, _)| *c == w.as_str()) {
                Some((_, n)) => *n += 1,
                None => counts.push((w.as_str(), 1)),
            }
        }
        counts.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(b.0)));
        let named: Vec<String> = counts.iter().map(|(w, n)| format!("{w:?} ({n})")).collect();
        named.join(", ")
    }

    /// "test   decoded 0.019 m off on average; flagged 0 / 0 decoding > 0.5 m off, 0 / 8 within (threshold 0.133 m)".
    pub fn line(&self) -> String {
        let f = &self.flags;
        let mut share =
            self.unseen_share_limit.map_or(String::new(), |u| format!(" or unseen share {u:.2}"));
        if self.places {
            share.push_str(" or place words in doubt");
        }
        let threshold =
            self.threshold_m.map_or("no flag threshold in this stage".to_string(), |t| {
                format!("threshold {t:.3} m{share}")
            });
        let again = self.sentences.iter().filter(|r| r.reread).count();
        let again = if again == 0 {
            String::new()
        } else {
            format!(
                "; {again} read again without a word used in another sense: {}",
                self.set_aside_words()
            )
        };
        format!(
            "{:<6} decoded {:.3} m off on average; {f} ({threshold}){again}",
            self.split, self.mean_error_m
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_errors_and_flags_from_the_decoded_rows() {
        // Decoded 0.1 m off with spread 0.05; 1.0 m off with spread 0.3; 0.6 m off, spread 0.1.
        let raw = TaskTable::new(
            &[vec![1.0, 0.0, 0.05], vec![0.0, 0.0, 0.3], vec![0.0, 0.6, 0.1]],
            vec![[1.1, 0.0], [1.0, 0.0], [0.0, 0.0]],
        )
        .unwrap();
        let said: Vec<String> = ["a", "b", "c"].map(String::from).to_vec();
        let spread_only = |t: f64| Calibration {
            threshold_m: t,
            unseen_share: None,
            places: None,
            validation: FlagCounts::default(),
        };
        let u = SplitUnderstanding::of("para", &said, &raw, Some(&spread_only(0.2)), None, None)
            .unwrap();
        assert!((u.mean_error_m - (0.1 + 1.0 + 0.6) / 3.0).abs() < 1e-6, "{u:?}");
        assert_eq!(u.flags, FlagCounts { bad: 2, bad_flagged: 1, good: 1, good_flagged: 0 });
        let flagged: Vec<&str> =
            u.sentences.iter().filter(|r| r.flagged).map(|r| r.command.as_str()).collect();
        assert_eq!(flagged, ["b"]);
        assert!((u.sentences[2].error_m - 0.6).abs() < 1e-6 && u.sentences[2].spread_m > 0.09);
        assert!(
            u.line()
                .contains("flagged 1 / 2 decoding > 0.5 m off, 0 / 1 within (threshold 0.200 m)"),
            "{}",
            u.line()
        );
        // Without a threshold nothing is counted flagged, and the line says why.
        // A share limit flags what the spread does not ("c"), and the line says so.
        let both = Calibration { unseen_share: Some(0.5), ..spread_only(0.2) };
        let shared =
            SplitUnderstanding::of("para", &said, &raw, Some(&both), Some(&[0.0, 0.1, 0.7]), None)
                .unwrap();
        assert_eq!(shared.flags, FlagCounts { bad: 2, bad_flagged: 2, good: 1, good_flagged: 0 });
        assert_eq!(shared.sentences[2].unseen_share, Some(0.7));
        assert!(
            shared.line().contains("(threshold 0.200 m or unseen share 0.50)"),
            "{}",
            shared.line()
        );
        let none = SplitUnderstanding::of("para", &said, &raw, None, None, None).unwrap();
        assert_eq!((none.flags.bad_flagged, none.flags.good_flagged), (0, 0));
        assert!(none.line().contains("no flag threshold"), "{}", none.line());
        // Sentences the stage read again are marked, counted on the line and in the JSON.
        assert!(!u.line().contains("read again"), "{}", u.line());
        let right = vec!["right".to_string()];
        let again = u.clone().with_set_aside(&[vec![], right.clone(), vec![]]);
        let line = again.line();
        assert!(
            line.ends_with("; 1 read again without a word used in another sense: \"right\" (1)"),
            "{line}"
        );
        let words = |w: &[&str]| w.iter().map(|s| (*s).to_string()).collect::<Vec<_>>();
        let three =
            u.clone().with_set_aside(&[words(&["right"]), words(&["east", "right"]), vec![]]);
        let line = three.line();
        assert!(
            line.ends_with(
                "; 2 read again without a word used in another sense: \"right\" (2), \"east\" (1)"
            ),
            "{line}"
        );
        let json = serde_json::to_value(&again).unwrap();
        let sentences = json["sentences"].as_array().unwrap();
        let marked: Vec<bool> =
            sentences.iter().map(|r| r.get("reread").is_some_and(|v| v == true)).collect();
        assert_eq!(marked, [false, true, false]);
        let words: Vec<Option<&serde_json::Value>> =
            sentences.iter().map(|r| r.get("set_aside")).collect();
        assert_eq!(words, [None, Some(&serde_json::json!(right)), None]);
        // Plain sentence vectors are not decodes.
        let plain = TaskTable::new(&[vec![0.0; 4]], vec![[0.0, 0.0]]).unwrap();
        assert!(SplitUnderstanding::of("x", &said[..1], &plain, None, None, None).is_none());
        assert!(
            SplitUnderstanding::of("x", &said[..2], &raw, None, None, None).is_none(),
            "sentences and rows differ"
        );
    }
}
