//! Reading a word the pool never saw by its stem: "northern" as "north", "corners" as
//! "corner", when the pool was fitted on sentences with the shorter word. The tokenizer's
//! vocabulary holds many whole words the catalogue lacks, each its own token, and a pool
//! that leaves unseen tokens out (`unseen_weight = 0`) would drop them all. The rule knows
//! nothing of directions: it is spelling against the fitted vocabulary, for any word.

use std::collections::HashMap;

/// A stem has at least this many letters: the catalogue's two-letter words ("ne", "se",
/// "sw", "to") would otherwise read "new", "seat", "sweet", "top".
pub const MIN_STEM_LETTERS: usize = 3;

/// The stem of `word` among `seen` words: the longest one that `word` begins with (and is
/// not), of at least [`MIN_STEM_LETTERS`] letters and at least half of `word`, so a short
/// word inside a long one ("the" in "thereafter") is not taken for its stem. Letters only:
/// punctuation and WordPiece continuations ("##ern") are never words here.
pub fn stem_of<'a>(word: &str, seen: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    if !is_word(word) {
        return None;
    }
    seen.into_iter()
        .filter(|s| is_word(s) && s.len() >= MIN_STEM_LETTERS && 2 * s.len() >= word.len())
        .filter(|s| s.len() < word.len() && word.starts_with(*s))
        .max_by_key(|s| s.len())
}

fn is_word(s: &str) -> bool {
    !s.is_empty() && s.chars().all(char::is_alphabetic)
}

/// Token id substitutions: every vocabulary token outside the pool's fitted vocabulary
/// that has a stem in it, mapped to the stem's id.
#[derive(Debug, Clone, Default)]
pub struct Stems {
    to_stem: HashMap<u32, u32>,
}

impl Stems {
    /// The substitutions for a tokenizer `vocabulary` (token -> id) and the pool's fitted
    /// token ids `seen`.
    pub fn new(vocabulary: &HashMap<String, u32>, seen: &[u32]) -> Self {
        let seen_words: Vec<(&str, u32)> = vocabulary
            .iter()
            .filter(|(_, id)| seen.binary_search(id).is_ok())
            .map(|(w, &id)| (w.as_str(), id))
            .collect();
        let ids: HashMap<&str, u32> = seen_words.iter().copied().collect();
        let to_stem = vocabulary
            .iter()
            .filter(|(_, id)| seen.binary_search(id).is_err())
            .filter_map(|(w, &id)| {
                let stem = stem_of(w, seen_words.iter().map(|(s, _)| *s))?;
                Some((id, ids[stem]))
            })
            .collect();
        Self { to_stem }
    }

    /// How many vocabulary tokens are read by a stem.
    pub fn len(&self) -> usize {
        self.to_stem.len()
    }

    /// Whether no token is.
    pub fn is_empty(&self) -> bool {
        self.to_stem.is_empty()
    }

    /// `ids` with every token that has a stem replaced by it.
    pub fn apply(&self, ids: &mut [u32]) {
        for id in ids {
            if let Some(&s) = self.to_stem.get(id) {
                *id = s;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SEEN: [&str; 9] = ["north", "northeast", "corner", "east", "the", "to", "ne", "top", ","];

    #[test]
    fn a_word_is_read_by_the_longest_seen_word_it_begins_with() {
        assert_eq!(stem_of("northern", SEEN), Some("north"));
        assert_eq!(stem_of("northeastern", SEEN), Some("northeast"));
        assert_eq!(stem_of("corners", SEEN), Some("corner"));
        assert_eq!(stem_of("eastward", SEEN), Some("east"));
        // A seen word is itself, and a word with no seen beginning has no stem.
        assert_eq!(stem_of("north", SEEN), None);
        assert_eq!(stem_of("wall", SEEN), None);
    }

    #[test]
    fn short_stems_and_short_shares_of_a_word_are_not_stems() {
        // Two letters: "ne" is not the stem of "new", nor "to" of "tonight".
        assert_eq!(stem_of("new", SEEN), None);
        assert_eq!(stem_of("tonight", SEEN), None);
        // Under half the word: "the" is not the stem of "thereafter"; at half it is.
        assert_eq!(stem_of("thereafter", SEEN), None);
        assert_eq!(stem_of("thenal", SEEN), Some("the"));
        assert_eq!(stem_of("topic", SEEN), Some("top"));
        // Punctuation and WordPiece continuations are never words.
        assert_eq!(stem_of("##ern", SEEN), None);
        assert_eq!(stem_of(",,,", SEEN), None);
    }

    #[test]
    fn the_substitutions_map_unseen_ids_to_their_stems_ids_and_leave_the_rest() {
        let vocab: HashMap<String, u32> =
            [("north", 1), ("northern", 2), ("wall", 3), ("corner", 4), ("corners", 5)]
                .into_iter()
                .map(|(w, i)| (w.to_string(), i))
                .collect();
        let stems = Stems::new(&vocab, &[1, 4]);
        assert_eq!(stems.len(), 2);
        let mut ids = vec![2, 3, 5, 1, 99];
        stems.apply(&mut ids);
        assert_eq!(ids, vec![1, 3, 4, 1, 99]);
        assert!(Stems::new(&vocab, &[3]).is_empty());
    }
}
