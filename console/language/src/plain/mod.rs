//! A sentence in the catalogue's own words before it is read. The catalogue names one place per
//! sentence, in place words, each word in one sense; operators also correct themselves, name a
//! place through another, and use words in other senses. In order: "right" that means "exactly"
//! or is a discourse word is left out ([`right`], first, so no later reader takes it for east);
//! a drive along a wall becomes where it ends ([`travel`]);
//! a corner said by the walls it is on and the places it is not becomes that corner
//! ([`place_constraints`], before a ruled-out reference is dropped as a negation); a correction or a negated place keeps only the place meant ([`correction`]); a path's start is left out ([`path`]); a place said
//! through another becomes the place it names ([`relation`]); a motion that names two axes ("up
//! and to the left") becomes the corner's words ([`motion`]). No training sentence holds any of
//! them, so a fitted stage reads its catalogue as before. The sentence shown and logged is the
//! one typed.

use std::borrow::Cow;

pub mod correction;
pub mod directions;
pub mod motion;
pub mod path;
pub mod place_constraints;
pub mod relation;
pub mod right;
pub mod travel;

/// The catalogue's addressing prefix, kept as it is.
const PREFIX: &str = "Agent,";

/// `sentence` in the catalogue's words; unchanged (and not copied) when nothing applies.
pub fn plain(sentence: &str) -> Cow<'_, str> {
    let steps: [fn(&str) -> Cow<'_, str>; 7] = [
        right::plain,
        travel::plain,
        place_constraints::plain,
        correction::plain,
        path::plain,
        relation::plain,
        motion::plain,
    ];
    let mut out = Cow::Borrowed(sentence);
    for step in steps {
        let changed = match step(&out) {
            Cow::Owned(s) => Some(s),
            Cow::Borrowed(_) => None,
        };
        if let Some(s) = changed {
            out = Cow::Owned(s);
        }
    }
    out
}

/// Relation words after which "it" is a place ("the wall facing it", "the corner above it").
const IT_AFTER: &[&str] =
    &["facing", "opposite", "from", "across", "below", "above", "under", "beneath", "beside"];

/// `tokens` with each "it" after a relation word put as `place` (what it stands for).
fn put_it(tokens: &[&str], place: &str) -> Vec<String> {
    (0..tokens.len())
        .map(|k| {
            if it_after_relation(tokens, k) {
                format!("{place}{}", punctuation(tokens[k]))
            } else {
                tokens[k].to_string()
            }
        })
        .collect()
}

/// Whether `tokens` say a place as "it" after a relation word ("the corner above it").
fn says_it(tokens: &[&str]) -> bool {
    (1..tokens.len()).any(|k| it_after_relation(tokens, k))
}

/// Whether token `k` is an "it" after a relation word.
fn it_after_relation(tokens: &[&str], k: usize) -> bool {
    k > 0 && IT_AFTER.contains(&bare(tokens[k - 1]).as_str()) && bare(tokens[k]) == "it"
}

/// The last place `tokens` name, as "the <direction words> <noun>" ("the south-west corner");
/// `None` when they name none by direction.
fn last_place(tokens: &[&str]) -> Option<String> {
    let has = |t: &str| !directions::compass(&bare(t)).is_empty();
    let last = tokens.iter().rposition(|t| has(t))?;
    let first = (0..=last).rev().take_while(|&k| has(tokens[k])).last()?;
    let noun = tokens[last + 1..]
        .iter()
        .take(2)
        .map(|t| bare(t))
        .find(|w| directions::NOUNS.contains(&w.as_str()));
    let words: Vec<String> = tokens[first..=last].iter().map(|t| bare(t)).collect();
    Some(format!("the {} {}", words.join(" "), noun.unwrap_or_else(|| "corner".into())))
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
