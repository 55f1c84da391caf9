//! Places said by how they relate to another ("the corner opposite the north-east one", "the
//! wall facing the west wall", "between the two south corners") and "right" meaning "exactly"
//! ("right in the middle of the north wall"). The stage reads place words, not the relations
//! between them: it goes to the place named as the reference, and the place words agree with
//! it, so nothing else makes the console ask. A sentence with such a word is asked about.
//! Not doubted: "between" naming the walls a corner lies between ("the corner between the
//! north and west walls"), and "right" as a discourse word or "directly" ("right, the north
//! edge", "go right up to the NE corner"), which the stage reads well.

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
    "instead",
    "relative",
    "mirror",
    "above",
    "below",
    "beneath",
    "underneath",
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
];

/// "right" then one of these then (after an optional article) one of [`PLACE_PARTS`] is
/// "exactly at": "right in the middle", "right on the wall".
const AT: &[&str] = &["in", "at", "on", "by", "against"];
const PLACE_PARTS: &[&str] =
    &["middle", "centre", "center", "midpoint", "corner", "wall", "edge", "side", "half"];

/// Words that say what "between" lies between: corners (a relation) or walls (a corner).
const CORNERS: &[&str] = &["corner", "corners"];
const WALLS: &[&str] = &["wall", "walls", "side", "sides", "edge", "edges"];

/// Why `sentence` (what followed the address, or a catalogue-style sentence with its
/// prefix) is doubtful for a reader of place words; `None` when it holds no relation.
pub fn doubt(sentence: &str) -> Option<String> {
    let text = sentence.trim();
    let text = text.strip_prefix("Agent,").unwrap_or(text).trim_start();
    let ws = words(text);
    if let Some(w) = ws.iter().find(|w| RELATIONS.iter().any(|r| is_or_slip_of(w, r))) {
        return Some(relation(w));
    }
    if let Some((a, b)) =
        ws.windows(2).find_map(|p| RELATION_PAIRS.iter().find(|(a, b)| p[0] == *a && p[1] == *b))
    {
        return Some(relation(&format!("{a} {b}")));
    }
    if between_corners(&ws) {
        return Some(relation("between"));
    }
    exactly_at(&ws).map(|(at, part)| intensifier(&format!("right {at} the {part}")))
}

/// "between" whose first corner-or-wall word after it is a corner ("between the two south
/// corners"), not a wall ("the corner between the north and west walls").
fn between_corners(ws: &[String]) -> bool {
    ws.iter().enumerate().filter(|(_, w)| *w == "between").any(|(i, _)| {
        let next = ws[i + 1..]
            .iter()
            .find(|w| CORNERS.contains(&w.as_str()) || WALLS.contains(&w.as_str()));
        next.is_some_and(|w| CORNERS.contains(&w.as_str()))
    })
}

/// "right" + [`AT`] + (article) + a [`PLACE_PARTS`] word: the two words after "right".
fn exactly_at(ws: &[String]) -> Option<(&str, &str)> {
    ws.iter().enumerate().filter(|(_, w)| *w == "right").find_map(|(i, _)| {
        let at = ws.get(i + 1).filter(|w| AT.contains(&w.as_str()))?;
        let mut k = i + 2;
        if ws.get(k).is_some_and(|w| w == "the" || w == "a") {
            k += 1;
        }
        let part = ws.get(k).filter(|w| PLACE_PARTS.contains(&w.as_str()))?;
        Some((at.as_str(), part.as_str()))
    })
}

fn relation(word: &str) -> String {
    format!(
        "it says the place by how it relates to another (\"{word}\"), which this stage does not read: \
         name the place itself, e.g. \"the north east corner\""
    )
}

fn intensifier(words: &str) -> String {
    format!(
        "\"{words}\" may not mean east (\"right in the middle\" means exactly there): \
         name the place without it, or say \"east\""
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relations_and_intensifiers_are_doubted() {
        for s in [
            "the corner opposite the south-west one",
            "the corner oposite the north-east one",
            "the middle of the wall facing the west wall",
            "between the two south corners",
            "Agent, go next to the NE corner",
            "north wall, right in the middle",
            "between the two south corners, right on the wall",
            "the corner below the top left one",
            "the edge to the left of the east one",
        ] {
            assert!(doubt(s).is_some(), "{s}");
        }
        assert!(doubt("the corner opposite the south-west one").unwrap().contains("\"opposite\""));
        assert!(doubt("right in the middle of it").unwrap().contains("\"right in the middle\""));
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
            "right then, the top edge",
            "alright, the NE corner",
            "go right up to the north-west corner",
            "sooner rather than later, the NE corner",
        ] {
            assert_eq!(doubt(s), None, "{s}");
        }
    }
}
