//! A sentence that corrects itself or names a place it does not mean: "the upper left -- no
//! wait, the upper right corner", "top right -- sorry, I mean top left", "not the top, the
//! bottom edge", "the north side, not the corner". The stage reads every place word it is
//! given and lands between the two places; only the place meant is kept. Applied only where
//! place words are left on both sides, so "the NE corner, no rush" and "sorry to bother you,
//! the NE corner" stay as they are.

use std::borrow::Cow;

use super::directions::{axes, is_place_word};
use super::{bare, ends_clause, PREFIX};

/// Words that start a correction at the start of a clause.
const MARKERS: &[&str] = &["sorry", "actually", "oops", "correction", "rather", "instead"];
/// Markers that are a correction only when a clause ends with them or another marker follows
/// ("no, the south wall", "no wait, ...", "er, ..."; not "no rush", "wait there").
const SHORT_MARKERS: &[&str] = &["no", "nope", "nah", "wait", "er", "erm", "uh", "um"];
/// Two-word markers, first word then second.
const MARKER_PAIRS: &[(&str, &str)] = &[
    ("i", "mean"),
    ("i", "meant"),
    ("scratch", "that"),
    ("make", "that"),
    ("my", "bad"),
    ("my", "mistake"),
    ("or", "rather"),
];
/// Words that negate what follows up to the end of their clause.
const NEGATIONS: &[&str] = &["not", "don't", "dont", "never"];

/// `sentence` with only the place it means; unchanged (and not copied) when it names one.
pub fn plain(sentence: &str) -> Cow<'_, str> {
    let tokens: Vec<&str> = sentence.split_whitespace().collect();
    let start = usize::from(tokens.first() == Some(&PREFIX));
    let from = last_correction(&tokens, start).unwrap_or(start);
    let kept = without_negations(&tokens[from..]);
    if from == start && kept.len() == tokens.len() - start {
        return Cow::Borrowed(sentence);
    }
    let prefix = tokens[..start].iter().copied();
    Cow::Owned(prefix.chain(kept).collect::<Vec<_>>().join(" "))
}

/// Where the place meant starts: after the last correction with place words before it and a
/// place named after it (a direction or a number: "the north-east, er, corner" is not one).
fn last_correction(tokens: &[&str], start: usize) -> Option<usize> {
    (start + 1..tokens.len()).rev().filter(|&i| clause_starts(tokens, i)).find_map(|i| {
        let after = after_markers(tokens, i)?;
        let named = tokens[after..].iter().any(|t| names_where(&bare(t)));
        (has_place(&tokens[start..i]) && named).then_some(after)
    })
}

/// The tokens without each negated clause ("not the corner") whose place words are not the
/// only ones; a "but" after it goes too.
fn without_negations<'a>(tokens: &[&'a str]) -> Vec<&'a str> {
    let mut drop = vec![false; tokens.len()];
    for i in (0..tokens.len()).filter(|&i| NEGATIONS.contains(&bare(tokens[i]).as_str())) {
        let end = (i..tokens.len())
            .find(|&k| {
                k > i && (bare(tokens[k]) == "but" || is_dash(tokens[k])) || ends_clause(tokens[k])
            })
            .map_or(tokens.len(), |k| if bare(tokens[k]) == "but" { k } else { k + 1 });
        let mut rest = tokens
            .iter()
            .enumerate()
            .filter(|&(k, _)| !drop[k] && !(i..end).contains(&k))
            .map(|(_, t)| *t);
        if has_place(&tokens[i + 1..end]) && rest.any(|t| is_place_word(&bare(t))) {
            let but = tokens.get(end).is_some_and(|t| bare(t) == "but");
            drop[i..end + usize::from(but)].iter_mut().for_each(|d| *d = true);
        }
    }
    tokens.iter().zip(drop).filter(|(_, d)| !d).map(|(t, _)| *t).collect()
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

/// How many tokens the marker at `k` spans.
fn marker_at(tokens: &[&str], k: usize) -> Option<usize> {
    let word = bare(tokens[k]);
    let next = tokens.get(k + 1).map(|t| bare(t));
    if MARKER_PAIRS.iter().any(|(a, b)| word == *a && next.as_deref() == Some(*b)) {
        return Some(2);
    }
    if MARKERS.contains(&word.as_str()) {
        return Some(1);
    }
    let closes = ends_clause(tokens[k]) || marker_after(tokens, k);
    (SHORT_MARKERS.contains(&word.as_str()) && closes).then_some(1)
}

/// Whether another marker follows the one at `k` ("no wait").
fn marker_after(tokens: &[&str], k: usize) -> bool {
    tokens.get(k + 1).is_some_and(|t| {
        let w = bare(t);
        MARKERS.contains(&w.as_str())
            || SHORT_MARKERS.contains(&w.as_str())
            || MARKER_PAIRS.iter().any(|(a, _)| w == *a)
    })
}

/// Whether a clause starts at token `i`: after a clause's end or a dash.
fn clause_starts(tokens: &[&str], i: usize) -> bool {
    ends_clause(tokens[i - 1]) || is_dash(tokens[i - 1]) || is_dash(tokens[i])
}

fn is_dash(token: &str) -> bool {
    !token.is_empty() && token.chars().all(|c| matches!(c, '-' | '\u{2013}' | '\u{2014}'))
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
        ] {
            assert!(matches!(plain(s), Cow::Borrowed(_)), "{s}: {}", plain(s));
        }
    }
}
