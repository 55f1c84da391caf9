//! A sentence in the catalogue's own words before it is read. The catalogue names one place per
//! sentence, in place words, each word in one sense; operators also correct themselves, name a
//! place through another, and use words in other senses. In order ([`READERS`]): "right" that
//! means "exactly" or is a discourse word is left out ([`right`], first, so no later reader
//! takes it for east); a clock position becomes compass words ([`clock`]); a place chosen from
//! several by a comparison becomes the one chosen ([`choice`]); superlatives, rarer words and
//! slips become the plain direction words ([`place_forms`]); a place said from where the robot
//! faces becomes that place ([`facing`]); what else is on the floor becomes a start
//! ([`scene`]); a drive along a wall becomes where
//! it ends ([`travel`]); a corner said by the walls it is on and the places it is not becomes
//! that corner ([`place_constraints`], before a ruled-out reference is dropped as a
//! negation); a correction or a negated place keeps only the place meant ([`correction`]); a
//! path's start is left out ([`path`]); a place said through another becomes the place it
//! names ([`relation`]); a motion that names two axes ("up and to the left") becomes the
//! corner's words ([`motion`]); asides that say no place are left out ([`asides`]). No
//! training sentence holds any of them, so a fitted stage reads its catalogue as before. The
//! sentence shown and logged is the one typed.

use std::borrow::Cow;

pub mod asides;
pub mod choice;
pub mod clock;
pub mod correction;
pub mod directions;
pub mod facing;
pub mod motion;
pub mod path;
pub mod place_constraints;
pub mod place_forms;
pub mod relation;
pub mod right;
pub mod scene;
pub mod travel;

/// The catalogue's addressing prefix, kept as it is.
const PREFIX: &str = "Agent,";

/// A reader: its name and what it makes of a sentence (unchanged, not copied, when it reads
/// nothing there).
pub type Reader = (&'static str, fn(&str) -> Cow<'_, str>);

/// The readers, in the order they are applied.
pub const READERS: [Reader; 13] = [
    ("right", right::plain),
    ("clock", clock::plain),
    ("choice", choice::plain),
    ("place_forms", place_forms::plain),
    ("facing", facing::plain),
    ("scene", scene::plain),
    ("travel", travel::plain),
    ("place_constraints", place_constraints::plain),
    ("correction", correction::plain),
    ("path", path::plain),
    ("relation", relation::plain),
    ("motion", motion::plain),
    ("asides", asides::plain),
];

/// `sentence` in the catalogue's words; unchanged (and not copied) when nothing applies.
pub fn plain(sentence: &str) -> Cow<'_, str> {
    let mut out = Cow::Borrowed(sentence);
    for (_, read) in READERS {
        let changed = match read(&out) {
            Cow::Owned(s) => Some(s),
            Cow::Borrowed(_) => None,
        };
        if let Some(s) = changed {
            out = Cow::Owned(s);
        }
    }
    out
}

/// `sentence` with each span that `at` reads put as its words, keeping the punctuation the
/// span ended with; unchanged (and not copied) when `at` reads none. `at(tokens, i)` is the
/// words for the span starting at token `i` and the token after it.
fn rewrite_spans(
    sentence: &str,
    at: impl Fn(&[&str], usize) -> Option<(String, usize)>,
) -> Cow<'_, str> {
    let tokens: Vec<&str> = sentence.split_whitespace().collect();
    let mut out: Vec<String> = Vec::with_capacity(tokens.len());
    let mut changed = false;
    let mut i = 0;
    while i < tokens.len() {
        match at(&tokens, i) {
            Some((words, end)) => {
                out.push(format!("{words}{}", punctuation(tokens[end - 1])));
                changed = true;
                i = end;
            }
            None => {
                out.push(tokens[i].to_string());
                i += 1;
            }
        }
    }
    if changed {
        Cow::Owned(out.join(" "))
    } else {
        Cow::Borrowed(sentence)
    }
}

/// Relation words after which "it" is a place ("the wall facing it", "the corner above it").
const IT_AFTER: &[&str] =
    &["facing", "opposite", "from", "across", "below", "above", "under", "beneath", "beside"];
/// Words after "its" that make it a wall's ("its midpoint").
const WALL_PARTS: &[&str] = directions::MIDDLES;
/// Words that may follow "opposite" when it has an object ("opposite the NE corner").
const OBJECT_START: &[&str] = &["the", "to", "of", "from", "a", "an", "that", "this", "it"];

/// A reference back to the place said before, and what it becomes.
enum Back {
    /// "it" after a relation word, "that" ending a clause after one ("north of that"): the
    /// place.
    It,
    /// "opposite" with no place after it ("the one opposite", "the opposite wall"):
    /// "opposite" and the place.
    Opposite,
    /// "its midpoint", "its west end": the wall's.
    Its,
    /// "that wall", "the same wall" (this many tokens): the wall.
    ThatWall(usize),
}

/// The places a reference back stands for: the last place said, and the last wall.
pub(crate) struct Said<'a> {
    pub place: &'a str,
    pub wall: Option<&'a str>,
    /// Whether the tokens name a place of their own: then an "it" after it is that place
    /// ("the right side, the corner below it").
    pub own: bool,
}

/// `tokens` with each reference back ([`Back`]) put as what it stands for: the nearest place
/// said before it, in `tokens` first ("the right side, the corner below it"), else `said`.
fn put_it(tokens: &[&str], said: &Said<'_>) -> Vec<String> {
    let mut out: Vec<String> = Vec::with_capacity(tokens.len());
    let mut k = 0;
    while k < tokens.len() {
        let tail = punctuation(tokens[k]);
        let Some(back) = back_at(tokens, k) else {
            out.push(tokens[k].to_string());
            k += 1;
            continue;
        };
        // Read only at a reference: what was put so far, its last place and wall.
        let so_far: Vec<&str> = out.iter().flat_map(|t| t.split(' ')).collect();
        let own_place = last_place(&so_far);
        let place = own_place.clone().unwrap_or_else(|| said.place.to_string());
        let wall = last_wall(&so_far).or_else(|| said.wall.map(str::to_string));
        match back {
            Back::It if !said.own || own_place.is_none() => out.push(format!("{place}{tail}")),
            Back::Opposite => {
                // "the opposite wall": the noun goes, the place says it.
                let noun = !ends_clause(tokens[k])
                    && tokens.get(k + 1).is_some_and(|t| HEAD_NOUNS.contains(&bare(t).as_str()));
                let tail = if noun { punctuation(tokens[k + 1]) } else { tail };
                out.push(format!("opposite {place}{tail}"));
                k += usize::from(noun);
            }
            Back::Its => out.push(format!("{}'s{tail}", wall.unwrap_or(place))),
            Back::ThatWall(n) => {
                let said_side = || last_side(&place.split(' ').collect::<Vec<_>>());
                let side = || {
                    last_side(&so_far)
                        .or_else(said_side)
                        .or_else(|| wall_driven_from(&place, tokens))
                };
                match wall.or_else(side) {
                    Some(w) => out.push(format!("{w}{}", punctuation(tokens[k + n - 1]))),
                    None => out.extend(tokens[k..k + n].iter().map(|t| t.to_string())),
                }
                k += n - 1;
            }
            _ => out.push(tokens[k].to_string()),
        }
        k += 1;
    }
    // One token per word, so what follows reads what was put ("its" after "that wall").
    out.iter().flat_map(|t| t.split(' ')).map(str::to_string).collect()
}

/// The wall of corner `place` that a drive up or down (or left or right) follows: "the SW
/// corner, no, go up that wall to its middle" is the west wall.
fn wall_driven_from(place: &str, tokens: &[&str]) -> Option<String> {
    let points: Vec<&str> = place.split(' ').flat_map(directions::compass).collect();
    let [ns, ew] = points.as_slice() else { return None };
    let moves = |ws: &[&str]| tokens.iter().any(|t| ws.contains(&bare(t).as_str()));
    let vertical = moves(&["up", "down", "upwards", "downwards"]);
    let across = moves(&["left", "right", "leftwards", "rightwards", "across"]);
    match (vertical, across) {
        (true, false) => Some(format!("the {ew} wall")),
        (false, true) => Some(format!("the {ns} wall")),
        _ => None,
    }
}

/// Nouns a bare "opposite" may come before ("the opposite one", "the opposite wall").
const HEAD_NOUNS: &[&str] = &["one", "wall", "edge", "side", "corner", "end"];

/// Whether `tokens` refer back to a place said before ([`Back`]).
fn says_it(tokens: &[&str]) -> bool {
    (0..tokens.len()).any(|k| back_at(tokens, k).is_some())
}

/// The reference back at token `k`, if it is one.
fn back_at(tokens: &[&str], k: usize) -> Option<Back> {
    let word = bare(tokens[k]);
    let next = tokens.get(k + 1).map(|t| bare(t));
    let before = k.checked_sub(1).map(|b| bare(tokens[b]));
    if word == "it" && before.as_ref().is_some_and(|b| IT_AFTER.contains(&b.as_str())) {
        return Some(Back::It);
    }
    // "north of that, same side": "that" alone after a relation's "of".
    let alone = ends_clause(tokens[k]) || k + 1 == tokens.len();
    let after_relation = before.is_some_and(|b| b == "of" || IT_AFTER.contains(&b.as_str()));
    if matches!(word.as_str(), "that" | "this") && alone && after_relation {
        return Some(Back::It);
    }
    let no_object = ends_clause(tokens[k])
        || next.as_ref().is_none_or(|n| {
            !OBJECT_START.contains(&n.as_str()) && directions::compass(n).is_empty()
        });
    if word == "opposite" && no_object {
        return Some(Back::Opposite);
    }
    if let Some(n) = that_wall_at(tokens, k) {
        return Some(Back::ThatWall(n));
    }
    let after_next = tokens.get(k + 2).map(|t| bare(t));
    let part = next.as_ref().is_some_and(|n| {
        WALL_PARTS.contains(&n.as_str())
            || !directions::compass(n).is_empty()
                && after_next.is_some_and(|a| matches!(a.as_str(), "end" | "corner" | "half"))
    });
    (word == "its" && !ends_clause(tokens[k]) && part).then_some(Back::Its)
}

/// How many tokens "that wall", "the same wall", "that same side" at `k` span.
fn that_wall_at(tokens: &[&str], k: usize) -> Option<usize> {
    let word = |i: usize| tokens.get(i).map(|t| bare(t)).unwrap_or_default();
    let pointing = matches!(word(k).as_str(), "that" | "this");
    let same = matches!(word(k).as_str(), "that" | "this" | "the") && word(k + 1) == "same";
    if same && !ends_clause(tokens[k + 1]) && directions::is_wall_noun(&word(k + 2)) {
        Some(3)
    } else if pointing && !ends_clause(tokens[k]) && directions::is_wall_noun(&word(k + 1)) {
        Some(2)
    } else {
        None
    }
}

/// The last place `tokens` name, as "the <direction words> <noun>" ("the south-west corner");
/// `None` when they name none by direction.
fn last_place(tokens: &[&str]) -> Option<String> {
    let words: Vec<String> = tokens.iter().map(|t| bare(t)).collect();
    let run = directions::runs(&words, |k| directions::compass_at(&words, k)).pop()?;
    // No noun said: two axes are a corner ("the top left"), one a wall ("the top middle").
    let noun = run
        .noun
        .clone()
        .unwrap_or_else(|| if run.points.len() == 1 { "wall" } else { "corner" }.into());
    Some(format!("the {} {noun}", words[run.first..=run.last].join(" ")))
}

/// The wall on the last side `tokens` name by one direction, with or without a wall noun
/// ("over to the left" is the west wall).
fn last_side(tokens: &[&str]) -> Option<String> {
    let words: Vec<String> = tokens.iter().map(|t| bare(t)).collect();
    let runs = directions::runs(&words, |k| directions::compass_at(&words, k));
    // "the west end of ..." says where on a wall, not which.
    let end =
        |r: &&directions::Run| words.get(r.last + 1).is_some_and(|w| w == "end" || w == "half");
    let run = runs.iter().rev().find(|r| !end(r)).filter(|r| r.points.len() == 1)?;
    Some(format!("the {} wall", run.points[0]))
}

/// The last wall `tokens` name by one direction and a wall noun ("the west wall").
fn last_wall(tokens: &[&str]) -> Option<String> {
    let words: Vec<String> = tokens.iter().map(|t| bare(t)).collect();
    let runs = directions::runs(&words, |k| directions::compass_at(&words, k));
    let wall = |r: &&directions::Run| {
        r.points.len() == 1 && r.noun.as_deref().is_some_and(directions::is_wall_noun)
    };
    let run = runs.iter().rev().find(wall)?;
    Some(format!("the {} {}", words[run.first], run.noun.as_deref().unwrap_or_default()))
}

/// How many tokens the longest of `phrases` that starts at token `k` spans (words compared
/// by their letters, lowercased).
fn phrase_at(tokens: &[&str], k: usize, phrases: &[&[&str]]) -> Option<usize> {
    phrases
        .iter()
        .filter(|p| {
            p.len() <= tokens.len() - k && p.iter().zip(&tokens[k..]).all(|(w, t)| bare(t) == *w)
        })
        .map(|p| p.len())
        .max()
}

/// The clauses of `tokens` from `start`, as token ranges: a clause ends with its punctuation or
/// a dash (a dash is a clause of its own), and one starts at each token `k` where
/// `starts_one(k)` says so.
fn clauses(
    tokens: &[&str],
    start: usize,
    starts_one: impl Fn(usize) -> bool,
) -> Vec<(usize, usize)> {
    let mut found = Vec::new();
    let mut from = start;
    for (k, token) in tokens.iter().enumerate().skip(start) {
        let dash = is_dash(token);
        if dash || k > from && starts_one(k) {
            found.push((from, k));
            from = k;
        }
        if dash || ends_clause(token) {
            found.push((from, k + 1));
            from = k + 1;
        }
    }
    if from < tokens.len() {
        found.push((from, tokens.len()));
    }
    found.retain(|(a, b)| a < b);
    found
}

/// Whether a token is a dash ("-", "--", an en or em dash).
fn is_dash(token: &str) -> bool {
    !token.is_empty() && token.chars().all(|c| matches!(c, '-' | '\u{2013}' | '\u{2014}'))
}

/// A token's letters, lowercased ("Right," -> "right").
fn bare(token: &str) -> String {
    token.trim_matches(|c: char| !c.is_alphanumeric()).to_lowercase()
}

/// Whether a clause ends with the token ("corner," "wall." "NW...").
fn ends_clause(token: &str) -> bool {
    token.ends_with([',', ';', '.', '!', '?', '\u{2026}'])
}

/// The punctuation a token ends with ("one," -> ","), kept when the token is rewritten.
fn punctuation(token: &str) -> String {
    let tail: String = token.chars().rev().take_while(|c| !c.is_alphanumeric()).collect();
    tail.chars().rev().collect()
}
