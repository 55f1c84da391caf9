//! Places said by how they relate to another ("next to the NE corner", "the corner that shares
//! the south wall with the SE one", "across the pen"). The stage reads place words, not the
//! relations between them: it goes to the place named as the reference, and the place words
//! agree with it, so nothing else makes the console ask. A sentence with such a word is asked
//! about, once [`crate::plain`] has put the relations it reads as the places they name ("the
//! corner opposite the north-east one", "between the two south corners", "the corner below the
//! top left one"). Not doubted: "between" naming the walls a corner lies between ("the corner
//! between the north and west walls").

use crate::plain::directions::is_place_word;
use crate::plain::relation::heading;
use crate::spelling::{is_or_slip_of, words};

/// Words that place the goal relative to another place.
const RELATIONS: &[&str] = &[
    "opposite",
    "diagonal",
    "diagonally",
    "facing",
    "faces",
    "across",
    "beside",
    "adjacent",
    "neighbouring",
    "neighboring",
    "beyond",
    "except",
    "relative",
    "mirror",
    "above",
    "below",
    "beneath",
    "underneath",
    "neither",
    "nor",
    "farthest",
    "furthest",
    "nearest",
    "closest",
    "share",
    "shares",
    "sharing",
    "equidistant",
    "kitty-corner",
    "catty-corner",
    "cater-corner",
    "catercorner",
    "remaining",
    "clockwise",
    "anticlockwise",
    "counterclockwise",
    "leaves",
    "none",
];

/// Two-word relations ("next to", "away from"), first word then second.
const RELATION_PAIRS: &[(&str, &str)] = &[
    ("next", "to"),
    ("away", "from"),
    ("other", "than"),
    ("far", "from"),
    ("left", "of"),
    ("right", "of"),
    ("north", "of"),
    ("south", "of"),
    ("east", "of"),
    ("west", "of"),
    ("far", "end"),
    ("other", "end"),
    ("other", "corner"),
    ("isn't", "at"),
    ("isn't", "on"),
    ("instead", "of"),
    ("same", "wall"),
    ("that", "wall"),
];
/// Words one edit from a relation word that are words of their own ("either", "cross").
const NOT_SLIPS: &[&str] = &["either", "cross", "leave"];

/// Why `sentence` is doubtful for a reader of place words; `None` when it holds no relation
/// left after its plain reading.
pub fn doubt(sentence: &str) -> Option<String> {
    doubt_plain(&crate::plain::plain(sentence))
}

/// [`doubt`] of a sentence already in the catalogue's words (a [`crate::Reading`]'s `plain`).
pub fn doubt_plain(sentence: &str) -> Option<String> {
    let ws = words(sentence);
    let relation_at = |i: usize| {
        // "across to the east wall" and "across the whole arena" are paths; "across the pen
        // from the charger" a relation.
        let from_follows = ws[i + 1..].iter().take(4).any(|w| w == "from");
        let path =
            ws.get(i + 1).is_some_and(|w| w == "to") || of_the_area(&ws[i + 1..]) && !from_follows;
        let across_the_area = ws[i] == "across" && path;
        RELATIONS.iter().any(|r| is_relation(&ws[i], r))
            && !across_the_area
            && !heading(&ws, i)
            && !a_bare_diagonal(&ws, i)
    };
    if let Some(i) = (0..ws.len()).find(|&i| relation_at(i)) {
        return Some(relation(&ws[i]));
    }
    let pair_at = |i: usize| {
        let found = RELATION_PAIRS
            .iter()
            .find(|(a, b)| ws[i] == *a && ws.get(i + 1) == Some(&b.to_string()));
        found.filter(|_| !of_the_area(&ws[i + 2..]))
    };
    if let Some((a, b)) = (0..ws.len()).find_map(pair_at) {
        return Some(relation(&format!("{a} {b}")));
    }
    between_corners(&ws).then(|| relation("between"))
}

/// Whether word `i` is "diagonal(ly)" with no place after it ("the SE corner, diagonally",
/// "the far diagonal", "straight across the diagonal"): how the place lies, said of a place
/// already named.
fn a_bare_diagonal(ws: &[String], i: usize) -> bool {
    const OBJECT: &[&str] = &["from", "to", "opposite", "across", "of", "away"];
    matches!(ws[i].as_str(), "diagonal" | "diagonally")
        && ws.get(i + 1).is_none_or(|n| !OBJECT.contains(&n.as_str()) && !is_place_word(n))
}

/// Whether the words after a pair's "of" are the whole area ("the upper right of the map"):
/// a part of the arena, not a place beside another.
fn of_the_area(after: &[String]) -> bool {
    const AREA: &[&str] = &[
        "map", "arena", "room", "screen", "area", "field", "space", "pen", "grid", "floor", "board",
    ];
    let first = after.iter().find(|w| !matches!(w.as_str(), "the" | "this" | "our" | "whole"));
    first.is_some_and(|w| AREA.contains(&w.as_str()))
}

/// Whether `word` is `relation` or a slip of it; a place word ("middle", "corner") is never
/// a slip of a relation word one edit away.
fn is_relation(word: &str, relation: &str) -> bool {
    word == relation
        || !is_place_word(word) && !NOT_SLIPS.contains(&word) && is_or_slip_of(word, relation)
}

/// "between" whose first corner-or-wall word after it is a corner ("between the two south
/// corners"), not a wall ("the corner between the north and west walls").
fn between_corners(ws: &[String]) -> bool {
    ws.iter()
        .enumerate()
        .filter(|(_, w)| *w == "between")
        .any(|(i, _)| crate::plain::directions::corner_before_wall(&ws[i + 1..]))
}

fn relation(word: &str) -> String {
    format!(
        "it says the place by how it relates to another (\"{word}\"), which this stage does not read: \
         name the place itself, e.g. \"the north east corner\""
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relations_are_doubted() {
        for s in [
            "Agent, go next to the NE corner",
            "between the NE and SW corners, on the wall",
            "the corner above the top left one",
            "the edge to the left of the east one",
            "the corner that shares a wall with the south-east corner",
            "the corner that's neither the NE corner nor the SW one",
            "the spot opposite the door",
            "the corner oposite the charger",
        ] {
            assert!(doubt(s).is_some(), "{s}");
        }
        assert!(doubt("the spot opposite the door").unwrap().contains("\"opposite\""));
        assert!(doubt("the west wall instead of the door").is_some());
        assert!(doubt("the south-east corner, hmm, no, the middle of that same wall").is_some());
        assert!(doubt("the corner diagonally from the door").is_some());
        assert!(doubt("the corner across the pen from the charger").is_some());
    }

    #[test]
    fn a_place_word_is_no_slip_of_a_relation() {
        assert!(!is_relation("middle", "middles"), "one edit, but a place word");
        assert!(is_relation("oposite", "opposite"));
    }

    #[test]
    fn relations_the_plain_reading_places_are_not() {
        for s in [
            "the corner opposite the south-west one",
            "the corner oposite the north-east one",
            "the middle of the wall facing the west wall",
            "between the two south corners",
            "the corner below the top left one",
            "whichever corner is farthest from the north-east corner",
            "the corner that shares the south wall with the south-east corner",
            "the corner that's neither on the west wall nor on the south wall",
        ] {
            assert_eq!(doubt(s), None, "{s}");
        }
    }

    #[test]
    fn places_said_outright_are_not() {
        for s in [
            "Agent, go to the north east corner",
            "go to the top right corner",
            "go to the right edge",
            "upper right corner please",
            "the far right side",
            "Agent, go to the bottom right",
            "the corner between the north wall and the west wall",
            "finish up in the lower left of the map, in the corner",
            "over on the right of the arena, at the middle of that edge",
            "right then, the top edge",
            "alright, the NE corner",
            "go right up to the north-west corner",
            "sooner rather than later, the NE corner",
            "the NE corner instead",
            "not the east corners, either of them, just the middle of the east edge",
            "cross over to the east wall",
            "make your way across to the centre of the right-hand wall",
            "the middle of the west wall, facing west",
            "the south-east corner, diagonally, I think",
            "uh, the north east corner, the far diagonal, go there",
            "Leave the centre heading to the lower right and stop at the corner.",
            "the north-west corner, across the whole arena",
        ] {
            assert_eq!(doubt(s), None, "{s}");
        }
    }
}
