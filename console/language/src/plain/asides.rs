//! Asides that say no place: "once you have finished whatever you are doing, please head to
//! the NE corner, because the inspector will be there". The stage reads every word, and a long
//! aside pulls its readings apart (the ensemble's spread grows and the console asks) though it
//! says nothing of where. Read last, after every other reader has put what it reads as
//! places: each clause (between commas, semicolons, dashes) and each subordinate clause
//! ("because ...", "while ...", "so that ...") without a place word is left out, as long as a
//! place word remains.

use std::borrow::Cow;

use super::directions::is_place_word;
use super::{bare, PREFIX};
use crate::spelling::edits;

/// Words that start a subordinate clause.
const SUBORDINATE: &[&str] = &[
    "because", "since", "while", "whilst", "once", "after", "before", "when", "whenever", "as",
    "so", "though", "although", "unless",
];

/// `sentence` without its asides; unchanged (and not copied) when it has none, or when
/// nothing would be left that says a place.
pub fn plain(sentence: &str) -> Cow<'_, str> {
    let tokens: Vec<&str> = sentence.split_whitespace().collect();
    let start = usize::from(tokens.first() == Some(&PREFIX));
    // A subordinate clause starts at its word ("because ...").
    let clauses =
        super::clauses(&tokens, start, |k| SUBORDINATE.contains(&bare(tokens[k]).as_str()));
    let says_where = |c: &(usize, usize)| tokens[c.0..c.1].iter().any(|t| may_say_where(&bare(t)));
    let kept: Vec<&(usize, usize)> = clauses.iter().filter(|c| says_where(c)).collect();
    if kept.is_empty() || kept.len() == clauses.len() {
        return Cow::Borrowed(sentence);
    }
    let words: Vec<&str> = tokens[..start]
        .iter()
        .chain(kept.iter().flat_map(|c| &tokens[c.0..c.1]))
        .copied()
        .collect();
    Cow::Owned(words.join(" "))
}

/// Words a clause is kept for even when only a slip away ("wset wal" is kept).
const NEAR: &[&str] = &[
    "north", "south", "east", "west", "top", "bottom", "left", "right", "wall", "edge", "side",
    "corner",
];

/// Whether a word says where, or might with one slip in it (short words too: a clause is
/// only left out when it surely says nothing of where).
fn may_say_where(word: &str) -> bool {
    is_place_word(word) || word.len() >= 3 && NEAR.iter().any(|n| edits(word, n) <= 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn asides_without_a_place_are_left_out() {
        for (s, want) in [
            (
                "Once you have finished whatever you are doing, please head to the NE corner, because the inspector is coming.",
                "please head to the NE corner,",
            ),
            (
                "It would be a great help if you could stop at the halfway point of the lower border, as the visitors are coming",
                "It would be a great help if you could stop at the halfway point of the lower border,",
            ),
            (
                "wait at the halfway mark along the right-hand border while the managers talk",
                "wait at the halfway mark along the right-hand border",
            ),
            ("Agent, when you can, the south edge", "Agent, the south edge"),
            ("head to the south wall as soon as you can", "head to the south wall"),
            (
                "the NE corner, once you are done there, and then the north wall",
                "the NE corner, and then the north wall",
            ),
        ] {
            assert_eq!(plain(s), want, "{s}");
        }
    }

    #[test]
    fn what_says_where_stays() {
        for s in
            ["go to the north east corner", "drive west until you hit the wall", "thanks, but no"]
        {
            assert!(matches!(plain(s), Cow::Borrowed(_)), "{s}: {}", plain(s));
        }
    }
}
