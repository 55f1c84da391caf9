//! A place said from where the robot faces: "turn your back on the south wall and go to the
//! middle of the wall you're facing" (the north wall's middle), "face the south wall and go
//! to the corner on your left" (the south-east corner), "face north, then turn right and drive
//! to the middle of the wall ahead" (the east wall's). The way faced is set ("face the X wall",
//! "face X", "your back to / on the X wall": the way across from it), turned ("turn left /
//! right / around"), and the goal read against it: the wall ahead or its middle, or the corner
//! on that wall to the left or right. The stage would read the walls named as places; the
//! goal becomes the place instead. Only with both a way faced and a goal said from it.

use std::borrow::Cow;

use super::directions::{compass, opposite_point};
use super::{bare, punctuation, PREFIX};

/// Phrases that say the goal is the wall faced.
const AHEAD: &[&[&str]] = &[
    &["you're", "facing"],
    &["you", "are", "facing"],
    &["you're", "now", "facing"],
    &["you", "face"],
    &["ahead"],
    &["in", "front", "of", "you"],
    &["far", "wall"],
    &["opposite", "you"],
];
/// Words that make the goal the wall's middle.
const MIDDLE: &[&str] = &["middle", "midpoint", "centre", "center", "halfway"];

/// `sentence` as the place it says from where the robot faces; unchanged (and not copied)
/// when it says none.
pub fn plain(sentence: &str) -> Cow<'_, str> {
    let tokens: Vec<&str> = sentence.split_whitespace().collect();
    let start = usize::from(tokens.first() == Some(&PREFIX));
    let words: Vec<String> = tokens[start..].iter().map(|t| bare(t)).collect();
    let Some((faced, after)) = faced(&words) else { return Cow::Borrowed(sentence) };
    let faced = turned(&words[after..], faced);
    let Some(place) = goal(&words[after..], faced) else { return Cow::Borrowed(sentence) };
    let prefix = if start == 1 { "Agent, " } else { "" };
    let tail = tokens.last().map_or(String::new(), |t| punctuation(t));
    Cow::Owned(format!("{prefix}{place}{tail}"))
}

/// The compass point faced first and the word after where it is said: "face (the) X (wall)",
/// "facing X", "(turn) your back (on / to) (the) X (wall)".
fn faced(words: &[String]) -> Option<(&'static str, usize)> {
    for i in 0..words.len() {
        let (back, from) = match words[i].as_str() {
            "face" | "facing" => (false, i + 1),
            "back" if i > 0 && words[i - 1] == "your" => (true, i + 1),
            _ => continue,
        };
        let k = (from..words.len().min(from + 3))
            .find(|&k| !matches!(words[k].as_str(), "on" | "to" | "the" | "towards" | "toward"))?;
        if let [point] = compass(&words[k])[..] {
            let point = if back { opposite_point(point) } else { point };
            return Some((point, k + 1));
        }
    }
    None
}

/// The way faced after the turns said ("then turn right", "turn around").
fn turned(words: &[String], mut faced: &'static str) -> &'static str {
    const ROUND: [&str; 4] = ["north", "east", "south", "west"];
    for i in 0..words.len() {
        if !matches!(words[i].as_str(), "turn" | "turning" | "turns") {
            continue;
        }
        let at = ROUND.iter().position(|p| *p == faced).unwrap_or(0);
        faced = match words.get(i + 1).map(String::as_str) {
            Some("right") => ROUND[(at + 1) % 4],
            Some("left") => ROUND[(at + 3) % 4],
            Some("around" | "round") => ROUND[(at + 2) % 4],
            _ => faced,
        };
    }
    faced
}

/// The goal `words` say from facing `faced`: the corner on your left / right (of the wall
/// ahead), or the wall ahead (its middle).
fn goal(words: &[String], faced: &'static str) -> Option<String> {
    let side = (0..words.len()).find_map(|i| {
        let w = words[i].as_str();
        let hand = |h: &str| match h {
            "left" | "left-hand" => Some(false),
            "right" | "right-hand" => Some(true),
            _ => None,
        };
        let your = i > 0 && matches!(words[i - 1].as_str(), "your" | "the");
        let near = &words[i.saturating_sub(4)..words.len().min(i + 3)];
        let corner = near.iter().any(|n| n.starts_with("corner") || n == "one");
        hand(w).filter(|_| your && corner)
    });
    if let Some(right) = side {
        // Facing north, the left is west: a quarter turn anticlockwise.
        let ew_or_ns = match (faced, right) {
            ("north", false) | ("south", true) => "west",
            ("north", true) | ("south", false) => "east",
            ("east", false) | ("west", true) => "north",
            _ => "south",
        };
        let (ns, ew) =
            if matches!(faced, "north" | "south") { (faced, ew_or_ns) } else { (ew_or_ns, faced) };
        return Some(format!("the {ns} {ew} corner"));
    }
    let ws: Vec<&str> = words.iter().map(String::as_str).collect();
    let ahead = (0..ws.len()).any(|i| super::phrase_at(&ws, i, AHEAD).is_some());
    if !ahead {
        return None;
    }
    let middle = words.iter().any(|w| MIDDLE.contains(&w.as_str()));
    Some(if middle {
        format!("the middle of the {faced} wall")
    } else {
        format!("the {faced} wall")
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_place_from_where_the_robot_faces_is_read() {
        for (s, want) in [
            ("Turn your back on the south wall, walk to the far wall, and take the corner on your left.", "the north west corner."),
            ("Face the east wall, then go to the corner on your left.", "the north east corner."),
            ("Turn your back on the north wall and go to the right-hand corner in front of you.", "the south west corner."),
            ("Face the south wall and go to the corner on your left.", "the south east corner."),
            ("Turn your back on the south wall and go straight to the middle of the wall you're facing.", "the middle of the north wall."),
            ("Put your back to the north wall and drive to the middle of the wall ahead.", "the middle of the south wall."),
            ("Face north, then turn right and drive to the middle of the wall you're now facing.", "the middle of the east wall."),
            ("Face north and turn left, then go to the middle of the wall ahead of you.", "the middle of the west wall."),
            ("With your back to the east wall, go to the middle of the wall you face.", "the middle of the west wall."),
        ] {
            assert_eq!(plain(s), want, "{s}");
        }
    }

    #[test]
    fn no_goal_from_the_way_faced_stays() {
        for s in [
            "stop at the middle of the west wall, facing west",
            "face north",
            "go to the corner on your left",
            "the north wall, straight ahead",
            "park facing the east wall",
        ] {
            assert!(matches!(plain(s), Cow::Borrowed(_)), "{s}: {}", plain(s));
        }
    }
}
