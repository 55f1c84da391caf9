//! What else is on the floor: "the other robot is parked at the SE corner; go to the corner
//! opposite it", "you're at the middle of the north wall; go straight across to the middle of
//! the opposite wall", "go to the middle of the west wall, keeping clear of the other robot
//! near the NW corner", "there's a spill near the middle of the north wall, so go around it
//! and on to the middle of the east wall", "turn left first, then head to the centre of the
//! north wall". A clause that says where something is, or what to keep clear of, names a
//! place that is not the goal; the stage would read it as one. It becomes a start ("from the
//! SE corner;"), which the path reader leaves out and the relations read as the reference
//! ("opposite it"), and a turn said first is left out. Only where another clause says a place.

use std::borrow::Cow;

use super::directions::{axes, is_place_word, is_wall_noun, MIDDLES};
use super::{bare, PREFIX};

/// Phrases that start a clause saying where something is or what to keep clear of.
const SCENE: &[&[&str]] = &[
    &["the", "other", "robot"],
    &["another", "robot"],
    &["while", "the", "other", "robot"],
    &["there's"],
    &["theres"],
    &["there", "is"],
    &["there", "are"],
    &["you're"],
    &["youre"],
    &["you", "are"],
    &["watch", "out"],
    &["keeping", "clear"],
    &["keep", "clear"],
    &["stay", "clear"],
    &["steer", "clear"],
    &["mind", "the"],
    &["careful"],
    &["beware"],
];
/// Verbs that start the goal after "and".
const GOING: &[&str] = &[
    "go", "head", "drive", "park", "stop", "get", "make", "move", "proceed", "roll", "end", "come",
];

/// `sentence` with its scene clauses as starts; unchanged (and not copied) when it has none.
pub fn plain(sentence: &str) -> Cow<'_, str> {
    let tokens: Vec<&str> = sentence.split_whitespace().collect();
    let start = usize::from(tokens.first() == Some(&PREFIX));
    let clauses = super::clauses(&tokens, start, |k| goal_starts(&tokens, k));
    // A place word, or a reference back to the scene's ("straight across from it").
    let says = |c: &(usize, usize)| {
        let part = &tokens[c.0..c.1];
        part.iter().any(|t| is_place_word(&bare(t))) || super::says_it(part)
    };
    let scene: Vec<bool> = clauses.iter().map(|c| is_scene(&tokens, c)).collect();
    let turn: Vec<bool> = clauses.iter().map(|c| is_turn_first(&tokens, c)).collect();
    let goal = clauses.iter().enumerate().any(|(i, c)| !scene[i] && !turn[i] && says(c));
    if !goal || !scene.iter().chain(&turn).any(|s| *s) {
        return Cow::Borrowed(sentence);
    }
    let mut out: Vec<String> = tokens[..start].iter().map(|t| t.to_string()).collect();
    for (i, c) in clauses.iter().enumerate() {
        let part = &tokens[c.0..c.1];
        if turn[i] {
            continue;
        }
        match (scene[i], place_phrase(part)) {
            (true, Some(place)) => {
                let said = super::punctuation(part[part.len() - 1]);
                let end = if said.is_empty() { ",".to_string() } else { said };
                out.push(format!("from {place}{end}"));
            }
            (true, None) => {}
            (false, _) => out.extend(part.iter().map(|t| t.to_string())),
        }
    }
    Cow::Owned(out.join(" "))
}

/// Whether a clause starts at token `k`: "then", "so", or "and" before a verb of going ("stay
/// clear and go to ...": the goal is a clause of its own).
fn goal_starts(tokens: &[&str], k: usize) -> bool {
    let next = tokens.get(k + 1).map(|t| bare(t)).unwrap_or_default();
    let word = bare(tokens[k]);
    matches!(word.as_str(), "then" | "so") || word == "and" && GOING.contains(&next.as_str())
}

/// Whether the clause says where something is or what to keep clear of.
fn is_scene(tokens: &[&str], c: &(usize, usize)) -> bool {
    let lead = usize::from(matches!(bare(tokens[c.0]).as_str(), "and" | "so" | "but"));
    c.0 + lead < c.1 && super::phrase_at(&tokens[..c.1], c.0 + lead, SCENE).is_some()
}

/// "turn left first", "turn right first, then ...": a turn before the goal.
fn is_turn_first(tokens: &[&str], c: &(usize, usize)) -> bool {
    let words: Vec<String> = tokens[c.0..c.1].iter().map(|t| bare(t)).collect();
    matches!(words.as_slice(), [t, side, rest @ ..]
        if t == "turn" && matches!(side.as_str(), "left" | "right") && rest.iter().all(|w| matches!(w.as_str(), "first" | "and")))
}

/// The place the clause names, from its first place word to its last place noun ("the middle
/// of the west wall", "the north-west corner").
fn place_phrase(part: &[&str]) -> Option<String> {
    let words: Vec<String> = part.iter().map(|t| bare(t)).collect();
    let first = words.iter().position(|w| axes(w) > 0 || MIDDLES.contains(&w.as_str()))?;
    let last = words.iter().rposition(|w| w.starts_with("corner") || is_wall_noun(w))?;
    (last >= first).then(|| format!("the {}", words[first..=last].join(" ")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_scene_becomes_a_start() {
        for (s, want) in [
            (
                "While the other robot is parked at the south-east corner, go to the corner opposite it.",
                "from the south-east corner, go to the corner opposite it.",
            ),
            (
                "You're at the middle of the north wall; go straight across to the middle of the opposite wall.",
                "from the middle of the north wall; go straight across to the middle of the opposite wall.",
            ),
            (
                "Go to the middle of the west wall, keeping clear of the other robot near the north-west corner.",
                "Go to the middle of the west wall, from the north-west corner.",
            ),
            (
                "There's a spill near the middle of the north wall, so go around it and on to the middle of the east wall.",
                "from the middle of the north wall, so go around it and on to the middle of the east wall.",
            ),
            (
                "Turn left first, then head to the centre of the north wall and wait there.",
                "then head to the centre of the north wall and wait there.",
            ),
            ("you're doing great, the NE corner", "the NE corner"),
            (
                "The other robot is sweeping near the east wall; stay clear and go to the middle of the south wall.",
                "from the east wall; and go to the middle of the south wall.",
            ),
            (
                "The other robot is at the middle of the east wall; go to the spot straight across from it.",
                "from the middle of the east wall; go to the spot straight across from it.",
            ),
        ] {
            assert_eq!(plain(s), want, "{s}");
        }
    }

    #[test]
    fn no_scene_or_no_goal_stays() {
        for s in [
            "go to the north-east corner",
            "the other robot is at the north-east corner",
            "turn left",
        ] {
            assert!(matches!(plain(s), Cow::Borrowed(_)), "{s}: {}", plain(s));
        }
    }
}
