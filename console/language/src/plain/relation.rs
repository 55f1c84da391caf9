//! A place said through another one: "the corner opposite the south-west one" is the
//! north-east corner, "the wall facing the west wall" the east wall, "the corner diagonal
//! from the bottom right" the top left one, "the corner farthest from the NE corner" the
//! south-west one, "the corner below the top right one" the bottom right one, and "between
//! the NE and NW corners" the north edge. The stage reads place words, not the relations
//! between them, so the relation is put as the place it names. A relation whose reference has
//! no direction word ("next to the door", "across the pen"), or that lands on no corner
//! ("above the NE corner"), is left as it is, and asked about ([`crate::relations`]).

use std::borrow::Cow;

use super::directions::{
    axes, compass, corner_before_wall, is_wall_noun, opposite, opposite_point, same_axis, NOUNS,
};
use super::{bare, ends_clause, punctuation};
use crate::spelling::is_or_slip_of;

/// Relations that name the place across the arena from their reference ("across" only as
/// "across (the arena) from": "make your way across to the east wall" is a path).
const OPPOSED: &[&str] = &[
    "opposite",
    "facing",
    "faces",
    "diagonal",
    "diagonally",
    "farthest",
    "furthest",
    "away",
    "kitty-corner",
    "catty-corner",
    "cater-corner",
    "catercorner",
    "kitty",
    "catty",
];
/// Relations that name the corner one step along an axis from a corner ("the corner above
/// the south-east one" is the north-east corner), with that step's compass point.
const SHIFTS: &[(&str, &str)] = &[
    ("above", "north"),
    ("below", "south"),
    ("under", "south"),
    ("beneath", "south"),
    ("underneath", "south"),
];
/// Two-word shifts ("left of", "north of"); "to the" before them is part of the relation.
const SHIFT_PAIRS: &[(&str, &str)] = &[
    ("left", "west"),
    ("right", "east"),
    ("north", "north"),
    ("south", "south"),
    ("east", "east"),
    ("west", "west"),
];
/// Words between such a relation and its reference besides [`OPPOSED`] ("diagonally
/// opposite to the ...", "diagonally across from the ...").
const LINKS: &[&str] = &["to", "from", "of", "the"];
/// Words the relation may follow as the place it describes ("the corner opposite ...").
const HEADS: &[&str] = &["corner", "wall", "edge", "side", "one", "spot", "place", "point"];
/// Words that name a wall by the corners at its ends, as "between" does ("the wall that joins
/// the NE corner to the SE corner").
const JOINS: &[&str] =
    &["joins", "joining", "connects", "connecting", "links", "linking", "join", "connect"];
/// Words before "between" that belong to it ("halfway between ...").
const BETWEEN_BEFORE: &[&str] = &["halfway", "half-way", "midway", "mid-way"];
/// Words that end a reference besides the end of its clause.
const STOPS: &[&str] = &["and", "then", "but", "across", "go", "please", "pls", "along"];

fn is_opposed(word: &str) -> bool {
    OPPOSED.iter().any(|o| is_or_slip_of(word, o))
}

/// [`is_opposed`] at token `r`, where "away" counts only as "away from"; and "far" of "the
/// far end / side from ...".
fn opposed_word_at(tokens: &[String], r: usize) -> bool {
    let word = bare(&tokens[r]);
    let next = |k: usize| tokens.get(r + k).map(|t| bare(t)).unwrap_or_default();
    let far_from = word == "far" && matches!(next(1).as_str(), "end" | "side") && next(2) == "from";
    far_from || is_opposed(&word) && (word != "away" || next(1) == "from") && !heading(tokens, r)
}

/// Whether the "facing" at `r` says which way the robot faces ("stop there, facing west"):
/// a bare direction after it, no place noun.
pub(crate) fn heading(tokens: &[String], r: usize) -> bool {
    let word = |k: usize| tokens.get(k).map(|t| bare(t)).unwrap_or_default();
    matches!(word(r).as_str(), "facing" | "faces" | "face")
        && !ends_clause(&tokens[r])
        && axes(&word(r + 1)) > 0
        && !NOUNS.contains(&word(r + 2).as_str())
}

/// The "from" of "across from" or "across the <room> from" after token `r`.
fn across_from(tokens: &[String], r: usize) -> Option<usize> {
    if bare(&tokens[r]) != "across" || ends_clause(&tokens[r]) {
        return None;
    }
    (r + 1..tokens.len().min(r + 4)).find(|&k| bare(&tokens[k]) == "from")
}

/// Words that say a corner shares a wall, and what makes it share none.
const SHARE: &[&str] = &["share", "shares", "sharing"];
const NO_SHARE: &[&str] = &["no", "neither", "none"];
const NOT_BEFORE_SHARE: &[&str] = &["doesn't", "doesnt", "don't", "dont", "not", "never"];

/// "shares no wall with" / "doesn't share a wall with" at token `r`: the corner across the
/// arena, as "opposite" says. The token the relation starts at and the "with".
fn no_shared_wall(tokens: &[String], r: usize) -> Option<(usize, usize)> {
    if !SHARE.contains(&bare(&tokens[r]).as_str()) {
        return None;
    }
    let with = (r + 1..tokens.len().min(r + 5)).find(|&k| bare(&tokens[k]) == "with")?;
    let negated_before =
        r.checked_sub(1).filter(|&b| NOT_BEFORE_SHARE.contains(&bare(&tokens[b]).as_str()));
    let none = tokens[r + 1..with].iter().any(|t| NO_SHARE.contains(&bare(t).as_str()));
    let first = negated_before.or(none.then_some(r))?;
    Some((first, with))
}

/// `sentence` with each relation to a place put as the place; unchanged (and not copied) when
/// it has none this reads.
pub fn plain(sentence: &str) -> Cow<'_, str> {
    let mut tokens: Vec<String> = sentence.split_whitespace().map(str::to_string).collect();
    let mut changed = false;
    // Left to right, on past each rewrite: a place put is never read as a reference again.
    let mut i = 0;
    while i < tokens.len() {
        let rewrite = opposed_at(&tokens, i)
            .or_else(|| between_at(&tokens, i))
            .or_else(|| shifted_at(&tokens, i))
            .or_else(|| meeting_at(&tokens, i))
            .or_else(|| shared_by_at(&tokens, i))
            .or_else(|| its_at(&tokens, i))
            .or_else(|| end_of_a_wall_at(&tokens, i))
            .or_else(|| turned_at(&tokens, i));
        match rewrite {
            Some((from, to, text)) => {
                let put: Vec<String> = text.split(' ').map(str::to_string).collect();
                i = from + put.len();
                tokens.splice(from..to, put);
                changed = true;
            }
            None => i += 1,
        }
    }
    if changed {
        Cow::Owned(tokens.join(" "))
    } else {
        Cow::Borrowed(sentence)
    }
}

/// A rewrite: tokens `from..to` become the text.
type Rewrite = (usize, usize, String);

/// "(head) opposite/facing/diagonal from (the) <reference>" at token `r`: the place across
/// the arena from the reference, named with the head's noun (else the reference's, else a
/// corner for two axes and an edge for one).
fn opposed_at(tokens: &[String], r: usize) -> Option<Rewrite> {
    let shared = no_shared_wall(tokens, r);
    let mut start = match across_from(tokens, r).or(shared.map(|(_, with)| with)) {
        Some(from) => from + 1,
        None if opposed_word_at(tokens, r) && !ends_clause(&tokens[r]) => r + 1,
        None => return None,
    };
    while tokens.get(start).is_some_and(|t| {
        let w = bare(t);
        let far_side = bare(&tokens[r]) == "far" && matches!(w.as_str(), "end" | "side");
        LINKS.contains(&w.as_str())
            || is_opposed(&w)
            || far_side
            || across_from(tokens, start).is_some()
    }) {
        start = across_from(tokens, start).map_or(start + 1, |from| from + 1);
    }
    let end = reference_end(tokens, start);
    let reference = reference_words(tokens, start, end, r);
    let flipped: Vec<String> = reference.iter().filter_map(|t| opposite(&bare(t))).collect();
    if flipped.is_empty() {
        return None;
    }
    let head = head_before(tokens, r);
    let noun = head
        .map(|(h, _)| bare(&tokens[h]))
        .filter(|w| NOUNS.contains(&w.as_str()))
        .or_else(|| reference.iter().map(|t| bare(t)).find(|w| NOUNS.contains(&w.as_str())))
        .unwrap_or_else(|| {
            let n: usize = reference.iter().map(|t| axes(&bare(t))).sum();
            if n >= 2 { "corner" } else { "edge" }.to_string()
        });
    let tail = punctuation(&tokens[end - 1]);
    let first = shared.map_or(r, |(first, _)| first);
    let (from, the) = head.unwrap_or((first, ""));
    Some((from, end, format!("{the}{} {noun}{tail}", flipped.join(" "))))
}

/// Words between a place's noun and its relation ("the wall that is opposite ...").
const COPULA: &[&str] = &["is", "that", "which", "that's", "lies", "sits"];

/// The noun the relation at `r` describes ("the corner opposite", "whichever wall is
/// opposite"): where the rewrite starts, and the article it needs there ("whichever wall is
/// opposite the south wall" is "the north wall").
fn head_before(tokens: &[String], r: usize) -> Option<(usize, &'static str)> {
    let mut h = r.checked_sub(1)?;
    while COPULA.contains(&bare(&tokens[h]).as_str()) && r - h <= 3 {
        h = h.checked_sub(1)?;
    }
    if !HEADS.contains(&bare(&tokens[h]).as_str()) {
        return None;
    }
    match h.checked_sub(1) {
        Some(d) if matches!(bare(&tokens[d]).as_str(), "whichever" | "which") => Some((d, "the ")),
        _ => Some((h, "")),
    }
}

/// The reference's words: `tokens[start..end]`, or for a pronoun ("north of that", "the one
/// opposite it") the last place said before the relation at `r`.
fn reference_words(tokens: &[String], start: usize, end: usize, r: usize) -> Vec<String> {
    let said = &tokens[start..end];
    let pronoun = said.first().is_some_and(|t| matches!(bare(t).as_str(), "it" | "that" | "this"));
    if pronoun && said.iter().all(|t| compass(&bare(t)).is_empty()) {
        let before: Vec<&str> = tokens[..r].iter().map(String::as_str).collect();
        if let Some(place) = super::last_place(&before) {
            return place.split(' ').map(str::to_string).collect();
        }
    }
    said.to_vec()
}

/// "(the corner) above / below / left of / south of (the) <corner>" at token `r`: the corner
/// one step from the reference along the relation's axis. Only where that step lands on a
/// corner: "above the NE corner" and "below the north wall" are left to be asked about.
fn shifted_at(tokens: &[String], r: usize) -> Option<Rewrite> {
    let word = bare(&tokens[r]);
    let (step, start) = match SHIFTS.iter().find(|(w, _)| *w == word) {
        Some((_, p)) => (*p, r + 1),
        None => {
            let (_, p) = SHIFT_PAIRS.iter().find(|(w, _)| *w == word)?;
            tokens.get(r + 1).filter(|t| bare(t) == "of")?;
            (*p, r + 2)
        }
    };
    if ends_clause(&tokens[r]) {
        return None;
    }
    let start = skip(tokens, start, &["the", "a"]);
    let end = reference_end(tokens, start);
    let reference = reference_words(tokens, start, end, r);
    let points: Vec<&str> = reference.iter().flat_map(|t| compass(&bare(t))).collect();
    let from = opposite(step)?;
    let ns_axis = |p: &str| matches!(p, "north" | "south");
    let kept = match points.as_slice() {
        [a, b] => match (*a == from, *b == from) {
            (true, false) => *b,
            (false, true) => *a,
            _ => return None,
        },
        // A wall's middle, for a corner: "the corner just below the middle of the west wall".
        [p] if ns_axis(p) != ns_axis(step) && corner_head(tokens, r) => *p,
        _ => return None,
    };
    let (ns, ew) = if matches!(step, "north" | "south") { (step, kept) } else { (kept, step) };
    let to = r.checked_sub(2).filter(|&k| {
        bare(&tokens[k]) == "to"
            && bare(&tokens[k + 1]) == "the"
            && !SHIFTS.iter().any(|(w, _)| *w == word)
    });
    let tail = punctuation(&tokens[end - 1]);
    Some((to.unwrap_or(r), end, format!("{ns} {ew} corner{tail}")))
}

/// Words that say two walls meet, first word then the rest.
const MEET: &[&[&str]] = &[
    &["meet"],
    &["meets"],
    &["meeting"],
    &["intersect"],
    &["intersects"],
    &["touch"],
    &["touches"],
    &["join"],
    &["meeting", "point"],
    &["junction"],
    &["intersection"],
    &["come", "together"],
    &["comes", "together"],
    &["coming", "together"],
];

/// "(where) the top edge and the left edge come together", "where the west edge meets the
/// north edge", "the junction of the south and east walls" at token `m` (the meeting word):
/// the corner of two walls on different axes, from its clause's start (or "where") to the
/// meeting, or to the clause's end when the second wall comes after it.
fn meeting_at(tokens: &[String], m: usize) -> Option<Rewrite> {
    let len = MEET
        .iter()
        .find(|p| {
            p.iter().enumerate().all(|(k, w)| tokens.get(m + k).is_some_and(|t| bare(t) == *w))
        })?
        .len();
    let from = (0..m).rev().find(|&k| ends_clause(&tokens[k])).map_or(0, |k| k + 1);
    let from = (from..m).find(|&k| bare(&tokens[k]) == "where").unwrap_or(from);
    // The walls said before the meeting ("the top edge and the left edge come together"),
    // else after it too ("where the west edge meets the north edge", "the meeting point of
    // the south edge and the east edge").
    let walls_at = |a: usize, b: usize| -> Vec<&'static str> {
        let mut points: Vec<&str> = tokens[a..b].iter().flat_map(|t| compass(&bare(t))).collect();
        points.sort_unstable();
        points.dedup();
        points
    };
    // Not where the meeting says "corner" itself: the stage reads those already.
    let said = |a: usize, b: usize| {
        let corner = tokens[a..b].iter().any(|t| bare(t).starts_with("corner"));
        let walls = tokens[a..b].iter().any(|t| is_wall_noun(&bare(t)));
        (walls && !corner).then(|| walls_at(a, b))
    };
    let met = m + len;
    let mut end = met;
    let mut points = said(from, m).unwrap_or_default();
    if points.len() < 2 && !ends_clause(&tokens[met - 1]) {
        end = reference_end_at_clause(tokens, met);
        points = said(from, end)?;
    }
    let ns = points.iter().find(|p| matches!(**p, "north" | "south"))?;
    let ew = points.iter().find(|p| matches!(**p, "east" | "west"))?;
    if points.len() != 2 {
        return None;
    }
    let tail = punctuation(&tokens[end - 1]);
    Some((from, end, format!("the {ns} {ew} corner{tail}")))
}

/// Whether "corner" comes just before the relation at `r` ("the corner (just) below ...").
fn corner_head(tokens: &[String], r: usize) -> bool {
    tokens[r.saturating_sub(4)..r].iter().any(|t| bare(t) == "corner")
}

/// The first token at or after `k` that is not one of `words`.
fn skip(tokens: &[String], mut k: usize, words: &[&str]) -> usize {
    while tokens.get(k).is_some_and(|t| words.contains(&bare(t).as_str())) {
        k += 1;
    }
    k
}

/// Words that say a turn round the arena seen from above, and whether it is clockwise.
const TURNS: &[(&str, bool)] = &[
    ("clockwise", true),
    ("anticlockwise", false),
    ("anti-clockwise", false),
    ("counterclockwise", false),
    ("counter-clockwise", false),
];
/// The corners and the walls in clockwise order, seen from above with north at the top.
const CORNERS_ROUND: [(&str, &str); 4] =
    [("north", "west"), ("north", "east"), ("south", "east"), ("south", "west")];
const WALLS_ROUND: [&str; 4] = ["north", "east", "south", "west"];

/// "(the corner) clockwise from the SW corner", "(one wall over) anticlockwise from the west
/// wall" at token `r`: the next corner or wall round from the reference, that way.
fn turned_at(tokens: &[String], r: usize) -> Option<Rewrite> {
    let (_, clockwise) = TURNS.iter().find(|(w, _)| *w == bare(&tokens[r]))?;
    if ends_clause(&tokens[r]) {
        return None;
    }
    let start = skip(tokens, r + 1, &["from", "of", "to", "the", "round", "around"]);
    let end = reference_end(tokens, start);
    let reference = reference_words(tokens, start, end, r);
    let points: Vec<&str> = reference.iter().flat_map(|t| compass(&bare(t))).collect();
    let step = |i: usize| if *clockwise { (i + 1) % 4 } else { (i + 3) % 4 };
    let text = match points.as_slice() {
        [a, b] => {
            let (ns, ew) = if same_axis(a, "north") { (*a, *b) } else { (*b, *a) };
            let at = CORNERS_ROUND.iter().position(|c| *c == (ns, ew))?;
            let (n, e) = CORNERS_ROUND[step(at)];
            format!("{n} {e} corner")
        }
        [p] => format!("{} wall", WALLS_ROUND[step(WALLS_ROUND.iter().position(|w| w == p)?)]),
        _ => return None,
    };
    Some((r, end, format!("{text}{}", punctuation(&tokens[end - 1]))))
}

/// "the west end of the south wall" at token `i` (the end's direction): the corner there.
fn end_of_a_wall_at(tokens: &[String], i: usize) -> Option<Rewrite> {
    let word = |k: usize| tokens.get(k).map(|t| bare(t)).unwrap_or_default();
    let [end] = compass(&word(i))[..] else { return None };
    if !matches!(word(i + 1).as_str(), "end" | "side") || word(i + 2) != "of" {
        return None;
    }
    let w = skip(tokens, i + 3, &["the"]);
    let [wall] = compass(&word(w))[..] else { return None };
    if same_axis(end, wall) || !is_wall_noun(&word(w + 1)) || ends_clause(&tokens[i + 1]) {
        return None;
    }
    let (ns, ew) = if same_axis(wall, "north") { (wall, end) } else { (end, wall) };
    Some((i, w + 2, format!("{ns} {ew} corner{}", punctuation(&tokens[w + 1]))))
}

/// "its centre" or "that wall" after a wall at token `i` ("touching the west wall at its
/// centre"): that wall.
fn its_at(tokens: &[String], i: usize) -> Option<Rewrite> {
    if !matches!(bare(&tokens[i]).as_str(), "its" | "that" | "this" | "the") {
        return None;
    }
    let refs: Vec<&str> = tokens.iter().map(String::as_str).collect();
    let wall = || super::last_wall(&refs[..i]);
    match super::back_at(&refs, i)? {
        super::Back::Its => Some((i, i + 1, format!("{}'s{}", wall()?, punctuation(&tokens[i])))),
        super::Back::ThatWall(n) => {
            let wall = wall().or_else(|| super::last_side(&refs[..i]))?;
            Some((i, i + n, format!("{wall}{}", punctuation(&tokens[i + n - 1]))))
        }
        _ => None,
    }
}

/// "the edge that the SE corner and the NE corner share" at token `s` (the "share"): the wall
/// both corners are on, from the wall's noun on.
fn shared_by_at(tokens: &[String], s: usize) -> Option<Rewrite> {
    let closes = ends_clause(&tokens[s])
        || tokens.get(s + 1).is_none_or(|t| STOPS.contains(&bare(t).as_str()));
    if !SHARE.contains(&bare(&tokens[s]).as_str()) || !closes {
        return None;
    }
    let that = (s.saturating_sub(12)..s)
        .rev()
        .find(|&k| matches!(bare(&tokens[k]).as_str(), "that" | "which"))?;
    let head = that.checked_sub(1).filter(|&h| is_wall_noun(&bare(&tokens[h])))?;
    let named: Vec<Vec<&str>> = tokens[that + 1..s]
        .split(|t| matches!(bare(t).as_str(), "and" | "&"))
        .map(|part| part.iter().flat_map(|t| compass(&bare(t))).collect::<Vec<_>>())
        .filter(|c| !c.is_empty())
        .collect();
    if named.len() < 2 || named.iter().any(|c| c.len() != 2) {
        return None;
    }
    let shared: Vec<&str> =
        named[0].iter().copied().filter(|d| named.iter().all(|c| c.contains(d))).collect();
    let [side] = shared.as_slice() else { return None };
    let tail = punctuation(&tokens[s]);
    Some((head, s + 1, format!("{side} edge{tail}")))
}

/// "(halfway) between <corner> and <corner>", "between the two south corners", "equidistant
/// from the two south corners" or "joins <corner> to <corner>" at token `b`: the edge both
/// corners lie on.
fn between_at(tokens: &[String], b: usize) -> Option<Rewrite> {
    let word = bare(&tokens[b]);
    let from = tokens.get(b + 1).is_some_and(|t| bare(t) == "from");
    let first = match word.as_str() {
        "between" => b + 1,
        w if JOINS.contains(&w) => b + 1,
        "equidistant" if from && !ends_clause(&tokens[b + 1]) => b + 2,
        "equally" if equally_far(tokens, b) => b + 3,
        _ => return None,
    };
    if ends_clause(&tokens[b]) {
        return None;
    }
    let end = reference_end_at_clause(tokens, first);
    let reference: Vec<String> = tokens[first..end].iter().map(|t| bare(t)).collect();
    let named: Vec<Vec<&str>> = reference
        .split(|w| w == "and" || w == "&" || w == "to" || w == "with")
        .map(|part| part.iter().flat_map(|w| compass(w)).collect::<Vec<_>>())
        .filter(|c| !c.is_empty())
        .collect();
    let from = b.checked_sub(1).filter(|&k| BETWEEN_BEFORE.contains(&bare(&tokens[k]).as_str()));
    let from = from.unwrap_or(b);
    let tail = punctuation(&tokens[end - 1]);
    // Not corners: the walls a corner lies between ("the corner between the top edge and
    // the right edge"), or a wall's middle ("halfway between its corners", "midway between
    // top and bottom").
    if !corner_before_wall(&reference) || named.is_empty() {
        return between_walls(tokens, b, &reference, &named).map(|text| (from, end, text + &tail));
    }
    let first = named.first()?;
    let shared: Vec<&str> =
        first.iter().copied().filter(|d| named.iter().all(|c| c.contains(d))).collect();
    let [side] = shared.as_slice() else { return None };
    Some((from, end, format!("the {side} edge{tail}")))
}

/// "equally far from" at token `b`.
fn equally_far(tokens: &[String], b: usize) -> bool {
    let word = |k: usize| tokens.get(k).map(|t| bare(t)).unwrap_or_default();
    matches!(word(b + 1).as_str(), "far" | "distant")
        && word(b + 2) == "from"
        && !ends_clause(&tokens[b + 2])
}

/// What "between" the walls or ends in `reference` names: the corner of two walls on
/// different axes, said of a corner ("the corner between the top edge and the right edge");
/// a wall's middle between two opposite walls ("the right edge, midway between top and
/// bottom") or between a wall's own ends ("halfway between its corners").
fn between_walls(
    tokens: &[String],
    b: usize,
    reference: &[String],
    named: &[Vec<&str>],
) -> Option<String> {
    let ends = reference.iter().any(|w| matches!(w.as_str(), "corners" | "ends"));
    let walls: Option<Vec<&str>> =
        named.iter().map(|c| if let [p] = c.as_slice() { Some(*p) } else { None }).collect();
    let corner = corner_head(tokens, b);
    match walls.as_deref() {
        Some([]) if ends && !corner => Some("middle".into()),
        Some([a, c]) if !corner && *c == opposite_point(a) => Some("middle".into()),
        Some([a, c]) if corner && !same_axis(a, c) => {
            let (ns, ew) = if same_axis(a, "north") { (a, c) } else { (c, a) };
            Some(format!("the {ns} {ew} corner"))
        }
        _ => None,
    }
}

/// The end of a reference starting at `start`: its clause's end or a [`STOPS`] word.
fn reference_end(tokens: &[String], start: usize) -> usize {
    let mut end = start;
    while end < tokens.len() && !STOPS.contains(&bare(&tokens[end]).as_str()) {
        end += 1;
        if ends_clause(&tokens[end - 1]) {
            break;
        }
    }
    end
}

/// The end of the clause starting at `start` ("and" belongs to it).
fn reference_end_at_clause(tokens: &[String], start: usize) -> usize {
    (start..tokens.len()).find(|&k| ends_clause(&tokens[k])).map_or(tokens.len(), |k| k + 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_relation_is_the_place_it_names() {
        for (s, want) in [
            ("the corner opposite the south-west one, go there", "the north-east corner, go there"),
            ("the middle of the wall facing the west wall", "the middle of the east wall"),
            ("the corner diagonal from the bottom right", "the top left corner"),
            ("the corner oposite the north-east one", "the south-west corner"),
            (
                "the lower-left corner, the one diagonal from NE",
                "the lower-left corner, the sw corner",
            ),
            ("go diagonally opposite the top left corner", "go bottom right corner"),
            ("halfway between the NE and NW corners, on the wall", "the north edge, on the wall"),
            ("between the two south corners", "the south edge"),
            (
                "the middle of the wall that joins the north-west corner to the south-west corner",
                "the middle of the wall that the west edge",
            ),
            (
                "the spot on the south wall equidistant from the two southern corners",
                "the spot on the south wall the south edge",
            ),
            ("the edge across from the north edge", "the south edge"),
            ("the corner diagonally across from the north-east one", "the south-west corner"),
            (
                "the spot straight across the room from the south edge",
                "the spot straight north edge",
            ),
            ("across the diagonal from the south-east corner", "north-west corner"),
            (
                "the corner directly above the south-east corner",
                "the corner directly north east corner",
            ),
            ("the corner to the left of the bottom right one", "the corner south west corner"),
            ("the corner below the NW corner, please", "the corner south west corner, please"),
            (
                "the corner just below the middle of the west wall, on the map I mean",
                "the corner just south west corner, on the map I mean",
            ),
            (
                "whichever corner is farthest from the north-east corner",
                "the south-west corner",
            ),
            (
                "Go to the corner that shares neither wall with the north-west corner.",
                "Go to the south-east corner.",
            ),
            ("the corner that doesn't share a wall with NE", "the corner that sw corner"),
            ("Park right where the west edge meets the north edge.", "Park right the north west corner."),
            ("the corner where the south wall meets the east wall", "the corner the south east corner"),
            ("the corner between the north and west walls", "the corner the north west corner"),
            ("the west end of the south wall, the corner", "the south west corner, the corner"),
            ("the corner clockwise from the south-west corner", "the corner north west corner"),
            (
                "Go to the corner just south of the north-east corner along the east wall.",
                "Go to the corner just south east corner along the east wall.",
            ),
            (
                "the next corner round anticlockwise from the north-east corner",
                "the next corner round north west corner",
            ),
            (
                "one wall over clockwise from the west wall, at its middle",
                "one wall over north wall, at the north wall's middle",
            ),
            (
                "the wall midpoint anticlockwise from the middle of the east wall",
                "the wall midpoint north wall",
            ),
            (
                "The spot on the south wall equally far from both of its ends.",
                "The spot on the south wall middle.",
            ),
            ("over to the left, the middle of that wall", "over to the left, the middle of the west wall"),
            (
                "Stop touching the west wall at its centre, facing west.",
                "Stop touching the west wall at the west wall's centre, facing west.",
            ),
            (
                "move to the corner between the top edge and the right edge",
                "move to the corner the north east corner",
            ),
            (
                "drive over to the right edge, midway between top and bottom",
                "drive over to the right edge, middle",
            ),
            (
                "go straight left until you reach the west wall, halfway between its corners.",
                "go straight left until you reach the west wall, middle.",
            ),
            (
                "The meeting point of the south edge and the east edge, get there.",
                "the south east corner, get there.",
            ),
            (
                "go stand in the middle of whichever wall is opposite the south wall",
                "go stand in the middle of the north wall",
            ),
            (
                "you see the south-east corner? go to the corner straight north of that, same side",
                "you see the south-east corner? go to the corner straight north east corner, same side",
            ),
            ("the corner at the west end, the far end from the top", "the corner at the west end, the bottom edge"),
            (
                "The middle of the edge that the south-east corner and the north-east corner share.",
                "The middle of the east edge.",
            ),
        ] {
            assert_eq!(plain(s), want, "{s}");
        }
    }

    #[test]
    fn what_it_cannot_place_stays() {
        for s in [
            "Agent, go to the north east corner",
            "take it across the pen",
            "make your way across to the centre of the right-hand wall",
            "between the NE and SW corners",
            "the spot opposite the door",
            "the corner opposite",
            "the corner above the NE corner",
            "just below the north wall",
            "the spot just below the middle of the west wall",
            "go over to the NE corner",
            "stay away",
            "where the north and south walls meet",
            "the corner that shares the north wall with the NE corner",
            "the west end of the same wall",
            "go round clockwise",
            "the corner clockwise from the door",
        ] {
            assert!(matches!(plain(s), Cow::Borrowed(_)), "{s}: {}", plain(s));
        }
    }
}
