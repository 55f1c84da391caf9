//! A direction said as a position on a clock face, twelve at the top: "twelve o'clock" is
//! north, "three o'clock" east, "half past ten" (or "ten thirty", "half ten") north-west. The
//! stage has never seen a clock, so the position becomes the compass words. Only the eight
//! positions the arena's places lie at are read; "two o'clock" lies between two of them and
//! is left, to be asked about.

use std::borrow::Cow;

use super::bare;

/// The hours in words.
const HOURS: &[&str] = &[
    "twelve", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten",
    "eleven",
];

/// `sentence` with each clock position as compass words; unchanged (and not copied) when it
/// says none.
pub fn plain(sentence: &str) -> Cow<'_, str> {
    super::rewrite_spans(sentence, |tokens, i| {
        position_at(tokens, i).map(|(words, end)| (words.to_string(), end))
    })
}

/// The clock position starting at token `i`: its compass words and the token after it.
fn position_at(tokens: &[&str], i: usize) -> Option<(&'static str, usize)> {
    let word = |k: usize| tokens.get(k).map(|t| bare(t)).unwrap_or_default();
    let hour = |k: usize| HOURS.iter().position(|h| *h == word(k));
    // In half hours from twelve: "half past ten" is 21.
    let (halves, end) = if word(i) == "half" && word(i + 1) == "past" {
        (hour(i + 2)? * 2 + 1, i + 3)
    } else if word(i) == "half" && !tokens[i].ends_with(',') {
        (hour(i + 1)? * 2 + 1, i + 2)
    } else {
        let h = hour(i)?;
        match word(i + 1).as_str() {
            "o'clock" | "oclock" | "o\u{2019}clock" => (h * 2, i + 2),
            "o" if word(i + 2) == "clock" => (h * 2, i + 3),
            "thirty" => (h * 2 + 1, i + 2),
            _ => return None,
        }
    };
    let words = match halves {
        0 => "north",
        3 => "north east",
        6 => "east",
        9 => "south east",
        12 => "south",
        15 => "south west",
        18 => "west",
        21 => "north west",
        _ => return None,
    };
    Some((words, end))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clock_positions_are_compass_words() {
        for (s, want) in [
            (
                "From the centre head out towards half past ten on the clock",
                "From the centre head out towards north west on the clock",
            ),
            ("Twelve o'clock, up against the wall.", "north, up against the wall."),
            ("Three o'clock on the wall.", "east on the wall."),
            ("six o clock position", "south position"),
            ("toward one thirty, into the corner", "toward north east, into the corner"),
            ("half four, the corner", "south east, the corner"),
        ] {
            assert_eq!(plain(s), want, "{s}");
        }
    }

    #[test]
    fn other_times_and_halves_stay() {
        for s in [
            "two o'clock",
            "go halfway along the north wall",
            "half, the north wall",
            "one of the corners",
            "the north wall at ten",
        ] {
            assert!(matches!(plain(s), Cow::Borrowed(_)), "{s}: {}", plain(s));
        }
    }
}
