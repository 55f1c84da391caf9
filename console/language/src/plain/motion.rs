//! A direction said as a motion on both axes: "up and to the left", "down and right", "up and
//! over to the right". The
//! catalogue has no "up" or "down", so the pool leaves them out and only the side is read
//! (the east or west edge instead of the corner). The motion becomes the catalogue's corner
//! words: "upper left", "lower right".

use std::borrow::Cow;

use super::bare;

/// The vertical word and what the catalogue calls it.
const VERTICAL: &[(&str, &str)] = &[("up", "upper"), ("down", "lower")];
/// The horizontal words.
const HORIZONTAL: &[&str] = &["left", "right"];

/// `sentence` with each "up/down and (to the) left/right" as "upper/lower left/right".
pub fn plain(sentence: &str) -> Cow<'_, str> {
    // Keeps the punctuation the motion ended with ("... left, into the corner").
    super::rewrite_spans(sentence, |tokens, i| {
        motion_at(tokens, i)
            .map(|(vertical, horizontal, end)| (format!("{vertical} {horizontal}"), end))
    })
}

/// The motion starting at token `i`: its catalogue words and the token after it.
fn motion_at(tokens: &[&str], i: usize) -> Option<(&'static str, &'static str, usize)> {
    let word = bare(tokens[i]);
    let (_, vertical) = VERTICAL.iter().find(|(w, _)| *w == word)?;
    if tokens[i].ends_with(',') || tokens.get(i + 1).map(|t| bare(t))? != "and" {
        return None;
    }
    let mut k = i + 2;
    if tokens.get(k).is_some_and(|t| bare(t) == "over") {
        k += 1;
    }
    if tokens.get(k).is_some_and(|t| bare(t) == "to")
        && tokens.get(k + 1).is_some_and(|t| bare(t) == "the")
    {
        k += 2;
    }
    let side = bare(tokens.get(k)?);
    let horizontal = HORIZONTAL.iter().find(|h| **h == side)?;
    Some((vertical, horizontal, k + 1))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_motion_on_both_axes_is_the_corners_words() {
        for (s, want) in [
            (
                "drive down and to the right until you reach the corner",
                "drive lower right until you reach the corner",
            ),
            (
                "now then, up and to the left, into the corner",
                "now then, upper left, into the corner",
            ),
            (
                "go up and left all the way into the corner",
                "go upper left all the way into the corner",
            ),
            ("Move the robot up and to the right.", "Move the robot upper right."),
            ("head down and over to the left into the corner", "head lower left into the corner"),
        ] {
            assert_eq!(plain(s), want, "{s}");
        }
    }

    #[test]
    fn other_ups_and_downs_stay() {
        for s in [
            "go up to the north edge",
            "head down to the bottom left corner",
            "up, and to the left wall",
            "turn left and go up",
            "go down and wait",
        ] {
            assert!(matches!(plain(s), Cow::Borrowed(_)), "{s}: {}", plain(s));
        }
    }
}
