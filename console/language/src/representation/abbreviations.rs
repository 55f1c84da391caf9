//! The letters a catalogue abbreviates, learned from the sentences a pool is fitted on:
//! where two sentences with the same goal are the same words except that one has a short
//! word ("ne") where the other has as many words whose first letters spell it ("north
//! east"), each letter is that word. The encoder plugin reads a lone letter the pool never
//! saw by this table (`initials = true`), so "N wall" is read as "north wall". Nothing here
//! names a direction: another catalogue teaches its own abbreviations, or none.

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::path::Path;

use serde::Serialize;

use super::fitted::file_err;
use super::RepresentationError;
use crate::catalogue::Task;

/// The table's file beside a pool (the encoder plugin's `abbreviations::FILE`).
pub const FILE: &str = "initials.json";
/// The learning rule's version, written in the table (and so in the embedding key).
pub const RULE: u32 = 1;
/// Abbreviations have from 2 to this many letters: a longer word is not one.
const MAX_LETTERS: usize = 4;

/// What [`FILE`] holds.
#[derive(Debug, Serialize)]
struct Table<'a> {
    rule: u32,
    letters: &'a BTreeMap<String, String>,
}

/// Letter -> word, from `tasks` (the fitted sentences and their goals). A letter that
/// pairs with two different words is left out.
pub fn learn(tasks: &[Task]) -> BTreeMap<String, String> {
    let mut by_goal: HashMap<[u64; 2], BTreeSet<Vec<String>>> = HashMap::new();
    for t in tasks {
        by_goal.entry(t.goal.map(f64::to_bits)).or_default().insert(words(&t.command));
    }
    let mut seen: BTreeMap<char, BTreeSet<&str>> = BTreeMap::new();
    for group in by_goal.values() {
        for short in group {
            for (i, abbr) in short.iter().enumerate().filter(|(_, w)| is_abbreviation(w)) {
                let n = abbr.len();
                let spelt = group.iter().filter(|long| spells(short, i, long, n));
                for long in spelt {
                    for (letter, word) in abbr.chars().zip(&long[i..i + n]) {
                        seen.entry(letter).or_default().insert(word);
                    }
                }
            }
        }
    }
    seen.into_iter()
        .filter(|(_, words)| words.len() == 1)
        .filter_map(|(l, words)| Some((l.to_string(), words.first()?.to_string())))
        .collect()
}

/// Whether `long` is `short` with its word `i` (of `n` letters) written out as `n` words
/// of two or more letters, each beginning with the abbreviation's letter in turn.
fn spells(short: &[String], i: usize, long: &[String], n: usize) -> bool {
    long.len() + 1 == short.len() + n
        && long[..i] == short[..i]
        && long[i + n..] == short[i + 1..]
        && short[i].chars().zip(&long[i..i + n]).all(|(c, w)| w.len() >= 2 && w.starts_with(c))
}

fn is_abbreviation(w: &str) -> bool {
    (2..=MAX_LETTERS).contains(&w.len()) && w.chars().all(|c| c.is_ascii_lowercase())
}

/// Lower-case words, split at anything that is not a letter or digit (as the tokenizer's
/// first split does).
pub(super) fn words(text: &str) -> Vec<String> {
    text.split(|c: char| !c.is_alphanumeric())
        .filter(|w| !w.is_empty())
        .map(str::to_lowercase)
        .collect()
}

/// Write the table learned from `tasks` into the pool directory `dir`, atomically, unless
/// it already holds this one.
pub fn write_beside_pool(dir: &Path, tasks: &[Task]) -> Result<(), RepresentationError> {
    let letters = learn(tasks);
    let json = serde_json::to_vec_pretty(&Table { rule: RULE, letters: &letters })
        .map_err(|e| RepresentationError::Config(e.to_string()))?;
    let path = dir.join(FILE);
    if std::fs::read(&path).is_ok_and(|old| old == json) {
        return Ok(());
    }
    crate::files::replace(&path, &json).map_err(|e| file_err(&path, format!("cannot write: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn task(command: &str, goal: [f64; 2]) -> Task {
        Task { command: command.into(), goal }
    }

    #[test]
    fn letters_are_learned_from_same_goal_sentences_that_spell_them_out() {
        let tasks = [
            task("Agent, go to the NE corner", [1.0, 1.0]),
            task("Agent, go to the north east corner", [1.0, 1.0]),
            task("reach the SW corner", [-1.0, -1.0]),
            task("reach the south west corner", [-1.0, -1.0]),
            // Same words, another goal: no pair.
            task("go to the NW corner", [1.0, -1.0]),
            task("go to the navigate west corner", [0.0, 0.0]),
        ];
        let t = learn(&tasks);
        let want: BTreeMap<String, String> =
            [("e", "east"), ("n", "north"), ("s", "south"), ("w", "west")]
                .iter()
                .map(|(a, b)| (a.to_string(), b.to_string()))
                .collect();
        assert_eq!(t, want);
    }

    #[test]
    fn a_letter_with_two_words_and_unmatched_sentences_teach_nothing() {
        let tasks = [
            task("go to the NE corner", [1.0, 1.0]),
            task("go to the north east corner", [1.0, 1.0]),
            task("go to the NE corner now", [2.0, 2.0]),
            task("go to the near edge corner now", [2.0, 2.0]),
            // Not the same words around the abbreviation.
            task("reach the SW corner", [-1.0, -1.0]),
            task("find the south west corner", [-1.0, -1.0]),
            // Letters alone are not words that spell it.
            task("reach the s w corner", [-1.0, -1.0]),
        ];
        let t = learn(&tasks);
        assert_eq!(t.len(), 0, "n and e each pair with two words, s and w with none: {t:?}");
        assert!(learn(&[]).is_empty());
    }

    #[test]
    fn the_builtin_training_split_teaches_its_four_compass_letters_and_nothing_else() {
        // Its "NE corner" / "north east corner" pairs (and so on) are all it has to learn from.
        let t = learn(crate::catalogue::Catalogue::builtin().train());
        let got: Vec<(&str, &str)> = t.iter().map(|(l, w)| (l.as_str(), w.as_str())).collect();
        assert_eq!(got, [("e", "east"), ("n", "north"), ("s", "south"), ("w", "west")]);
    }

    #[test]
    fn the_table_is_written_beside_the_pool_and_a_stale_one_replaced() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join(FILE);
        std::fs::write(&path, r#"{"rule": 0, "letters": {}}"#).unwrap();
        let tasks = [
            task("go to the NE corner", [1.0, 1.0]),
            task("go to the north east corner", [1.0, 1.0]),
        ];
        write_beside_pool(dir.path(), &tasks).unwrap();
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        assert_eq!(json["rule"], RULE);
        assert_eq!(json["letters"]["n"], "north");
        assert_eq!(json["letters"]["e"], "east");
        assert_eq!(json["letters"].as_object().unwrap().len(), 2);
    }
}
