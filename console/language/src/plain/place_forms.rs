//! Direction words in forms the catalogue never uses: superlatives ("the northernmost and
//! westernmost corner", "the rightmost wall") and "up" / "down" said as a place, not a motion
//! ("the middle of the wall which is down", "the corner of up side and right side"). The
//! stage reads "north and west" and "the bottom wall" well and these forms poorly, so each
//! becomes the plain word: "northern", "right", "top", "bottom"; "up top" is "top", "up
//! right" "top right". So do corner initials ("TR corner"), slips in short direction words
//! next to a place word ("eats wall", "top rite corner", "BL crnr"), and rarer words for the
//! directions and the places ("austral", "westerly", "the rim", "the vertex").

use std::borrow::Cow;

use super::directions::{is_place_word_as_spelled, is_wall_noun};
use super::{bare, ends_clause, punctuation};

/// Superlatives and the word the catalogue would say.
const SUPERLATIVES: &[(&str, &str)] = &[
    ("northernmost", "northern"),
    ("southernmost", "southern"),
    ("easternmost", "eastern"),
    ("westernmost", "western"),
    ("topmost", "top"),
    ("uppermost", "upper"),
    ("bottommost", "bottom"),
    ("lowermost", "lower"),
    ("leftmost", "left"),
    ("rightmost", "right"),
];
/// Slips in short direction words the one-slip rule does not forgive (it forgives words of
/// five letters or more): swapped letters and sound-alikes. Read only next to a place word
/// ("eats wall", "top rite corner").
const SLIPS: &[(&str, &str)] = &[
    ("eats", "east"),
    ("esat", "east"),
    ("aest", "east"),
    ("wset", "west"),
    ("ewst", "west"),
    ("wets", "west"),
    ("rite", "right"),
    ("write", "right"),
    ("rigt", "right"),
    ("lfet", "left"),
    ("letf", "left"),
    ("tpo", "top"),
    ("est", "east"),
    ("easy", "east"),
    ("crnr", "corner"),
    ("cnr", "corner"),
];
/// Words after "up" / "down" that make it a motion.
const MOTION_AFTER: &[&str] = &["to", "and", "the", "along", "towards", "toward", "into", "onto"];
/// Corners by their initials on the screen's axes ("TR corner", "BL crnr").
const INITIALS: &[(&str, &str)] =
    &[("tr", "top right"), ("tl", "top left"), ("br", "bottom right"), ("bl", "bottom left")];
/// Other words for the directions and the places' nouns, and the catalogue's words.
const SYNONYMS: &[(&str, &str)] = &[
    ("boreal", "northern"),
    ("septentrional", "northern"),
    ("austral", "southern"),
    ("meridional", "southern"),
    ("oriental", "eastern"),
    ("occidental", "western"),
    ("hesperian", "western"),
    ("northerly", "northern"),
    ("southerly", "southern"),
    ("easterly", "eastern"),
    ("westerly", "western"),
    ("rim", "wall"),
    ("flank", "wall"),
    ("boundary", "wall"),
    ("perimeter", "wall"),
    ("fence", "wall"),
    ("vertex", "corner"),
    ("nook", "corner"),
    ("extremity", "corner"),
];
/// "up" / "down" as a place, and the catalogue's word for it.
const UP_DOWN: &[(&str, &str)] = &[("up", "top"), ("down", "bottom")];
/// Words before "up" / "down" that make it a place after a wall or corner ("the wall which
/// is down", "the side that's up").
const IS: &[&str] = &["is", "that's", "thats", "which's", "it's"];

/// `sentence` with its direction words in the catalogue's forms; unchanged (and not copied)
/// when it has none of these.
pub fn plain(sentence: &str) -> Cow<'_, str> {
    let tokens: Vec<&str> = sentence.split_whitespace().collect();
    let mut changed = false;
    let out: Vec<String> = (0..tokens.len())
        .filter_map(|k| {
            if up_top(&tokens, k) {
                changed = true;
                return None;
            }
            Some(match plain_word(&tokens, k) {
                Some(word) => {
                    changed = true;
                    format!("{word}{}", punctuation(tokens[k]))
                }
                None => tokens[k].to_string(),
            })
        })
        .collect();
    if changed {
        Cow::Owned(out.join(" "))
    } else {
        Cow::Borrowed(sentence)
    }
}

/// Whether token `k` is the "up" of "up top" ("I want it up top"), which says no more than
/// "top".
fn up_top(tokens: &[&str], k: usize) -> bool {
    bare(tokens[k]) == "up"
        && !tokens[k].ends_with(',')
        && tokens.get(k + 1).is_some_and(|t| bare(t) == "top")
}

/// The plain word for token `k`, when it is one of these forms.
fn plain_word(tokens: &[&str], k: usize) -> Option<&'static str> {
    let word = bare(tokens[k]);
    if let Some((_, plain)) = SUPERLATIVES.iter().chain(SYNONYMS).find(|(w, _)| *w == word) {
        return Some(plain);
    }
    let near_place =
        [k.checked_sub(1), Some(k + 1)].into_iter().flatten().filter_map(|i| tokens.get(i)).any(
            |t| {
                let w = bare(t);
                is_place_word_as_spelled(&w)
                    || SLIPS.iter().chain(INITIALS).any(|(short, _)| *short == w)
            },
        );
    if let Some((_, plain)) = SLIPS.iter().find(|(w, _)| *w == word).filter(|_| near_place) {
        return Some(plain);
    }
    if let Some((_, corner)) = INITIALS.iter().find(|(w, _)| *w == word).filter(|_| near_place) {
        return Some(corner);
    }
    let (_, place) = UP_DOWN.iter().find(|(w, _)| *w == word)?;
    // "the corner up right", "down left": a side beside it makes it a place.
    let side = |i: Option<usize>| {
        i.and_then(|i| tokens.get(i)).is_some_and(|t| matches!(bare(t).as_str(), "left" | "right"))
    };
    let after_side = k.checked_sub(1).filter(|&b| !ends_clause(tokens[b]));
    // "right up to the north wall" is a motion.
    let motion = tokens.get(k + 1).is_some_and(|t| MOTION_AFTER.contains(&bare(t).as_str()));
    if !tokens[k].ends_with(',') && !motion && (side(Some(k + 1)) || side(after_side)) {
        return Some(place);
    }
    let before = |n: usize| k.checked_sub(n).map(|i| bare(tokens[i]));
    // "up side", "down wall" (not "up, side ..."): the word names the wall.
    let names_wall = !tokens[k].ends_with(',')
        && tokens.get(k + 1).is_some_and(|t| is_wall_noun(&bare(t)) || bare(t) == "corner");
    // "the wall which is down": a wall or corner said just before.
    let said_of_wall = before(1).is_some_and(|w| IS.contains(&w.as_str()))
        && (2..=4).filter_map(before).any(|w| is_wall_noun(&w) || w == "corner");
    (names_wall || said_of_wall).then_some(*place)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forms_become_the_plain_words() {
        for (s, want) in [
            (
                "whichever corner is both northernmost and westernmost, go",
                "whichever corner is both northern and western, go",
            ),
            ("the middle of the rightmost wall", "the middle of the right wall"),
            (
                "to the middle of the wall which is down, you go",
                "to the middle of the wall which is bottom, you go",
            ),
            ("the corner of up side and right side", "the corner of top side and right side"),
            ("the down-side wall? no: the down wall.", "the down-side wall? no: the bottom wall."),
            ("I want it up top, and to the right", "I want it top, and to the right"),
            ("eats wall centre, thanks", "east wall centre, thanks"),
            ("top rite corner thx", "top right corner thx"),
            ("the corner up right, go there", "the corner top right, go there"),
            ("corner down left please go", "corner bottom left please go"),
            ("TR corner quick", "top right corner quick"),
            ("BL crnr", "bottom left corner"),
            ("mddle of easy wall", "mddle of east wall"),
            (
                "the junction of the oriental flank and the northern flank",
                "the junction of the eastern wall and the northern wall",
            ),
        ] {
            assert_eq!(plain(s), want, "{s}");
        }
    }

    #[test]
    fn motions_stay() {
        for s in [
            "go up to the north edge",
            "head down the east wall",
            "drive up and to the left",
            "go down, side by side",
            "the north wall, then come back down",
            "up the side of the arena",
            "write it down, then go",
            "turn left, up the wall",
            "go right up to the north wall",
            "the robot eats power",
        ] {
            assert!(matches!(plain(s), Cow::Borrowed(_)), "{s}: {}", plain(s));
        }
    }
}
