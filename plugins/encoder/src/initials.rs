//! Reading a single letter as the word the catalogue abbreviates with it: where the
//! catalogue writes "NE corner" and "north east corner" for the same goal, "N wall" is read
//! as "north wall". The table is learned by the host from the pool's own fitted sentences
//! (murmur's `representation::initials`) and kept beside the pool as [`FILE`]; this side
//! only applies it, and knows nothing of what the letters mean.

use std::collections::{BTreeMap, HashMap};
use std::path::Path;

use serde::Deserialize;

use crate::error::EncoderError;

/// The table's file in a pool directory.
pub const FILE: &str = "initials.json";

/// What [`FILE`] holds: the learning rule's version and letter -> word.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Table {
    rule: u32,
    letters: BTreeMap<String, String>,
}

/// Tokens that join a letter to the word before it ("robot's"): a letter after one is part
/// of that word, not an abbreviation.
const APOSTROPHES: [&str; 3] = ["'", "\u{2019}", "`"];

/// Letter token id -> the fitted word's token id.
#[derive(Debug, Clone, Default)]
pub struct Initials {
    to_word: HashMap<u32, u32>,
    apostrophes: Vec<u32>,
    digest: String,
}

impl Initials {
    /// The table in `pool_dir`, for a tokenizer `vocabulary` (token -> id) and the pool's
    /// fitted token ids `seen` (sorted).
    pub fn load(
        pool_dir: &Path,
        vocabulary: &HashMap<String, u32>,
        seen: &[u32],
    ) -> Result<Self, EncoderError> {
        let path = pool_dir.join(FILE);
        let bad = |msg: String| {
            EncoderError::Config(format!("initials = true: {}: {msg}", path.display()))
        };
        let text = std::fs::read_to_string(&path).map_err(|e| {
            bad(format!("cannot read ({e}): the host writes it beside the pool when it fits one; fit the stage again"))
        })?;
        let table: Table = serde_json::from_str(&text)
            .map_err(|e| bad(format!("not a table of initials ({e}): fit the stage again")))?;
        Self::new(table.rule, &table.letters, vocabulary, seen).map_err(bad)
    }

    /// From `letters` (letter -> word), learned by the host's rule version `rule`. A word that is one token must be a fitted one (else
    /// the table is another pool's); a word the tokenizer splits is not read this way, and a
    /// letter the pool saw itself stays what it is.
    pub fn new(
        rule: u32,
        letters: &BTreeMap<String, String>,
        vocabulary: &HashMap<String, u32>,
        seen: &[u32],
    ) -> Result<Self, String> {
        let fitted = |id: &u32| seen.binary_search(id).is_ok();
        let mut to_word = HashMap::new();
        for (letter, word) in letters {
            if letter.chars().count() != 1 || !crate::stems::is_word(letter) {
                return Err(format!("{letter:?} is not a single letter"));
            }
            let Some(w) = vocabulary.get(word) else { continue };
            if !fitted(w) {
                return Err(format!(
                    "{word:?} (for {letter:?}) is not a word the pool was fitted on: the table belongs to another pool"
                ));
            }
            if let Some(l) = vocabulary.get(letter).filter(|l| !fitted(l)) {
                to_word.insert(*l, *w);
            }
        }
        let apostrophes = APOSTROPHES.iter().filter_map(|a| vocabulary.get(*a).copied()).collect();
        Ok(Self { to_word, apostrophes, digest: digest(rule, letters) })
    }

    /// How many letters are read.
    pub fn len(&self) -> usize {
        self.to_word.len()
    }

    /// Whether none is.
    pub fn is_empty(&self) -> bool {
        self.to_word.is_empty()
    }

    /// A digest of the table and its rule, for the embedding key.
    pub fn digest(&self) -> &str {
        &self.digest
    }

    /// `ids` with every letter that has a word, and does not follow an apostrophe, replaced
    /// by it.
    pub fn apply(&self, ids: &[u32]) -> Vec<u32> {
        let after_apostrophe = |i: usize| i > 0 && self.apostrophes.contains(&ids[i - 1]);
        ids.iter()
            .enumerate()
            .map(|(i, id)| match self.to_word.get(id) {
                Some(w) if !after_apostrophe(i) => *w,
                _ => *id,
            })
            .collect()
    }
}

fn digest(rule: u32, letters: &BTreeMap<String, String>) -> String {
    crate::model_id::hex(&<sha2::Sha256 as sha2::Digest>::digest(format!("{rule}:{letters:?}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn vocab() -> HashMap<String, u32> {
        ["north", "east", "wall", "n", "e", "s", "'", "robot", "a", "ne"]
            .iter()
            .enumerate()
            .map(|(i, w)| (w.to_string(), i as u32))
            .collect()
    }

    fn table(pairs: &[(&str, &str)]) -> BTreeMap<String, String> {
        pairs.iter().map(|(l, w)| (l.to_string(), w.to_string())).collect()
    }

    #[test]
    fn a_letter_is_read_as_its_word_but_not_after_an_apostrophe() {
        let v = vocab();
        // Fitted: north, east, a, ne.
        let i =
            Initials::new(1, &table(&[("n", "north"), ("e", "east")]), &v, &[0, 1, 8, 9]).unwrap();
        assert_eq!(i.len(), 2);
        // "n wall", "robot ' n", "ne" (a fitted word), "s" (no word).
        assert_eq!(i.apply(&[3, 2]), vec![0, 2]);
        assert_eq!(i.apply(&[7, 6, 3]), vec![7, 6, 3], "robot's stays");
        assert_eq!(i.apply(&[9, 4, 5]), vec![9, 1, 5]);
        assert_eq!(i.apply(&[]), Vec::<u32>::new());
    }

    #[test]
    fn a_table_that_is_not_the_pools_is_refused_and_fitted_letters_stay() {
        let v = vocab();
        let err = Initials::new(1, &table(&[("n", "wall")]), &v, &[0, 1]).unwrap_err();
        assert!(err.contains("\"wall\"") && err.contains("another pool"), "{err}");
        let err = Initials::new(1, &table(&[("ne", "north")]), &v, &[0, 1]).unwrap_err();
        assert!(err.contains("not a single letter"), "{err}");
        // "a" is a fitted word itself: it is left as it is.
        let i = Initials::new(1, &table(&[("a", "east")]), &v, &[0, 1, 8]).unwrap();
        assert!(i.is_empty());
        assert_eq!(i.apply(&[8]), vec![8]);
        // A word the tokenizer splits ("pathfind") cannot stand in as one token.
        let i =
            Initials::new(1, &table(&[("p", "pathfind"), ("n", "north")]), &v, &[0, 1]).unwrap();
        assert_eq!(i.len(), 1);
    }

    #[test]
    fn the_file_is_read_from_the_pool_directory_and_its_digest_follows_the_table() {
        let dir = tempfile::tempdir().unwrap();
        let v = vocab();
        let err = Initials::load(dir.path(), &v, &[0, 1]).unwrap_err().to_string();
        assert!(err.contains(FILE) && err.contains("fit the stage again"), "{err}");
        let write = |json: &str| std::fs::write(dir.path().join(FILE), json).unwrap();
        write(r#"{"rule": 1, "letters": {"n": "north"}}"#);
        let a = Initials::load(dir.path(), &v, &[0, 1]).unwrap();
        assert_eq!(a.apply(&[3]), vec![0]);
        write(r#"{"rule": 2, "letters": {"n": "north"}}"#);
        let b = Initials::load(dir.path(), &v, &[0, 1]).unwrap();
        write(r#"{"rule": 1, "letters": {"n": "north", "e": "east"}}"#);
        let c = Initials::load(dir.path(), &v, &[0, 1]).unwrap();
        assert!(a.digest() != b.digest() && a.digest() != c.digest() && b.digest() != c.digest());
        write(r#"{"letters": {"n": "north"}, "extra": 1}"#);
        let err = Initials::load(dir.path(), &v, &[0, 1]).unwrap_err().to_string();
        assert!(err.contains("not a table of initials"), "{err}");
    }
}
