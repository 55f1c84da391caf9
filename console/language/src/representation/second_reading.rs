//! The sense check (`[sense]`): a location word used in a sense the catalogue never shows
//! ("right in the middle", "right, now the corner") votes for a direction in a stage that
//! reads each word on its own. The encoder plugin learns, with the pool, each location
//! word's contextual state over the fitted sentences and how far a fitted occurrence lies
//! from the others; an encoder opened with `sense = true` leaves out words further than
//! that. This side names the location words (the catalogue's own phrases) and re-reads
//! through that encoder only the sentences the stage's flags already doubt: read everywhere,
//! the check also drops the direction of short commands ("upper right, now"; measured in
//! docs/research/language.md).

use std::collections::BTreeSet;

use murmur_encoder_config::SenseConfig;
use serde::{Deserialize, Serialize};

use super::abbreviations;
use super::augment::Vocabulary;
use super::RepresentationError;
use crate::catalogue::Catalogue;
use crate::probe::Calibration;

/// The file the plugin writes beside the pool (its `second_reading::FILE`).
pub const FILE: &str = "sense.json";

/// `[tasks.representation.sense]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SenseSettings {
    /// The encoder layer whose token states are compared (1 = after the first block;
    /// MiniLM has 6). Layer 3 separated best on read paraphrase files (disclosed in the docs).
    pub layer: usize,
}

impl SenseSettings {
    /// Check it against the rest of the stage: the re-read is asked for flagged sentences,
    /// through the pool's own reading.
    pub fn check(&self, has_pool: bool, has_flags: bool) -> Result<(), RepresentationError> {
        let bad = |m: &str| Err(RepresentationError::Config(format!("sense: {m}")));
        if self.layer == 0 {
            return bad("layer must be at least 1: layer 0 (the input embeddings) has no context");
        }
        if !has_pool {
            return bad("the check is fitted with the attention pool: add [encoder.attention]");
        }
        if !has_flags {
            return bad(
                "only sentences the flags doubt are re-read (read everywhere it breaks short \
                 commands): add [flags]",
            );
        }
        Ok(())
    }

    /// The pool fit's `[sense]` table, naming `cat`'s training location words.
    pub fn pool_sense(&self, cat: &Catalogue) -> SenseConfig {
        SenseConfig { layer: self.layer, words: location_words(cat) }
    }
}

/// The lower-case words of the training split's location phrases, sorted.
pub fn location_words(cat: &Catalogue) -> Vec<String> {
    let vocab = Vocabulary::of_train(cat);
    let words: BTreeSet<String> = vocab
        .locations
        .iter()
        .filter_map(|&i| cat.locations().get(i))
        .flat_map(|l| abbreviations::words(&l.phrase))
        .collect();
    words.into_iter().collect()
}

/// Rows of the stage's `[n, 3]` outputs (goal, spread) that `calibration` flags, with each
/// row's unseen share when the pool reports one and its place doubt when the encoder says
/// which words it read.
pub fn flagged_rows(
    outputs: &[f32],
    shares: Option<&[f64]>,
    place_doubts: Option<&[bool]>,
    calibration: &Calibration,
) -> Vec<usize> {
    let at = |v: Option<&[bool]>, i: usize| v.and_then(|v| v.get(i).copied());
    outputs
        .chunks_exact(3)
        .enumerate()
        .filter(|(i, row)| {
            let share = shares.and_then(|s| s.get(*i).copied());
            calibration.flags(f64::from(row[2]), share, at(place_doubts, *i))
        })
        .map(|(i, _)| i)
        .collect()
}

/// Put `replacement` (`[rows.len(), dim]`) into `outputs` at `rows`.
pub fn splice(outputs: &mut [f32], dim: usize, rows: &[usize], replacement: &[f32]) {
    for (k, &i) in rows.iter().enumerate() {
        outputs[i * dim..(i + 1) * dim].copy_from_slice(&replacement[k * dim..(k + 1) * dim]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::probe::FlagCounts;

    #[test]
    fn the_location_words_are_the_training_phrases_words() {
        let words = location_words(&Catalogue::builtin());
        for w in ["north", "east", "corner", "right", "top", "ne"] {
            assert!(words.contains(&w.to_string()), "{w} missing from {words:?}");
        }
        for w in ["go", "the", "agent"] {
            assert!(!words.contains(&w.to_string()), "{w} is a template's word: {words:?}");
        }
        let sense = SenseSettings { layer: 3 }.pool_sense(&Catalogue::builtin());
        assert_eq!((sense.layer, sense.words), (3, words));
    }

    #[test]
    fn only_flagged_rows_are_reread_and_spliced_back() {
        let mut cal = Calibration {
            threshold_m: 0.1,
            unseen_share: Some(0.5),
            places: None,
            validation: FlagCounts::default(),
        };
        // Spreads 0.05 (sure), 0.2 (flagged), 0.05 with share 0.7 (flagged).
        let mut out = vec![1.0, 1.0, 0.05, 2.0, 2.0, 0.2, 3.0, 3.0, 0.05];
        let rows = flagged_rows(&out, Some(&[0.0, 0.0, 0.7]), None, &cal);
        assert_eq!(rows, [1, 2]);
        assert_eq!(flagged_rows(&out, None, None, &cal), [1]);
        // Place doubts count only in a calibration that uses place words.
        let doubts = [true, false, false];
        assert_eq!(flagged_rows(&out, None, Some(&doubts), &cal), [1]);
        cal.places = Some(crate::place_words::PlaceWords::default());
        assert_eq!(flagged_rows(&out, None, Some(&doubts), &cal), [0, 1]);
        splice(&mut out, 3, &rows, &[9.0, 9.0, 0.0, 8.0, 8.0, 0.0]);
        assert_eq!(out, [1.0, 1.0, 0.05, 9.0, 9.0, 0.0, 8.0, 8.0, 0.0]);
    }

    #[test]
    fn the_check_needs_a_pool_flags_and_a_layer_with_context() {
        let s = SenseSettings { layer: 3 };
        assert!(s.check(true, true).is_ok());
        for (layer, pool, flags, says) in
            [(0, true, true, "layer"), (3, false, true, "attention"), (3, true, false, "[flags]")]
        {
            let e = SenseSettings { layer }.check(pool, flags).unwrap_err().to_string();
            assert!(e.contains(says), "{e}");
        }
    }
}
