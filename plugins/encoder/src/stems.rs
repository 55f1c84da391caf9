//! Reading a word the pool never saw through the words it did see, by spelling: a closed
//! compound as its parts ("northeast" as "north" "east", not as its first part), else a
//! form as its stem ("northern" as "north", "corners" as "corner"). The tokenizer's
//! vocabulary holds many whole words the catalogue lacks, each its own token, and a pool
//! that leaves unseen tokens out (`unseen_weight = 0`) would drop them all. The rule knows
//! nothing of directions: it is spelling against the fitted vocabulary, for any word.
//! Lengths are counted in bytes, which are letters for the uncased, accent-stripped
//! vocabulary of MiniLM.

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

/// The two parts of `word` when it is a fitted word followed by another (or by a word with a
/// [`stem_of`]), each of at least [`MIN_STEM_LETTERS`]: "northeast" is "north" + "east",
/// "northeastern" "north" + "east" through "eastern". The longest first part wins.
/// `seen` is sorted.
pub fn compound_of<'a>(word: &str, seen: &[&'a str]) -> Option<(&'a str, &'a str)> {
    if !is_word(word) {
        return None;
    }
    let find = |part: &str| seen.binary_search(&part).ok().map(|i| seen[i]);
    (MIN_STEM_LETTERS..=word.len().saturating_sub(MIN_STEM_LETTERS))
        .rev()
        .filter(|&i| word.is_char_boundary(i))
        .find_map(|i| {
            let (head, tail) = word.split_at(i);
            let first = find(head)?;
            let second = find(tail).or_else(|| stem_of(tail, seen.iter().copied()))?;
            Some((first, second))
        })
}

/// How an unseen word is read: as its two parts when it is a compound of fitted words,
/// else as its stem (`seen` sorted).
fn reading<'a>(word: &str, seen: &[&'a str]) -> Option<Vec<&'a str>> {
    match compound_of(word, seen) {
        Some((a, b)) => Some(vec![a, b]),
        None => stem_of(word, seen.iter().copied()).map(|s| vec![s]),
    }
}

/// The fitted whole words (letters only) among a tokenizer `vocabulary` (token -> id), with
/// their ids, sorted by word: what both readings (stems, typos) read unseen words through.
pub(crate) fn fitted_words<'a>(
    vocabulary: &'a HashMap<String, u32>,
    seen: &[u32],
) -> Vec<(&'a str, u32)> {
    let mut words: Vec<(&str, u32)> = vocabulary
        .iter()
        .filter(|(w, id)| seen.binary_search(id).is_ok() && is_word(w))
        .map(|(w, &id)| (w.as_str(), id))
        .collect();
    words.sort_unstable();
    words
}

/// Whether `s` is a whole word: letters only, no punctuation or WordPiece "##".
pub(crate) fn is_word(s: &str) -> bool {
    !s.is_empty() && s.chars().all(char::is_alphabetic)
}

/// Token id substitutions: every vocabulary token outside the pool's fitted vocabulary
/// that is a compound of fitted words or has a stem among them, mapped to their ids.
#[derive(Debug, Clone, Default)]
pub struct Stems {
    to_stem: HashMap<u32, Vec<u32>>,
}

impl Stems {
    /// The substitutions for a tokenizer `vocabulary` (token -> id) and the pool's fitted
    /// token ids `seen`.
    pub fn new(vocabulary: &HashMap<String, u32>, seen: &[u32]) -> Self {
        let seen_words = fitted_words(vocabulary, seen);
        let ids: HashMap<&str, u32> = seen_words.iter().copied().collect();
        let words: Vec<&str> = seen_words.iter().map(|(s, _)| *s).collect();
        let to_stem = vocabulary
            .iter()
            .filter(|(_, id)| seen.binary_search(id).is_err())
            .filter_map(|(w, &id)| {
                let parts = reading(w, &words)?;
                Some((id, parts.iter().map(|p| ids[p]).collect()))
            })
            .collect();
        Self { to_stem }
    }

    /// How many vocabulary tokens are read by a stem or as a compound.
    pub fn len(&self) -> usize {
        self.to_stem.len()
    }

    /// Whether no token is.
    pub fn is_empty(&self) -> bool {
        self.to_stem.is_empty()
    }

    /// The ids of the tokens that have a reading.
    pub fn read_ids(&self) -> Vec<u32> {
        self.to_stem.keys().copied().collect()
    }

    /// A digest of every reading, for the embedding key: caches of vectors made under one
    /// rule (or one vocabulary) are never taken for another's.
    pub fn digest(&self) -> String {
        let mut pairs: Vec<_> = self.to_stem.iter().collect();
        pairs.sort_unstable();
        crate::model_id::hex(&<sha2::Sha256 as sha2::Digest>::digest(format!("{pairs:?}")))
    }

    /// `ids` with every token that has a reading replaced by it (a compound by two).
    pub fn apply(&self, ids: &[u32]) -> Vec<u32> {
        let mut out = Vec::with_capacity(ids.len());
        for id in ids {
            match self.to_stem.get(id) {
                Some(parts) => out.extend_from_slice(parts),
                None => out.push(*id),
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SEEN: [&str; 10] =
        [",", "corner", "east", "ne", "north", "northeast", "the", "to", "top", "west"];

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
        assert_eq!(stems.apply(&[2, 3, 5, 1, 99]), vec![1, 3, 4, 1, 99]);
        assert!(Stems::new(&vocab, &[3]).is_empty());
        assert_eq!(stems.digest(), Stems::new(&vocab, &[1, 4]).digest());
        assert_ne!(stems.digest(), Stems::new(&vocab, &[1]).digest(), "other readings");
    }

    #[test]
    fn a_closed_compound_of_fitted_words_is_read_as_both_not_as_its_first() {
        assert_eq!(compound_of("northwest", &SEEN), Some(("north", "west")));
        assert_eq!(reading("northwest", &SEEN), Some(vec!["north", "west"]));
        // The second part may be read by its stem; the first must be a fitted word.
        assert_eq!(compound_of("northwestern", &SEEN), Some(("north", "west")));
        assert_eq!(compound_of("topcorners", &SEEN), Some(("top", "corner")));
        assert_eq!(compound_of("eastnorth", &SEEN), Some(("east", "north")));
        // Not compounds: a fitted word and an unknown rest, or parts under 3 letters.
        assert_eq!(compound_of("northern", &SEEN), None);
        assert_eq!(reading("northern", &SEEN), Some(vec!["north"]));
        assert_eq!(compound_of("toeast", &SEEN), None);
        // "northeastern": the longest fitted first part ("northeast") with a stemless rest
        // ("ern") is no compound, so "north" + "eastern" (read "east") is.
        assert_eq!(compound_of("northeastern", &SEEN), Some(("north", "east")));
        let vocab: HashMap<String, u32> =
            [("north", 1), ("west", 2), ("northwest", 3)].map(|(w, i)| (w.to_string(), i)).into();
        assert_eq!(Stems::new(&vocab, &[1, 2]).apply(&[3, 1]), vec![1, 2, 1]);
    }
}
