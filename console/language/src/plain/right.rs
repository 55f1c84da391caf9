//! "right" that does not mean east: "exactly" before a place ("right in the middle of the
//! north wall", "park right in the corner") and a discourse word at the start ("right, bottom
//! middle", "right then, the NE corner"). The catalogue only ever uses "right" for east, so the
//! encoder reads both as east and the goal lands on the east side. Such a "right" is left out
//! before the sentence is read; "right" after a place word ("top right in the corner") is
//! kept.

use std::borrow::Cow;

use super::directions::axes;
use super::{bare, PREFIX};

/// After "right" and before the place part, a preposition makes it "exactly".
const AT: &[&str] = &["in", "at", "on", "into", "onto", "against", "where"];
/// Relations "right" makes exact ("right below the top left one", "right next to it").
const RELATIONS: &[&str] = &[
    "below",
    "above",
    "under",
    "beneath",
    "underneath",
    "beside",
    "next",
    "opposite",
    "across",
    "between",
];
/// A motion that may come between "right" and the preposition ("right down to the bottom").
const MOTIONS: &[&str] = &["up", "down", "over", "across", "back", "out", "along", "round"];
/// Optional between the preposition and the place part.
const ARTICLES: &[&str] = &["the", "a", "its"];
/// What "exactly" points at.
const PLACE_PARTS: &[&str] = &[
    "middle", "centre", "center", "midpoint", "corner", "wall", "edge", "side", "half", "end",
    "it", "there",
];
/// Words before "right" that make it a direction ("top right in the corner").
const DIRECTION_BEFORE: &[&str] =
    &["top", "bottom", "upper", "lower", "far", "north", "south", "the", "to", "and", "hand"];
/// Words after a leading "right" that make it a discourse word ("right then", "right so").
const DISCOURSE_AFTER: &[&str] = &["then", "so", "now", "ok", "okay"];
/// Words after "right" anywhere that make it "at once" ("the NE corner, right away").
const AT_ONCE: &[&str] = &["away", "now", "quick", "quickly"];

/// `sentence` without a "right" that means "exactly" or is a discourse word; unchanged (and
/// not copied) when it has none.
pub fn plain(sentence: &str) -> Cow<'_, str> {
    let tokens: Vec<&str> = sentence.split_whitespace().collect();
    let start = usize::from(tokens.first() == Some(&PREFIX));
    let drop: Vec<usize> = (start..tokens.len())
        .filter(|&i| bare(tokens[i]) == "right")
        .filter(|&i| discourse(&tokens, i, start) || exactly(&tokens, i))
        .collect();
    if drop.is_empty() {
        return Cow::Borrowed(sentence);
    }
    let kept: Vec<&str> =
        tokens.iter().enumerate().filter(|(i, _)| !drop.contains(i)).map(|(_, t)| *t).collect();
    Cow::Owned(kept.join(" "))
}

/// A leading "right," or "right then"; "right away" / "right now" anywhere; a question's
/// "right?" ("that's the one, right?", "is that right?").
fn discourse(tokens: &[&str], i: usize, start: usize) -> bool {
    let next = |list: &[&str]| tokens.get(i + 1).is_some_and(|t| list.contains(&bare(t).as_str()));
    let leading = i == start && (tokens[i].ends_with(',') || next(DISCOURSE_AFTER));
    let before = i.checked_sub(1).map(|b| bare(tokens[b])).unwrap_or_default();
    let asked = tokens[i].ends_with('?') && !DIRECTION_BEFORE.contains(&before.as_str())
        || matches!(before.as_str(), "that" | "that's" | "thats");
    leading || asked || !tokens[i].ends_with(',') && next(AT_ONCE)
}

/// "right" + (a [`MOTIONS`] word) + [`AT`] + (article) + a [`PLACE_PARTS`] or direction
/// word, not after a direction word.
fn exactly(tokens: &[&str], i: usize) -> bool {
    let before = i.checked_sub(1).map(|k| tokens[k]);
    let directional =
        before.is_some_and(|b| !b.ends_with(',') && DIRECTION_BEFORE.contains(&bare(b).as_str()));
    if directional || tokens[i].ends_with(',') {
        return false;
    }
    let is =
        |k: usize, list: &[&str]| tokens.get(k).is_some_and(|t| list.contains(&bare(t).as_str()));
    // "right across from the NE corner" is exact; "head right across the screen" is east.
    let from = tokens[i + 1..].iter().take(5).position(|t| bare(t) == "from").map(|p| i + 1 + p);
    let from_a_place =
        from.is_some_and(|f| tokens[f + 1..].iter().take(3).any(|t| axes(&bare(t)) > 0));
    let across_path = tokens.get(i + 1).is_some_and(|t| bare(t) == "across") && !from_a_place;
    if is(i + 1, RELATIONS) && !across_path {
        return true;
    }
    let mut k = i + 1;
    // "right to the edge" is the right edge; "right down to the edge" is "exactly".
    let moving = is(k, MOTIONS) && !tokens[k].ends_with(',');
    if moving {
        k += 1;
    }
    if !(is(k, AT) || moving && is(k, &["to"])) {
        return false;
    }
    k += 1;
    if is(k, ARTICLES) {
        k += 1;
    }
    is(k, PLACE_PARTS) || tokens.get(k).is_some_and(|t| axes(&bare(t)) > 0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn right_meaning_exactly_or_a_discourse_word_is_left_out() {
        for (s, want) in [
            ("north wall, right in the middle", "north wall, in the middle"),
            (
                "park right in the middle of the bottom edge",
                "park in the middle of the bottom edge",
            ),
            ("Agent, right, bottom middle", "Agent, bottom middle"),
            ("right then, the NE corner", "then, the NE corner"),
            (
                "I need you in the top left, right in the corner",
                "I need you in the top left, in the corner",
            ),
            (
                "roll up to the top left, like right into the corner",
                "roll up to the top left, like into the corner",
            ),
            ("go right down to the bottom left", "go down to the bottom left"),
            ("take it right up to the top edge", "take it up to the top edge"),
            ("the NW corner, right into it", "the NW corner, into it"),
            ("head right over to the west wall", "head over to the west wall"),
            ("the corner right below the top left one", "the corner below the top left one"),
            ("Agent, right away, the west edge please", "Agent, away, the west edge please"),
            ("the NE corner right now", "the NE corner now"),
            ("the far diagonal, right? go there", "the far diagonal, go there"),
            (
                "the corner where the walls meet, is that right? ok",
                "the corner where the walls meet, is that ok",
            ),
        ] {
            assert_eq!(plain(s), want, "{s}");
        }
    }

    #[test]
    fn right_as_east_stays() {
        for s in [
            "go to the top right corner",
            "top right in the corner",
            "Agent, go to the right edge",
            "the middle of the right wall",
            "go right",
            "right edge, middle",
            "head to the far right in the middle",
            "go right, up to the top",
            "turn right down the middle",
            "Agent, drive right to the edge",
            "is it the bottom right?",
            "head right across the screen from the centre until the wall",
            "the corner on the right?",
        ] {
            assert!(matches!(plain(s), Cow::Borrowed(_)), "{s}: {}", plain(s));
        }
    }
}
