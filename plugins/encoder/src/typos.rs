//! Reading a slip of the keyboard as the fitted word it was meant to be: "rigth" as
//! "right", "nrth" as "north". Only for a word the tokenizer does not know (it splits it
//! into pieces: "rig", "##th"), so an English word one letter from a catalogue word
//! ("might", "past", "worth" are each one token) is never taken for it. Like `stems`, it is
//! spelling against the fitted vocabulary and knows nothing of what a word means. With
//! `stems` on too, a slip may also be of a word the stems read ("norhteast" of "northeast",
//! which they read as "north" "east"). A split word that is no slip may be an abbreviation
//! by dropped letters ("btm" of "bottom", "crnr" of "corner"): its first and last letters
//! and the rest in order, of one fitted word only.

use std::collections::HashMap;

use crate::stems::is_word;

/// A word is read as a fitted word of at least this many letters: shorter ones have too
/// many neighbours one edit away.
pub const MIN_TARGET_LETTERS: usize = 4;
/// Only slips of words with at least this many letters are read.
pub const MIN_SLIP_LETTERS: usize = 3;
/// The rule's version, in the embedding key: bump it when the rule changes, so vectors
/// cached under the old rule are not taken for the new one's.
pub const RULE: u32 = 3;
/// An abbreviation drops at least this many letters (one fewer is a slip, read by [`meant`]).
pub const MIN_DROPPED_LETTERS: usize = 2;

/// Whether `a` becomes `b` by exactly one edit: a letter replaced, inserted or deleted, or
/// two neighbouring letters swapped.
pub fn one_edit(a: &str, b: &str) -> bool {
    let (a, b): (Vec<char>, Vec<char>) = (a.chars().collect(), b.chars().collect());
    if a == b || a.len().abs_diff(b.len()) > 1 {
        return false;
    }
    let head = a.iter().zip(&b).take_while(|(x, y)| x == y).count();
    let (ra, rb) = (&a[head..], &b[head..]);
    match ra.len().cmp(&rb.len()) {
        std::cmp::Ordering::Equal => {
            ra[1..] == rb[1..]
                || (ra.len() >= 2 && ra[0] == rb[1] && ra[1] == rb[0] && ra[2..] == rb[2..])
        }
        std::cmp::Ordering::Less => ra == &rb[1..],
        std::cmp::Ordering::Greater => &ra[1..] == rb,
    }
}

/// The one fitted word among `seen` (of at least [`MIN_TARGET_LETTERS`]) that `word` is a
/// single edit from; `None` when there is none or more than one.
pub fn meant<'a>(word: &str, seen: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    let n = word.chars().count();
    if n < MIN_SLIP_LETTERS || !is_word(word) {
        return None;
    }
    // Lengths first: with the stems' words there are thousands of targets, and a word more
    // than a letter longer or shorter is never one edit away.
    let mut near = seen.into_iter().filter(|s| {
        let m = s.chars().count();
        m >= MIN_TARGET_LETTERS && m.abs_diff(n) <= 1 && one_edit(word, s)
    });
    let first = near.next()?;
    near.next().is_none().then_some(first)
}

/// Whether `short` keeps `long`'s first and last letters and some of the others, in order.
fn keeps_ends_and_order(short: &str, long: &str) -> bool {
    let mut rest = long.chars();
    short.chars().next() == long.chars().next()
        && short.chars().last() == long.chars().last()
        && short.chars().all(|c| rest.any(|l| l == c))
}

/// The one fitted word among `fitted` (of at least [`MIN_TARGET_LETTERS`]) that `word`
/// abbreviates by dropping at least [`MIN_DROPPED_LETTERS`] letters ("btm" of "bottom");
/// `None` when there is none or more than one.
pub fn abbreviates<'a>(word: &str, fitted: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    let n = word.chars().count();
    if n < MIN_SLIP_LETTERS || !is_word(word) {
        return None;
    }
    let shortest = MIN_TARGET_LETTERS.max(n + MIN_DROPPED_LETTERS);
    let mut full = fitted
        .into_iter()
        .filter(|f| f.chars().count() >= shortest && keeps_ends_and_order(word, f));
    let first = full.next()?;
    full.next().is_none().then_some(first)
}

/// The tokenizer's pieces and the whole words a slip may be of, for reading slips.
#[derive(Debug, Clone, Default)]
pub struct Typos {
    /// Every token's text (WordPiece continuations keep their "##").
    pieces: HashMap<u32, String>,
    /// The words a slip is read as (letters only) and their ids, sorted: the fitted ones,
    /// and those another reading turns into fitted ones.
    targets: Vec<(String, u32)>,
    /// The words an abbreviation is read as: the fitted ones only, sorted. The stems' words
    /// are thousands of English words, and dropped letters match far more loosely than a
    /// slip, so among them nearly every abbreviation would be ambiguous or misread.
    fitted: Vec<(String, u32)>,
}

impl Typos {
    /// For a tokenizer `vocabulary` (token -> id), the pool's fitted token ids `seen`, and
    /// the ids of the words `also` read as fitted ones (the stems' words; may be empty).
    pub fn new(vocabulary: &HashMap<String, u32>, seen: &[u32], also: &[u32]) -> Self {
        let pieces: HashMap<u32, String> =
            vocabulary.iter().map(|(w, &id)| (id, w.clone())).collect();
        let mut fitted: Vec<(String, u32)> = crate::stems::fitted_words(vocabulary, seen)
            .into_iter()
            .map(|(w, id)| (w.to_string(), id))
            .collect();
        fitted.sort_unstable();
        fitted.dedup();
        let mut targets = fitted.clone();
        let words = also.iter().filter_map(|id| Some((pieces.get(id)?.clone(), *id)));
        targets.extend(words.filter(|(w, _)| is_word(w)));
        targets.sort_unstable();
        targets.dedup();
        Self { pieces, targets, fitted }
    }

    /// `ids` with every word split into two or more pieces that is one edit from a single
    /// fitted word, or else abbreviates a single fitted word, replaced by that word's one
    /// token.
    pub fn apply(&self, ids: &[u32]) -> Vec<u32> {
        let mut out = Vec::with_capacity(ids.len());
        let mut i = 0;
        while i < ids.len() {
            let end = i + 1 + ids[i + 1..].iter().take_while(|id| self.continues(**id)).count();
            match self.reading(&ids[i..end]) {
                Some(id) => out.push(id),
                None => out.extend_from_slice(&ids[i..end]),
            }
            i = end;
        }
        out
    }

    fn continues(&self, id: u32) -> bool {
        self.pieces.get(&id).is_some_and(|p| p.starts_with("##"))
    }

    /// The fitted word a split word's pieces were meant as.
    fn reading(&self, word: &[u32]) -> Option<u32> {
        if word.len() < 2 {
            return None;
        }
        let text: String = word
            .iter()
            .map(|id| self.pieces.get(id).map_or("", |p| p.trim_start_matches("##")))
            .collect();
        match meant(&text, words(&self.targets)) {
            Some(target) => id_of(&self.targets, target),
            None => id_of(&self.fitted, abbreviates(&text, words(&self.fitted))?),
        }
    }
}

/// The words of a sorted (word, id) list.
fn words(list: &[(String, u32)]) -> impl Iterator<Item = &str> {
    list.iter().map(|(w, _)| w.as_str())
}

/// The id of `word` in a sorted (word, id) list.
fn id_of(list: &[(String, u32)], word: &str) -> Option<u32> {
    let i = list.binary_search_by(|(w, _)| w.as_str().cmp(word)).ok()?;
    Some(list[i].1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_edit_is_a_letter_replaced_inserted_deleted_or_two_neighbours_swapped() {
        for (a, b) in [("rigth", "right"), ("nrth", "north"), ("sout", "south"), ("lef", "left")] {
            assert!(one_edit(a, b), "{a} -> {b}");
            assert!(one_edit(b, a), "{b} -> {a}");
        }
        assert!(one_edit("wast", "west"));
        assert!(!one_edit("west", "west"), "the same word is no edit");
        assert!(!one_edit("east", "west"), "two letters replaced");
        assert!(!one_edit("nortwestt", "northwest"), "two edits");
        assert!(one_edit("rihgt", "right"), "two neighbours swapped");
        assert!(!one_edit("tighr", "right"), "a swap of letters two apart is two edits");
    }

    #[test]
    fn a_slip_is_read_as_the_one_fitted_word_it_is_an_edit_from() {
        let seen = ["north", "south", "right", "left", "edge", "the", "ne"];
        assert_eq!(meant("nrth", seen), Some("north"));
        assert_eq!(meant("lef", seen), Some("left"));
        // Short targets are never meant ("th" is an edit from "the"), nor short slips.
        assert_eq!(meant("thee", seen), None);
        assert_eq!(meant("ne", seen), None);
        // Two fitted words an edit away: it cannot say which.
        assert_eq!(meant("sorth", seen), None);
        assert_eq!(meant("n0rth", seen), None, "letters only");
    }

    #[test]
    fn an_abbreviation_keeps_the_ends_and_the_order_of_one_fitted_word() {
        let fitted = ["bottom", "corner", "north", "south", "right", "edge", "the"];
        assert_eq!(abbreviates("btm", fitted), Some("bottom"));
        assert_eq!(abbreviates("crnr", fitted), Some("corner"));
        assert_eq!(abbreviates("sth", fitted), Some("south"));
        assert_eq!(abbreviates("bot", fitted), None, "the last letter differs");
        assert_eq!(abbreviates("bmt", fitted), None, "letters out of order");
        assert_eq!(abbreviates("eg", fitted), None, "too short");
        assert_eq!(abbreviates("nrth", fitted), None, "one letter dropped is a slip");
        assert_eq!(abbreviates("nh", ["north", "nth"]), None, "too short");
        assert_eq!(abbreviates("sth", ["south", "smooth"]), None, "two fitted words");
        assert_eq!(abbreviates("b0m", fitted), None, "letters only");
    }

    #[test]
    fn only_words_split_into_pieces_are_read_and_each_becomes_one_token() {
        let vocab: HashMap<String, u32> = [
            ("right", 1),
            ("rig", 2),
            ("##th", 3),
            ("night", 4),
            ("go", 5),
            ("north", 6),
            ("nr", 7),
            ("##most", 8),
        ]
        .into_iter()
        .map(|(w, i)| (w.to_string(), i))
        .collect();
        let typos = Typos::new(&vocab, &[1, 5, 6], &[]);
        // "go rigth", "night" (one token, an English word), "nrth", "rightmost".
        assert_eq!(typos.apply(&[5, 2, 3]), vec![5, 1]);
        assert_eq!(typos.apply(&[4, 5]), vec![4, 5], "a word the tokenizer knows is kept");
        assert_eq!(typos.apply(&[7, 3, 5]), vec![6, 5]);
        assert_eq!(typos.apply(&[1, 8]), vec![1, 8], "more than an edit from any word");
        assert_eq!(typos.apply(&[]), Vec::<u32>::new());
    }

    #[test]
    fn a_slip_may_be_of_a_word_another_reading_turns_into_fitted_ones() {
        let vocab: HashMap<String, u32> =
            [("north", 1), ("east", 2), ("northeast", 3), ("nor", 4), ("##ht", 5), ("##east", 6)]
                .into_iter()
                .map(|(w, i)| (w.to_string(), i))
                .collect();
        // "norhteast": "nor" "##ht" "##east", one swap from "northeast", which the stems read.
        let only_fitted = Typos::new(&vocab, &[1, 2], &[]);
        assert_eq!(only_fitted.apply(&[4, 5, 6]), vec![4, 5, 6], "not a fitted word");
        let with_stems = Typos::new(&vocab, &[1, 2], &[3]);
        assert_eq!(with_stems.apply(&[4, 5, 6]), vec![3]);
        // The fitted words are still reached, and a word is listed once.
        let twice = Typos::new(&vocab, &[1, 2], &[3, 3, 1]);
        assert_eq!(twice.targets.len(), 3);
    }

    #[test]
    fn a_split_word_that_is_no_slip_is_read_as_the_fitted_word_it_abbreviates() {
        let vocab: HashMap<String, u32> = [
            ("bottom", 1),
            ("edge", 2),
            ("bt", 3),
            ("##m", 4),
            ("bot", 5),
            ("bantam", 6),
            ("bo", 7),
            ("##tm", 8),
        ]
        .into_iter()
        .map(|(w, i)| (w.to_string(), i))
        .collect();
        // "btm edge" reads as "bottom edge"; "bot" is one token, a word, and kept.
        let typos = Typos::new(&vocab, &[1, 2], &[]);
        assert_eq!(typos.apply(&[3, 4, 2]), vec![1, 2]);
        assert_eq!(typos.apply(&[5, 2]), vec![5, 2]);
        // "botm" is one letter from "bottom": read as a slip, the same word.
        assert_eq!(typos.apply(&[7, 8]), vec![1]);
        // A word the stems read is no abbreviation's target, so "bantam" (b..t..m) adds no
        // doubt.
        let with_stems = Typos::new(&vocab, &[1, 2], &[6]);
        assert_eq!(with_stems.apply(&[3, 4, 2]), vec![1, 2]);
    }
}
