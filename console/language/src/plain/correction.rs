//! A sentence that corrects itself or names a place it does not mean: "the upper left -- no
//! wait, the upper right corner", "top right corner -- sorry, I mean top left", "not the top,
//! the bottom edge", "the north side, not the corner", "the west wall, hmm, the east wall".
//! The stage reads every place word it is given and lands between the two places; only the
//! place meant is kept. A correction starts a clause, after a marker ("sorry", "hang on", "I
//! mean") or, unmarked, by naming the opposite direction of a place said before it. Applied
//! only where place words are left on both sides, so "the NE corner, no rush" and "sorry to
//! bother you, the NE corner" stay as they are.

use std::borrow::Cow;

use super::directions::{axes, compass, is_place_word, is_wall_noun, opposite_point, same_axis};
use super::{bare, ends_clause, is_dash, PREFIX};

/// Words and phrases that start a correction at the start of a clause.
const MARKERS: &[&[&str]] = &[
    &["sorry"],
    &["actually"],
    &["oops"],
    &["whoops"],
    &["correction"],
    &["rather"],
    &["instead"],
    &["i", "mean"],
    &["i", "meant"],
    &["scratch", "that"],
    &["make", "that"],
    &["make", "it"],
    &["my", "bad"],
    &["my", "mistake"],
    &["or", "rather"],
    &["or", "no"],
    &["hang", "on"],
    &["hold", "on"],
    &["never", "mind"],
    &["nvm"],
    &["change", "your", "mind"],
    &["changed", "my", "mind"],
    &["change", "of", "mind"],
    &["wrong", "way"],
    &["wrong", "one"],
    &["other", "way"],
    &["change", "of", "plan"],
    &["change", "that"],
    &["on", "second", "thought"],
    &["on", "second", "thoughts"],
    &["second", "thought"],
    &["let", "me", "rephrase"],
];
/// Markers that are a correction only when a clause ends with them or another marker follows
/// ("no, the south wall", "no wait, ...", "er, ..."; not "no rush", "wait there").
const SHORT_MARKERS: &[&str] =
    &["no", "nope", "nah", "wait", "er", "erm", "uh", "um", "hmm", "ugh", "oh", "ah", "argh"];
/// Words that negate what follows up to the end of their clause.
const NEGATIONS: &[&str] = &["not", "don't", "dont", "never", "forget", "skip", "ignore"];
/// Pairs that do the same ("the bottom left rather than the west edge").
const NEGATION_PAIRS: &[(&str, &str)] =
    &[("rather", "than"), ("instead", "of"), ("neither", "of"), ("none", "of")];
/// Words that make a later clause a next step, not a correction ("the north wall, then ...").
const SEQUENCE: &[&str] = &["then", "after", "afterwards", "next", "and", "from"];

/// `sentence` with only the place it means; unchanged (and not copied) when it names one.
pub fn plain(sentence: &str) -> Cow<'_, str> {
    let tokens: Vec<&str> = sentence.split_whitespace().collect();
    let start = usize::from(tokens.first() == Some(&PREFIX));
    let from =
        last_correction(&tokens, start).or_else(|| last_reversal(&tokens, start)).unwrap_or(start);
    let (kept, dropped) = without_negations(&tokens[from..]);
    if from == start && dropped.is_empty() {
        return Cow::Borrowed(sentence);
    }
    let carried = carried_over(&tokens[start..from], &kept);
    let own = kept.iter().any(|t| names_where(&bare(t)));
    // "the SW corner, scratch that, the corner directly above it": "it" is the place before
    // (or the place ruled out: "not the north wall, the one opposite"; "its midpoint" the
    // wall before), see `put_it`.
    let before = if from > start { &tokens[start..from] } else { &dropped[..] };
    let kept: Vec<String> = match super::last_place(before) {
        Some(place) => {
            let wall = super::last_wall(before);
            super::put_it(&kept, &super::Said { place: &place, wall: wall.as_deref(), own })
        }
        None => kept.iter().map(|t| t.to_string()).collect(),
    };
    let said: Vec<&str> = tokens[..start]
        .iter()
        .copied()
        .chain(carried)
        .chain(kept.iter().map(String::as_str))
        .collect();
    Cow::Owned(said.join(" "))
}

/// The compass point a correction of one axis keeps from the corner it corrects: "bottom
/// right corner... left, left corner" means the bottom left corner, "the west wall middle,
/// make it the lower corner on that wall" the south-west one. Only for a corner: "the NE
/// corner, no, the west wall" and "the north wall, hmm, the east" keep no point.
fn carried_over(before: &[&str], kept: &[&str]) -> Option<&'static str> {
    let named =
        |ts: &[&str]| -> Vec<&'static str> { ts.iter().flat_map(|t| compass(&bare(t))).collect() };
    let said = named(before);
    let now = named(kept);
    let [first, rest @ ..] = now.as_slice() else { return None };
    if !rest.iter().all(|p| same_axis(first, p)) {
        return None;
    }
    let nouns: Vec<String> = kept.iter().map(|t| bare(t)).collect();
    let corner = nouns.iter().any(|w| w == "corner");
    let wall = nouns.iter().any(|w| is_wall_noun(w));
    let other = said.iter().copied().find(|p| !same_axis(first, p))?;
    let corner_before = said.iter().any(|p| same_axis(first, p));
    (corner || corner_before && !wall).then_some(other)
}

/// Where the place meant starts: after the last correction with place words before it and a
/// place named after it (a direction or a number: "the north-east, er, corner" is not one).
fn last_correction(tokens: &[&str], start: usize) -> Option<usize> {
    let starts = |&i: &usize| {
        clause_starts(tokens, i) || phrase_at(tokens, i).is_some() || no_then_direction(tokens, i)
    };
    (start + 1..tokens.len()).rev().filter(starts).find_map(|i| {
        let after = after_markers(tokens, i)?;
        let named = tokens[after..].iter().any(|t| names_where(&bare(t)))
            || super::says_it(&tokens[after..]);
        (has_place(&tokens[start..i]) && named).then_some(after)
    })
}

/// Where an unmarked correction starts: the last clause that names the opposite of a
/// direction said before it ("the west wall, the east wall"; "top left... bottom left"),
/// with no negation on either side (those are [`without_negations`]'s) and no word making it
/// a next step.
fn last_reversal(tokens: &[&str], start: usize) -> Option<usize> {
    if (start..tokens.len()).any(|k| negation_at(tokens, k)) {
        return None;
    }
    (start + 1..tokens.len()).rev().filter(|&i| clause_starts(tokens, i)).find(|&i| {
        let first = tokens[i..].iter().find(|t| !is_dash(t)).map(|t| bare(t));
        let next_step = first.is_some_and(|w| SEQUENCE.contains(&w.as_str()));
        !next_step
            && (reverses(&tokens[start..i], &tokens[i..])
                || names_another_wall(&tokens[start..i], &tokens[i..]))
    })
}

/// Whether `after` starts by naming a wall other than the one `before` names ("the middle of
/// the east wall, north wall, ..."): two walls are not one place. Not when `after` points
/// back ("the north wall, east side of it") or says where on it ("north wall, east end").
fn names_another_wall(before: &[&str], after: &[&str]) -> bool {
    let words: Vec<String> = after.iter().map(|t| bare(t)).collect();
    let first = words.iter().find(|w| !matches!(w.as_str(), "the" | "" | "to" | "at"));
    let leads = first.is_some_and(|w| axes(w) == 1);
    let wall = |ws: &[&str]| {
        let mut points: Vec<&str> = ws.iter().flat_map(|t| compass(&bare(t))).collect();
        points.dedup();
        let noun = ws.iter().any(|t| is_wall_noun(&bare(t)));
        match points.as_slice() {
            [p] if noun => Some(*p),
            _ => None,
        }
    };
    let (Some(a), Some(b)) = (wall(before), wall(after)) else { return false };
    let points_back = words.iter().any(|w| matches!(w.as_str(), "it" | "its" | "that" | "there"));
    leads && !points_back && a != b
}

/// Whether `after` names a compass point whose opposite `before` names.
fn reverses(before: &[&str], after: &[&str]) -> bool {
    let points =
        |ts: &[&str]| -> Vec<&'static str> { ts.iter().flat_map(|t| compass(&bare(t))).collect() };
    let said = points(before);
    points(after).iter().any(|p| said.contains(&opposite_point(p)))
}

/// Whether token `k` negates what follows: a [`NEGATIONS`] word (but not the "never" of
/// "never mind", a correction marker) or the first of a [`NEGATION_PAIRS`] pair.
fn negation_at(tokens: &[&str], k: usize) -> bool {
    let w = bare(tokens[k]);
    let next = tokens.get(k + 1).map(|t| bare(t)).unwrap_or_default();
    let pair = NEGATION_PAIRS.iter().any(|(a, b)| w == *a && next == *b);
    // "no corner" (not "no, the south edge" or "bottom right no top right", corrections, nor
    // "no rush").
    let no_place = w == "no" && !ends_clause(tokens[k]) && is_place_word(&next) && axes(&next) == 0;
    // "never mind, the south wall" marks a correction; "never mind the top, ..." negates.
    let after = tokens.get(k + 2).map(|t| bare(t)).unwrap_or_default();
    let dismissed = next == "mind"
        && !tokens.get(k + 1).is_some_and(|t| ends_clause(t))
        && (after == "the" || is_place_word(&after));
    pair || no_place
        || NEGATIONS.contains(&w.as_str()) && (w != "never" || next != "mind" || dismissed)
}

/// The tokens without each negated clause ("not the corner") whose place words are not the
/// only ones, a "but" after it too; and the tokens dropped.
fn without_negations<'a>(tokens: &[&'a str]) -> (Vec<&'a str>, Vec<&'a str>) {
    let mut drop = vec![false; tokens.len()];
    for i in (0..tokens.len()).filter(|&i| negation_at(tokens, i)) {
        let end = (i..tokens.len())
            .find(|&k| {
                k > i && (bare(tokens[k]) == "but" || is_dash(tokens[k])) || ends_clause(tokens[k])
            })
            .map_or(tokens.len(), |k| if bare(tokens[k]) == "but" { k } else { k + 1 });
        let rest: Vec<&str> = tokens
            .iter()
            .enumerate()
            .filter(|&(k, _)| !drop[k] && !(i..end).contains(&k))
            .map(|(_, t)| *t)
            .collect();
        // What is left says a place, or refers back to the one ruled out ("the one opposite").
        if has_place(&tokens[i + 1..end]) && (has_place(&rest) || super::says_it(&rest)) {
            let but = tokens.get(end).is_some_and(|t| bare(t) == "but");
            drop[i..end + usize::from(but)].iter_mut().for_each(|d| *d = true);
        }
    }
    let (kept, dropped): (Vec<_>, Vec<_>) = tokens.iter().zip(drop).partition(|(_, d)| !d);
    (kept.into_iter().map(|(t, _)| *t).collect(), dropped.into_iter().map(|(t, _)| *t).collect())
}

/// The first token after the correction markers (and dashes) that start at `i`; `None` when
/// none do.
fn after_markers(tokens: &[&str], i: usize) -> Option<usize> {
    let mut k = i;
    let mut any = false;
    while k < tokens.len() {
        if is_dash(tokens[k]) {
            k += 1;
        } else if let Some(n) = marker_at(tokens, k) {
            k += n;
            any = true;
        } else {
            break;
        }
    }
    any.then_some(k)
}

/// Whether token `k` is a "no" before a direction, unpunctuated ("go bottom right no top
/// right corner"): a correction even mid-clause.
fn no_then_direction(tokens: &[&str], k: usize) -> bool {
    let next = tokens.get(k + 1).map(|t| bare(t)).unwrap_or_default();
    bare(tokens[k]) == "no" && !ends_clause(tokens[k]) && axes(&next) > 0
}

/// How many tokens the marker at `k` spans.
fn marker_at(tokens: &[&str], k: usize) -> Option<usize> {
    if negation_at(tokens, k) {
        return None;
    }
    if let Some(n) = phrase_at(tokens, k) {
        return Some(n);
    }
    if no_then_direction(tokens, k) {
        return Some(1);
    }
    let word = bare(tokens[k]);
    let closes = ends_clause(tokens[k]) || marker_after(tokens, k);
    (SHORT_MARKERS.contains(&word.as_str()) && closes).then_some(1)
}

/// How many tokens the [`MARKERS`] phrase at `k` spans (the longest that matches).
fn phrase_at(tokens: &[&str], k: usize) -> Option<usize> {
    super::phrase_at(tokens, k, MARKERS)
}

/// Whether another marker follows the one at `k` ("no wait").
fn marker_after(tokens: &[&str], k: usize) -> bool {
    let next = k + 1;
    next < tokens.len()
        && (phrase_at(tokens, next).is_some()
            || SHORT_MARKERS.contains(&bare(tokens[next]).as_str()))
}

/// Whether a clause starts at token `i`: after a clause's end or a dash.
fn clause_starts(tokens: &[&str], i: usize) -> bool {
    ends_clause(tokens[i - 1]) || is_dash(tokens[i - 1]) || is_dash(tokens[i])
}

fn has_place(tokens: &[&str]) -> bool {
    tokens.iter().any(|t| is_place_word(&bare(t)))
}

/// A direction or a number.
fn names_where(word: &str) -> bool {
    axes(word) > 0 || word.chars().any(|c| c.is_ascii_digit())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_place_meant_is_kept() {
        for (s, want) in [
            ("go to the upper left -- no wait, the upper right corner", "the upper right corner"),
            ("top right corner -- sorry, I mean top left", "top left"),
            ("the NW corner... no, NE. north-east corner", "NE. north-east corner"),
            ("Agent, the south edge, actually the north edge", "Agent, the north edge"),
            ("west wall -- scratch that, east wall, the middle", "east wall, the middle"),
            ("the left side - no, sorry, the right side", "the right side"),
            ("not the top, the bottom edge, in the middle", "the bottom edge, in the middle"),
            ("the north side, in the middle, not the corner", "the north side, in the middle,"),
            ("not the north-east but the north-west corner", "the north-west corner"),
            ("don't go to the corner, go to the east wall", "go to the east wall"),
            ("the south-west... er, south-east corner", "south-east corner"),
            ("the NW corner - my mistake, the SW corner", "the SW corner"),
            ("don't go to the NE corner -- the east edge instead", "the east edge instead"),
            ("the NE corner, hang on, the north wall", "the north wall"),
            ("go bottom right no top right corner", "top right corner"),
            ("go SE corner. nvm, middle of the south wall instead", "middle of the south wall instead"),
            (
                "never mind the top, and not the left, the lower right corner it is",
                "and the lower right corner it is",
            ),
            ("top left, ugh, wrong way, top right", "top right"),
            ("the north wall, never mind, the south wall", "the south wall"),
            ("go to the NE corner sorry the NW corner", "the NW corner"),
            ("the west edge, on second thought the bottom left", "the bottom left"),
            ("the bottom left rather than the west edge", "the bottom left"),
            ("the west edge, rather, the bottom left", "the bottom left"),
            ("go to the bottom left instead of the west edge", "go to the bottom left"),
            ("from the west wall, over to the NE corner", "over to the NE corner"),
            ("the west wall, the east wall", "the east wall"),
            ("Agent, the top left... bottom left corner", "Agent, bottom left corner"),
            ("the south edge, not the north edge", "the south edge,"),
            ("bottom, right corner... left, left corner, sorry", "south left corner, sorry"),
            ("the NE corner, no, the west wall", "the west wall"),
            (
                "the top corner, no, forget the corner, centre of the right wall",
                "centre of the right wall",
            ),
            (
                "west wall middle, eh, make it the lower corner on that wall",
                "west the lower corner on the west wall",
            ),
            ("the NE corner, no, west", "north west"),
            ("the left side -- no, the right side, middle of it", "the right side, middle of it"),
            (
                "Go to the south-west corner, actually no, scratch that, the corner directly above it.",
                "the corner directly above the south-west corner.",
            ),
            (
                "the middle of the east wall, north wall, the middle of the north wall",
                "north wall, the middle of the north wall",
            ),
            (
                "I don't mean the middle of the north wall, I mean the middle of the one opposite.",
                "the middle of the one opposite the north wall.",
            ),
            ("not the west wall, the one opposite", "the one opposite the west wall"),
            (
                "West wall, the north end... er, never mind the end, its midpoint.",
                "never mind the end, the west wall's midpoint.",
            ),
            (
                "not the middle of the bottom edge, the opposite one, the top",
                "the opposite the bottom edge, the top",
            ),
            (
                "don't go to the top middle, I want the middle of the opposite wall, the bottom",
                "I want the middle of the opposite the top wall, the bottom",
            ),
            (
                "the middle of the north wall, or no, go on to its west end, the corner",
                "north go on to the north wall's west end, the corner",
            ),
            ("the north wall, no, the east wall, its midpoint", "the east wall, the east wall's midpoint"),
            ("the south-west corner, no, go up that wall to its middle", "go up the west wall to the west wall's middle"),
            (
                "go to the middle of the south wall, wait, no, the west end of the same wall, the corner",
                "south the west end of the south wall, the corner",
            ),
            (
                "over on the left of the map, uh, at the middle of that edge",
                "at the middle of the west wall",
            ),
            ("the right-hand edge, halfway along, no corner", "the right-hand edge, halfway along,"),
            (
                "neither of the bottom corners, just the centre of the bottom edge",
                "just the centre of the bottom edge",
            ),
        ] {
            assert_eq!(plain(s), want, "{s}");
        }
    }

    #[test]
    fn one_place_stays_as_it_is() {
        for s in [
            "go to the NE corner, no rush",
            "sorry to bother you, the NE corner",
            "no, the south edge",
            "the north wall, wait there",
            "the NE corner, actually hurry",
            "do not stop before the north wall",
            "Agent, go to the top right corner",
            "east wall, middle",
            "head to the south-west corner",
            "the north-east, er, corner",
            "go to the, um, north wall",
            "the north wall, then the south wall",
            "the north-east corner, near the east wall",
            "top left, the corner",
            "the north wall, east side of it",
            "the north wall, east end",
            "no corner",
            "the NE corner, no rush",
        ] {
            assert!(matches!(plain(s), Cow::Borrowed(_)), "{s}: {}", plain(s));
        }
    }
}
