//! A place said by the walls it is on and the places it is not. A corner: "the corner next to the NW
//! one along the north wall" (the north-east corner), "the far end of the north wall from the
//! NW corner", "the corner that shares the south wall with the SE one", "the corner on neither
//! the west nor the south wall", "the east wall's corner that isn't at the top", "any corner
//! except the top ones or the bottom right one". Each names no corner outright, and the stage
//! reads every place word it is given; the corners are counted instead: the one on every wall
//! said and on no wall or corner ruled out or referred to. Read only when exactly one corner
//! is left, the goal is a corner (a "corner" or "end" before the relation, no "middle" before
//! it), and a word relates it to the others; else the sentence is left to be asked about. A
//! wall's middle: "not a corner, not the north, south or east middles" is the west one.

use std::borrow::Cow;

use super::directions::{compass, compass_at, is_left_over, is_place_word, is_wall_noun, runs};
use super::{bare, ends_clause, PREFIX};

/// Words and phrases that relate the corner meant to other places.
const RELATING: &[&[&str]] = &[
    &["next", "to"],
    &["beside"],
    &["adjacent"],
    &["neighbouring"],
    &["neighboring"],
    &["along"],
    &["following"],
    &["follow"],
    &["other"],
    &["other", "corner"],
    &["other", "end"],
    &["other", "one"],
    &["far", "end"],
    &["opposite", "end"],
    &["shares"],
    &["share"],
    &["sharing"],
    &["same"],
];
/// Words after which the places said are ruled out, up to the next place not joined by a list
/// word.
const RULING_OUT: &[&str] = &[
    "neither",
    "nor",
    "no",
    "none",
    "not",
    "isn't",
    "isnt",
    "except",
    "excluding",
    "don't",
    "dont",
    "never",
    "without",
    "avoid",
    "skip",
    "forget",
    "rule",
    "ruled",
    "exclude",
];
/// Words that say the goal is what the ruling out leaves ("so the last corner", "the
/// remaining one", "what's left").
const COUNTING: &[&str] = &["last", "remaining", "leaves", "leftover", "only"];
/// Words between two runs of one place ("down at the bottom", "over on the right").
const WITHIN_PLACE: &[&str] = &["at", "the", "in", "on", "by"];
/// Words that carry a ruling out on to the next place ("the top ones or the bottom right one").
const LIST: &[&str] = &["or", "and", "nor"];
/// Words after which a corner is a reference, not the goal ("next to the NW one", "from the
/// NE corner", "shares the south wall with the SE one").
const REFERRING: &[&str] =
    &["to", "from", "with", "as", "than", "beside", "adjacent", "neighbouring", "neighboring"];
/// Words that make the goal a midpoint (before the relation), which this does not count.
const MIDPOINT: &[&str] = &["middle", "centre", "center", "midpoint", "mid", "halfway"];
/// Words that name the goal as a corner.
const CORNER: &[&str] = &["corner", "corners", "end", "ends"];

/// `sentence` as the one corner it leaves; unchanged (and not copied) when it does not say a
/// corner this way, or leaves more or fewer than one.
pub fn plain(sentence: &str) -> Cow<'_, str> {
    let tokens: Vec<&str> = sentence.split_whitespace().collect();
    let start = usize::from(tokens.first() == Some(&PREFIX));
    // "no bottom corner" rules out; "no," and "no wait" are a correction's markers.
    let word = |k: usize| if a_marker_no(&tokens, k) { ",".into() } else { bare(tokens[k]) };
    let mut words: Vec<String> = (start..tokens.len()).map(word).collect();
    rule_out_said_after(&tokens[start..], &mut words);
    let tail = tokens.last().map_or(String::new(), |t| super::punctuation(t));
    let prefix = if start == 1 { "Agent, " } else { "" };
    if let Some(side) = the_one_middle(&words).or_else(|| same_wall_middle(&words)) {
        return Cow::Owned(format!("{prefix}the middle of the {side} wall{tail}"));
    }
    let Some(relation) = relates_a_corner(&tokens[start..]).or_else(|| counts_corners(&words))
    else {
        return Cow::Borrowed(sentence);
    };
    let places = places(&words, relation);
    // "mid-wall", "midpoint", "midway" too: the goal is the middle of the one wall it is on.
    if words[..relation].iter().any(|w| MIDPOINT.contains(&w.as_str()) || w.starts_with("mid")) {
        return match the_one_wall(&places) {
            Some(side) => Cow::Owned(format!("{prefix}the middle of the {side} wall{tail}")),
            None => Cow::Borrowed(sentence),
        };
    }
    // A corner neither ruled out nor referred to is the goal said outright ("the top right
    // corner, along the east wall"; "not the NE corner, the bottom right").
    if places.iter().any(|p| p.points.len() == 2 && !p.out && !p.referred) {
        return Cow::Borrowed(sentence);
    }
    match the_one_corner(&places) {
        Some((ns, ew)) => Cow::Owned(format!("{prefix}the {ns} {ew} corner{tail}")),
        None => Cow::Borrowed(sentence),
    }
}

/// Words that rule out the places of their clause when said after a verb of being ("the NE,
/// NW and SW corners are off-limits", "we've visited the north, east and west middles").
const RULED_OUT_AFTER: &[&str] = &[
    "off-limits",
    "visited",
    "checked",
    "excluded",
    "occupied",
    "blocked",
    "closed",
    "taken",
    "done",
    "out",
];
const BEING: &[&str] = &["are", "is", "been", "were", "was", "we've", "i've", "have", "has"];

/// Each clause of `tokens` that rules its places out after naming them ([`RULED_OUT_AFTER`])
/// gets a "not" for its first word in `words`, so it is counted like "not the NE, NW or SW
/// corners".
fn rule_out_said_after(tokens: &[&str], words: &mut [String]) {
    // A list's commas do not end the clause ("the NE, NW and SW corners are off-limits;").
    let ends = |t: &str| t.ends_with(['.', ';', '!', '?', ':']);
    let mut from = 0;
    for k in 0..tokens.len() {
        if !ends(tokens[k]) && k + 1 < tokens.len() {
            continue;
        }
        let said_out = (from..=k).any(|i| {
            RULED_OUT_AFTER.contains(&words[i].as_str())
                && (i.saturating_sub(2)..i).any(|b| BEING.contains(&words[b].as_str()))
        });
        let places = (from..=k).any(|i| !compass(&words[i]).is_empty());
        if said_out && places && compass(&words[from]).is_empty() {
            words[from] = "not".into();
        }
        from = k + 1;
    }
}

/// "same wall as the SE corner but the middle, the east wall": the middle of the one wall
/// said, when the goal is no corner (its first noun is a wall or a middle).
fn same_wall_middle(words: &[String]) -> Option<&'static str> {
    let is_middle = |w: &str| MIDPOINT.contains(&w) || w.starts_with("midpoint");
    let first_noun =
        words.iter().find(|w| w.starts_with("corner") || is_wall_noun(w) || is_middle(w))?;
    if first_noun.starts_with("corner") || !words.iter().any(|w| w == "same") {
        return None;
    }
    if !words.iter().any(|w| is_middle(w)) {
        return None;
    }
    the_one_wall(&places(words, 0))
}

/// The one wall's middle left when every corner and three walls' middles are ruled out ("not
/// a corner, not the north, south or east middles"); `None` unless exactly one.
fn the_one_middle(words: &[String]) -> Option<&'static str> {
    let no_corner = (0..words.len()).any(|i| {
        matches!(words[i].as_str(), "not" | "no" | "none" | "isn't" | "never")
            && words[i + 1..].iter().take(3).any(|w| matches!(w.as_str(), "corner" | "corners"))
    });
    // Or no corner said at all: "the wall middle that's not the south one, not the east one
    // and not the west one".
    let no_corner = no_corner || !words.iter().any(|w| w.starts_with("corner"));
    let middle = words.iter().any(|w| MIDPOINT.iter().any(|m| w.starts_with(m)) && w != "mid");
    if !no_corner || !middle {
        return None;
    }
    // Every side said after the first ruling out is ruled out: one said as the goal leaves
    // none.
    let first = words.iter().position(|w| RULING_OUT.contains(&w.as_str()))?;
    let mut out: Vec<&str> = (first..words.len())
        .filter_map(|k| match compass_at(words, k).as_slice() {
            [p] => Some(*p),
            _ => None,
        })
        .collect();
    // "not either side wall", "neither side": the walls at the screen's sides.
    let sides = (first..words.len()).any(|k| {
        matches!(words[k].as_str(), "either" | "both" | "neither")
            && words.get(k + 1).is_some_and(|w| w.starts_with("side"))
    });
    if sides {
        out.extend(["east", "west"]);
    }
    out.sort_unstable();
    out.dedup();
    let left: Vec<&str> =
        ["north", "south", "east", "west"].into_iter().filter(|p| !out.contains(p)).collect();
    match left.as_slice() {
        [one] if out.len() >= 3 => Some(one),
        _ => None,
    }
}

/// Where the first relating word (or ruling out) that follows a corner word in its clause, or
/// itself names one ("the far end of ..."), is.
fn relates_a_corner(tokens: &[&str]) -> Option<usize> {
    let mut corner_in_clause = false;
    for i in 0..tokens.len() {
        let w = bare(tokens[i]);
        if let Some(n) = relating_at(tokens, i) {
            let names_one = tokens[i..i + n].iter().any(|t| CORNER.contains(&bare(t).as_str()));
            if corner_in_clause || names_one || rules_out_a_corner(tokens, i) {
                return Some(i);
            }
        }
        corner_in_clause |= CORNER.contains(&w.as_str());
        if ends_clause(tokens[i]) && !CORNER.contains(&w.as_str()) {
            corner_in_clause = false;
        }
    }
    None
}

/// Where the first ruling out is, when a [`COUNTING`] word (or "left" as what remains)
/// after it says the goal is the corner left and the sentence names corners ("not down at
/// the bottom, not the top-left, so the last corner").
fn counts_corners(words: &[String]) -> Option<usize> {
    let first = words.iter().position(|w| RULING_OUT.contains(&w.as_str()))?;
    let counts = (first + 1..words.len())
        .any(|k| COUNTING.contains(&words[k].as_str()) || is_left_over(words, k));
    let corners = words.iter().any(|w| matches!(w.as_str(), "corner" | "corners"));
    (counts && corners).then_some(first)
}

/// The one wall said as where the goal is (not ruled out; "go to the middle of" is no
/// reference); `None` unless exactly one.
fn the_one_wall(places: &[Place]) -> Option<&'static str> {
    let mut walls: Vec<&str> = places
        .iter()
        .filter(|p| !p.out)
        .filter_map(|p| match p.points.as_slice() {
            [one] => Some(*one),
            _ => None,
        })
        .collect();
    walls.dedup();
    match walls.as_slice() {
        [one] => Some(one),
        _ => None,
    }
}

/// Whether token `i` is a ruling out of a corner in its clause ("not the left corner at the
/// top, the other top one").
fn rules_out_a_corner(tokens: &[&str], i: usize) -> bool {
    // A goal said as a middle is not counted ("not the NW corner, the middle of the west
    // edge").
    let middle = tokens.iter().any(|t| {
        let w = bare(t);
        MIDPOINT.contains(&w.as_str()) || w.starts_with("mid")
    });
    if middle || !RULING_OUT.contains(&bare(tokens[i]).as_str()) {
        return false;
    }
    let end = (i..tokens.len()).find(|&k| ends_clause(tokens[k])).map_or(tokens.len(), |k| k + 1);
    tokens[i + 1..end].iter().any(|t| matches!(bare(t).as_str(), "corner" | "corners"))
}

/// How many tokens the [`RELATING`] phrase (or ruling-out word) at `i` spans.
fn relating_at(tokens: &[&str], i: usize) -> Option<usize> {
    let w = bare(tokens[i]);
    if RULING_OUT.contains(&w.as_str()) && !a_marker_no(tokens, i) {
        return Some(1);
    }
    super::phrase_at(tokens, i, RELATING)
}

/// Whether token `k` rules nothing out: a "no" that marks a correction ("no,", "no wait"; "no
/// bottom corner" does rule out), or a ruling out of a thing ("avoid it").
fn a_marker_no(tokens: &[&str], k: usize) -> bool {
    let next = tokens.get(k + 1).map(|t| bare(t)).unwrap_or_default();
    let w = bare(tokens[k]);
    // "avoid it": the thing said before, not a place.
    let of_a_thing = RULING_OUT.contains(&w.as_str())
        && matches!(next.as_str(), "it" | "them" | "that" | "this" | "those");
    of_a_thing || w == "no" && (ends_clause(tokens[k]) || !is_place_word(&next))
}

/// A place said: its compass points (one: a wall or side, two: a corner) and whether it is
/// ruled out or referred to rather than said as where the corner is.
struct Place {
    points: Vec<&'static str>,
    out: bool,
    /// Said after a word that refers to it ("next to", "from", "with"): a reference.
    referred: bool,
}

/// The places in `words`, in order: runs of direction words ("top left", "right-hand bottom")
/// are one place while they name distinct axes. After the relating word at `relation`, "up"
/// and "down" say a direction too ("follow the right wall up from its midpoint").
fn places(words: &[String], relation: usize) -> Vec<Place> {
    let points_of = |at: usize| match words[at].as_str() {
        "up" | "upwards" | "upward" if at > relation => vec!["north"],
        "down" | "downwards" | "downward" if at > relation => vec!["south"],
        _ => compass_at(words, at),
    };
    let mut found: Vec<Place> = Vec::new();
    let mut gap_from = 0;
    for run in runs(words, points_of) {
        let gap: Vec<&str> = words[gap_from..run.first].iter().map(String::as_str).collect();
        gap_from = run.last + 1;
        // "down at the bottom (left)": one place said again, or said more closely.
        let again = found.last_mut().filter(|p| {
            p.points.iter().all(|q| run.points.contains(q))
                && gap.iter().all(|g| WITHIN_PLACE.contains(g))
        });
        if let Some(place) = again {
            place.points = run.points;
            continue;
        }
        // Two rulings out undo each other ("don't go to any corner that isn't both top and
        // left").
        let ruled = gap.iter().filter(|g| RULING_OUT.contains(g)).count() % 2 == 1;
        // A list goes on after a comma too ("not the north, south or east middles").
        let listed = (gap.is_empty() || gap.iter().any(|g| LIST.contains(g)))
            && found.last().is_some_and(|p| p.out);
        let referred = gap.iter().any(|g| REFERRING.contains(g));
        found.push(Place { points: run.points, out: ruled || listed, referred });
    }
    found
}

/// The one corner on every wall said, on no wall ruled out, and none of the corners said
/// (those are references: "next to the NW one"); `None` unless exactly one.
fn the_one_corner(places: &[Place]) -> Option<(&'static str, &'static str)> {
    let corners = [("north", "east"), ("north", "west"), ("south", "east"), ("south", "west")];
    let mut left = corners.iter().copied().filter(|&(ns, ew)| {
        places.iter().all(|p| {
            let on = p.points.iter().all(|q| *q == ns || *q == ew);
            match (p.points.len(), p.out) {
                (1, false) => on,
                _ => !on,
            }
        })
    });
    let one = left.next()?;
    left.next().is_none().then_some(one)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_corner_left_is_read() {
        for (s, want) in [
            ("the corner next to the NW one along the north wall", "the north east corner"),
            (
                "Head for the far end of the north wall from the north-west corner.",
                "the north east corner.",
            ),
            ("the corner that shares the south wall with the SE corner", "the south west corner"),
            (
                "Go to the corner that's neither on the west wall nor on the south wall.",
                "the north east corner.",
            ),
            (
                "Go to the east wall, the corner end of it that isn't at the top.",
                "the south east corner.",
            ),
            (
                "Any corner except the top ones or the right-hand bottom one.",
                "the south west corner.",
            ),
            (
                "Agent, the corner you reach following the east wall down from the NE corner",
                "Agent, the south east corner",
            ),
            ("the other corner on the top edge, not the top left", "the north east corner"),
            (
                "take the corner you reach if you follow the right wall up from its midpoint",
                "the north east corner",
            ),
            (
                "the corner on the same wall as the middle of the west wall, but at the top end",
                "the north west corner",
            ),
        ] {
            assert_eq!(plain(s), want, "{s}");
        }
    }

    #[test]
    fn the_middle_left_is_read() {
        for (s, want) in [
            (
                "Not a corner, not the north, south or east middles, that leaves one.",
                "the middle of the west wall.",
            ),
            (
                "Not a corner, and it's not the north, south or west middle either.",
                "the middle of the east wall.",
            ),
            (
                "Not any corner, not the north, east or west middles, so you know which",
                "the middle of the south wall",
            ),
            (
                "The wall middle that's not the south one, not the east one and not the west one.",
                "the middle of the north wall.",
            ),
            (
                "Not the north or south wall middle, and not the west one either.",
                "the middle of the east wall.",
            ),
            (
                "We've visited the north, east and west wall middles; go to the only one not yet visited.",
                "the middle of the south wall.",
            ),
            (
                "Of the wall middles, skip north, south and east, and go to what's left.",
                "the middle of the west wall.",
            ),
            ("same wall as the SE corner but the middle, the east wall", "the middle of the east wall"),
            (
                "not the top wall and not either side wall, the middle of the one that's left",
                "the middle of the south wall",
            ),
        ] {
            assert_eq!(plain(s), want, "{s}");
        }
        assert!(matches!(plain("not a corner, not the north middle"), Cow::Borrowed(_)));
        let said = "not a corner, not the north, south or east middles, the west one";
        assert!(matches!(plain(said), Cow::Borrowed(_)), "{}", plain(said));
    }

    #[test]
    fn the_corner_counted_out_is_read() {
        for (s, want) in [
            (
                "None of the eastern corners, and not the top-left either, the last corner.",
                "the south west corner.",
            ),
            (
                "Rule out both east corners and the bottom-left one, and go to what's left.",
                "the north west corner.",
            ),
            (
                "It's none of the top corners and it isn't the bottom-left one, so, the remaining one.",
                "the south east corner.",
            ),
            (
                "It's not down at the bottom, and it's not the top-left, so the last corner.",
                "the north east corner.",
            ),
            ("don't go to any corner that isn't both top and left", "the north west corner"),
            (
                "The north-east, north-west and south-west corners are off-limits; go to the one left over.",
                "the south east corner.",
            ),
            ("not the left corner at the top, the other top one", "the north east corner"),
            (
                "no bottom corner, and not the upper left either, the remaining corner",
                "the north east corner",
            ),
        ] {
            assert_eq!(plain(s), want, "{s}");
        }
        // Two corners left, or no corner said: left to be asked about.
        for s in ["not the top-left, so the last corner", "not the NE corner, the last one left"] {
            assert!(matches!(plain(s), Cow::Borrowed(_)), "{s}: {}", plain(s));
        }
    }

    #[test]
    fn a_middle_by_its_wall_is_read() {
        let corrected =
            "go to the middle of the south wall, wait, no, the west end of the same wall";
        assert!(matches!(plain(corrected), Cow::Borrowed(_)), "{}", plain(corrected));
        for s in [
            "the middle of the wall next to the NW corner along the west wall",
            "Go to the mid-wall point that sits next to the north-west corner along the west wall",
        ] {
            assert_eq!(plain(s), "the middle of the west wall", "{s}");
        }
    }

    #[test]
    fn what_leaves_no_one_corner_stays() {
        for s in [
            "the corner next to the NE corner",
            "go to the north wall, next to the NE corner",
            "the middle of the wall next to the NE corner",
            "the north-east corner",
            "head along the north wall to the NE corner",
            "the south-west corner, not the north-west one",
            "the other corner",
            "the top right corner, along the east wall",
            "the NE corner, not the NW one",
            "don't go to the sw corner -- the center of the west edge instead",
            "go to the south wall middle, actually no make it the southeast corner",
            "not the north-west corner, come down from it to the middle of the west edge",
            "take it to the south-east corner... no wait, sorry, north-east, the top one",
            "to the north-west corner.. actually no, middle of the west wall",
            "go to north east corner, no wait just the middle of the east wall",
            "oil near the centre; avoid it and park at the corner where the south and east walls meet",
            "Not the top right corner and not the bottom left one; the bottom right.",
        ] {
            assert!(matches!(plain(s), Cow::Borrowed(_)), "{s}: {}", plain(s));
        }
    }
}
