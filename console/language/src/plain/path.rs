//! A path's start is not its goal: "cross over from the middle of the north wall to the middle
//! of the south wall" goes to the south wall, but the stage reads every place word it is given
//! and lands between the two. The start ("from X") is left out when a place follows it after
//! "to", or after the "and" of "start from X and ..."; an "it" the goal says through a relation
//! is the start ("... to the middle of the wall facing it"), put in its place first so the
//! relation reader can read it. "Away from", "across from" and the other relations that take
//! "from" are not starts; "the wall that runs from X to Y" is the wall between X and Y.

use std::borrow::Cow;

use super::directions::is_place_word;
use super::{bare, ends_clause, PREFIX};

/// Words before "from" that make it part of a relation, not a start.
const RELATION_BEFORE: &[&str] = &[
    "away",
    "far",
    "across",
    "opposite",
    "diagonal",
    "diagonally",
    "farthest",
    "furthest",
    "equidistant",
    "apart",
];
/// Motions before "from" that make it a relation ("the corner straight down from the NE
/// one") unless a "to" follows ("come down from it to the middle of the west edge").
const MOTION_BEFORE: &[&str] = &["down", "up", "along"];
/// Words before "from" that make "from X to Y" the extent of a wall ("the wall that runs
/// from the SE corner to the NE corner"): read as "between X and Y".
const EXTENT_BEFORE: &[&str] = &[
    "runs",
    "run",
    "running",
    "goes",
    "going",
    "stretches",
    "stretching",
    "extends",
    "extending",
    "spans",
    "spanning",
    "wall",
    "edge",
    "side",
    "line",
];
/// Words before "from" (or before the start itself) that make it a start with no "to" after
/// it ("start from the NE corner and come halfway down the east side").
const START: &[&str] = &["start", "starting", "begin", "beginning", "leave", "leaving"];
/// Words that end such a start.
const START_END: &[&str] = &["and", "then"];
/// Words that end a start and begin the goal.
const TO: &[&str] = &["to", "into", "towards", "toward", "till", "until"];

/// `sentence` without the start of the path it says; unchanged (and not copied) when it says
/// none.
pub fn plain(sentence: &str) -> Cow<'_, str> {
    let tokens: Vec<&str> = sentence.split_whitespace().collect();
    let start = usize::from(tokens.first() == Some(&PREFIX));
    let Some((from, to)) = path_start(&tokens, start) else { return Cow::Borrowed(sentence) };
    let extent =
        from.checked_sub(1).is_some_and(|b| EXTENT_BEFORE.contains(&bare(tokens[b]).as_str()));
    if extent && to > from {
        let mut put: Vec<&str> = tokens.clone();
        put[from] = "between";
        put[to] = "and";
        return Cow::Owned(put.join(" "));
    }
    if to < from {
        // "to the SE corner from the NW corner": the start ends its clause.
        let end =
            (from..tokens.len()).find(|&k| ends_clause(tokens[k])).map_or(tokens.len(), |k| k + 1);
        let kept: Vec<&str> = tokens[..from].iter().chain(&tokens[end..]).copied().collect();
        return Cow::Owned(kept.join(" "));
    }
    let place = tokens[from + 1..to].join(" ");
    let place = place.trim_end_matches(|c: char| !c.is_alphanumeric());
    // "from the NW corner, go to ...": the goal's clause starts after the start's.
    let goal = (from..to).find(|&k| ends_clause(tokens[k])).map_or(to, |k| k + 1);
    let kept: Vec<&str> = tokens[..from].iter().chain(&tokens[goal..]).copied().collect();
    Cow::Owned(super::put_it(&kept, &super::Said { place, wall: None, own: false }).join(" "))
}

/// The "from" that starts a path and the "to" that ends its start, when place words are on
/// both sides; a "to" before the "from" when the goal comes first ("to the SE corner from the
/// west wall").
fn path_start(tokens: &[&str], start: usize) -> Option<(usize, usize)> {
    let is_to = |k: &usize| TO.contains(&bare(tokens[*k]).as_str());
    let from = (start..tokens.len()).find(|&i| {
        let before = i.checked_sub(1).map(|b| bare(tokens[b])).unwrap_or_default();
        let to_follows = (i + 1..tokens.len()).any(|k| is_to(&k));
        bare(tokens[i]) == "from"
            && !RELATION_BEFORE.contains(&before.as_str())
            && (to_follows || !MOTION_BEFORE.contains(&before.as_str()))
    })?;
    let is_to = |k: &usize| TO.contains(&bare(tokens[*k]).as_str());
    let places = |ts: &[&str]| ts.iter().any(|t| is_place_word(&bare(t)));
    let end =
        (from..tokens.len()).find(|&k| ends_clause(tokens[k])).map_or(tokens.len(), |k| k + 1);
    if let Some(to) = (from + 1..tokens.len()).find(is_to) {
        return (places(&tokens[from + 1..to]) && places(&tokens[to..])).then_some((from, to));
    }
    if let Some(to) = (start..from).rev().find(is_to) {
        return (places(&tokens[from + 1..end]) && places(&tokens[to..from])).then_some((from, to));
    }
    // "start from X and come ...": the goal follows the start's end.
    let starts = from.checked_sub(1).is_some_and(|b| START.contains(&bare(tokens[b]).as_str()));
    let goal = (from + 1..tokens.len())
        .find(|&k| START_END.contains(&bare(tokens[k]).as_str()) || ends_clause(tokens[k - 1]))?;
    (starts && places(&tokens[from + 1..goal]) && places(&tokens[goal..])).then_some((from, goal))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_start_is_left_out() {
        for (s, want) in [
            (
                "cross straight over from the middle of the north wall to the middle of the wall facing it",
                "cross straight over to the middle of the wall facing the middle of the north wall",
            ),
            ("from the NW corner, go to the SE corner", "go to the SE corner"),
            ("Agent, drive from the west wall into the NE corner", "Agent, drive into the NE corner"),
            ("go to the SE corner from the west wall, please", "go to the SE corner please"),
            ("come down from the NW corner to the middle of the west edge", "come down to the middle of the west edge"),
            (
                "start from the north-east corner and come halfway down the east side, stop there",
                "start and come halfway down the east side, stop there",
            ),
            (
                "the wall that runs from the south-east corner to the north-east corner",
                "the wall that runs between the south-east corner and the north-east corner",
            ),
        ] {
            assert_eq!(plain(s), want, "{s}");
        }
    }

    #[test]
    fn no_path_stays() {
        for s in [
            "the corner diagonally across from the NE corner",
            "the corner farthest from the west wall, to the north",
            "go to the SE corner",
            "from here to the SE corner",
            "away from the north wall to the south wall",
        ] {
            assert!(matches!(plain(s), Cow::Borrowed(_)), "{s}: {}", plain(s));
        }
    }
}
