//! A goal said as a drive along a wall: "from the NE corner, go down the right-hand wall and
//! stop halfway" is the middle of the east wall, "from the middle of the south wall, go left
//! along it until you hit the corner" the south-west corner, "go the full length of the top
//! wall from the NE corner" the north-west one. The stage reads the start's place words and
//! the travel's direction as places; the drive is put as where it ends instead: the wall's
//! middle when it stops halfway, else the corner at its end, in the direction of travel (or
//! away from the corner it starts at). A corner said outright ("along the north wall to the
//! NE corner") leaves the sentence as it is.

use std::borrow::Cow;

use super::directions::{compass, compass_at, is_wall_noun, opposite_point, runs, same_axis};
use super::{bare, punctuation, PREFIX};

/// Words that say the drive follows a wall.
const ALONG: &[&str] = &["along", "follow", "following", "followed", "length", "hug", "hugging"];
/// Words that say the drive stops at the wall's middle.
const HALF: &[&str] = &["halfway", "half", "midpoint", "middle", "midway", "centre", "center"];
/// Words that say the drive goes on to the wall's end.
const END: &[&str] =
    &["corner", "end", "ends", "nowhere", "far", "full", "whole", "hit", "stops", "out"];
/// Words before a middle that the drive goes on past ("past its middle").
const PAST: &[&str] = &["past", "beyond", "through", "passing"];
/// Words that say where the drive starts ("start at the SW corner", "from the NE corner").
const START: &[&str] = &["from", "start", "starting", "begin", "beginning", "leave", "leaving"];
/// Travel words that are directions only here.
const MOTION: &[(&str, &str)] = &[
    ("up", "north"),
    ("upwards", "north"),
    ("down", "south"),
    ("downwards", "south"),
    ("leftwards", "west"),
    ("rightwards", "east"),
    ("eastward", "east"),
    ("eastwards", "east"),
    ("westward", "west"),
    ("westwards", "west"),
    ("northward", "north"),
    ("northwards", "north"),
    ("southward", "south"),
    ("southwards", "south"),
];

/// `sentence` as where its drive along a wall ends; unchanged (and not copied) when it says
/// no such drive.
pub fn plain(sentence: &str) -> Cow<'_, str> {
    let tokens: Vec<&str> = sentence.split_whitespace().collect();
    let start = usize::from(tokens.first() == Some(&PREFIX));
    let words: Vec<String> = tokens[start..].iter().map(|t| bare(t)).collect();
    match from_centre(&words).or_else(|| all_the_way(&words)).or_else(|| drive_end(&words)) {
        Some(place) => {
            let tail = tokens.last().map_or(String::new(), |t| punctuation(t));
            let prefix = if start == 1 { "Agent, " } else { "" };
            Cow::Owned(format!("{prefix}{place}{tail}"))
        }
        None => Cow::Borrowed(sentence),
    }
}

/// A run of direction words ([`runs`]): its compass points, where it starts and ends, and
/// whether a wall noun follows it ("the right-hand wall", "the north side").
struct Group {
    points: Vec<&'static str>,
    at: usize,
    wall: bool,
}

fn groups(words: &[String]) -> Vec<Group> {
    runs(words, |k| compass_at(words, k))
        .into_iter()
        .map(|r| Group {
            wall: r.noun.as_deref().is_some_and(is_wall_noun),
            points: r.points,
            at: r.first,
        })
        .collect()
}

/// Where the drive in `words` ends, in the catalogue's words.
fn drive_end(words: &[String]) -> Option<String> {
    let along = words
        .iter()
        .position(|w| ALONG.contains(&w.as_str()))
        .or_else(|| down_the_wall(words))
        .or_else(|| from_a_middle(words))?;
    let groups = groups(words);
    let started =
        |at: usize| words[at.saturating_sub(3)..at].iter().any(|w| START.contains(&w.as_str()));
    let is_start = |g: &Group| started(g.at);
    // The wall driven along: the first wall said after the travel word, else (for "along
    // it") the last wall said before it.
    let wall =
        groups.iter().find(|g| g.at > along && g.wall && g.points.len() == 1).or_else(|| {
            refers_back(words, along)
                .then(|| {
                    groups.iter().rev().find(|g| g.at < along && g.wall && g.points.len() == 1)
                })
                .flatten()
        })?;
    let side = wall.points[0];
    // A corner that is not where the drive starts is a goal said outright.
    let starts_from_it = words
        .windows(2)
        .any(|p| p[0] == "from" && matches!(p[1].as_str(), "it" | "there" | "here"));
    // From the word before the travel word: "the full length of ...".
    let first = along.saturating_sub(1);
    let after = &words[first..];
    // "from its midpoint" is where the drive starts, not where it stops; a drive that stops
    // halfway does so whatever corner it heads for ("stop halfway to the SE corner").
    let passed =
        |k: usize| after[k.saturating_sub(2)..k].iter().any(|w| PAST.contains(&w.as_str()));
    let stops_half = (0..after.len())
        .any(|k| HALF.contains(&after[k].as_str()) && !started(first + k) && !passed(k));
    if stops_half {
        return Some(format!("the middle of the {side} wall"));
    }
    let corners: Vec<&Group> = groups.iter().filter(|g| g.points.len() == 2).collect();
    if corners.iter().any(|g| !is_start(g) && !starts_from_it) || corners.len() > 1 {
        return None;
    }
    if !after.iter().any(|w| END.contains(&w.as_str())) {
        return None;
    }
    let mut heading: Vec<&str> = groups
        .iter()
        .filter(|g| !g.wall && g.points.len() == 1 && !is_start(g) && !same_axis(g.points[0], side))
        .map(|g| g.points[0])
        .chain(words.iter().filter_map(|w| MOTION.iter().find(|(m, _)| m == w).map(|(_, p)| *p)))
        .filter(|p| !same_axis(p, side))
        .collect();
    heading.sort_unstable();
    heading.dedup();
    let towards = match (heading.as_slice(), corners.first()) {
        ([d], _) => *d,
        ([], Some(c)) => opposite_point(c.points.iter().copied().find(|p| !same_axis(p, side))?),
        _ => return None,
    };
    let (ns, ew) = if same_axis(side, "north") { (side, towards) } else { (towards, side) };
    Some(format!("the {ns} {ew} corner"))
}

/// Words that name the arena's centre after "from (the)" or "from your" (where the robot
/// starts: "from your starting spot", "from where you start").
const CENTRE: &[&str] = &["centre", "center", "middle", "start", "starting"];
/// Words that say a drive from the centre goes on to a wall.
const TO_WALL: &[&str] = &["hit", "hits", "until", "till", "reach", "wall", "edge", "side"];

/// "From the centre, drive up until you hit the wall": the middle of the wall in the one
/// direction of travel. Not when a corner is said, or the centre is a wall's ("from the middle
/// of the north wall").
fn from_centre(words: &[String]) -> Option<String> {
    let from = words.windows(3).position(|w| {
        w[0] == "from"
            && (CENTRE.contains(&w[1].as_str())
                || matches!(w[1].as_str(), "the" | "your") && CENTRE.contains(&w[2].as_str())
                || w[1] == "where" && matches!(w[2].as_str(), "you" | "it"))
    })?;
    let centre = from + 1 + usize::from(matches!(words[from + 1].as_str(), "the" | "your"));
    let of_a_wall = words.get(centre + 1).is_some_and(|w| w == "of")
        && words[centre + 2..].iter().take(3).any(|w| !compass(w).is_empty());
    if of_a_wall || !words.iter().any(|w| TO_WALL.contains(&w.as_str())) {
        return None;
    }
    let groups = groups(words);
    if groups.iter().any(|g| g.points.len() > 1) {
        return None;
    }
    let mut heading: Vec<&str> = groups
        .iter()
        .map(|g| g.points[0])
        .chain(words.iter().filter_map(|w| MOTION.iter().find(|(m, _)| m == w).map(|(_, p)| *p)))
        .collect();
    heading.sort_unstable();
    heading.dedup();
    match heading.as_slice() {
        [side] => Some(format!("the middle of the {side} wall")),
        _ => None,
    }
}

/// "the right edge, all the way down": the corner at that end of the wall said.
fn all_the_way(words: &[String]) -> Option<String> {
    let at = words.windows(3).position(|w| w == ["all", "the", "way"])?;
    let groups = groups(words);
    let wall = groups.iter().rev().find(|g| g.at < at && g.wall && g.points.len() == 1)?;
    if groups.iter().any(|g| g.points.len() > 1) {
        return None;
    }
    let side = wall.points[0];
    let heading: Vec<&str> = words[at + 3..]
        .iter()
        .take(2)
        .filter_map(|w| {
            let motion = MOTION.iter().find(|(m, _)| m == w).map(|(_, p)| *p);
            motion.or_else(|| match compass(w).as_slice() {
                [p] => Some(*p),
                _ => None,
            })
        })
        .filter(|p| !same_axis(p, side))
        .collect();
    let [towards] = heading.as_slice() else { return None };
    let (ns, ew) = if same_axis(side, "north") { (side, *towards) } else { (*towards, side) };
    Some(format!("the {ns} {ew} corner"))
}

/// A start at a wall's middle ("from the middle of the east wall", "start at the centre of
/// the south wall"): the drive follows that wall.
fn from_a_middle(words: &[String]) -> Option<usize> {
    (0..words.len()).find(|&i| {
        let wall = (i + 1..words.len().min(i + 7)).find(|&k| is_wall_noun(&words[k]));
        // One that ends at a middle goes across, not along ("from the middle of the north
        // wall to the middle of the wall facing it").
        let across =
            wall.is_some_and(|w| words[w + 1..].iter().any(|x| HALF.contains(&x.as_str())));
        START.contains(&words[i].as_str())
            && words[i + 1..].iter().take(3).any(|w| HALF.contains(&w.as_str()))
            && wall.is_some()
            && !across
    })
}

/// "down / up (along) the ... wall": a drive along it.
fn down_the_wall(words: &[String]) -> Option<usize> {
    (0..words.len()).find(|&i| {
        matches!(words[i].as_str(), "down" | "up")
            && words[i + 1..].iter().take(4).any(|w| is_wall_noun(w))
            && words.get(i + 1).is_some_and(|w| w == "the")
    })
}

/// Whether the travel word at `along` is followed by a pronoun for a wall said before
/// ("along it", "follow that wall").
fn refers_back(words: &[String], along: usize) -> bool {
    words[along + 1..].iter().take(2).any(|w| matches!(w.as_str(), "it" | "that" | "this"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_drive_is_where_it_ends() {
        for (s, want) in [
            ("From the north-east corner, go down the right-hand wall and stop halfway.", "the middle of the east wall."),
            ("From the south-west corner, go right along the bottom wall and stop halfway.", "the middle of the south wall."),
            ("From the middle of the south wall, go left along it until you hit the corner.", "the south west corner."),
            ("Slide along the top wall to the right, keep going till there's nowhere left to go.", "the north east corner."),
            ("Think of the north-east corner, and go the full length of the top wall leftwards from it.", "the north west corner."),
            ("Agent, follow the north wall east from the NW corner and stop at the halfway point", "Agent, the middle of the north wall"),
            ("go the whole length of the west wall from the SW corner", "the north west corner"),
            ("follow the top wall left from its middle until you hit the corner", "the north west corner"),
            ("Drive straight up from the centre of the arena until you hit the wall.", "the middle of the north wall."),
            ("from the middle, head left till you reach the edge", "the middle of the west wall"),
            ("the right edge, all the way down", "the south east corner"),
            ("Run along the east wall southward, past its middle, until you hit the corner.", "the south east corner."),
            ("drive down the screen from your starting spot until you hit the wall", "the middle of the south wall"),
            ("go up the screen from where you start and stop at the wall", "the middle of the north wall"),
            ("Start at the south-west corner and go east along the south wall until it ends.", "the south east corner."),
            ("Start at the north-east corner, go south along the east wall, and stop halfway to the south-east corner.", "the middle of the east wall."),
            ("Drive from the middle of the east wall toward the south until you hit the corner.", "the south east corner."),
            ("From the middle of the south wall drive west to the end of the wall.", "the south west corner."),
            ("Start in the south-east corner, drive straight up along the east wall, and stop where it ends.", "the north east corner."),
        ] {
            assert_eq!(plain(s), want, "{s}");
        }
    }

    #[test]
    fn no_drive_stays() {
        for s in [
            "head along the north wall to the NE corner",
            "go to the middle of the east wall",
            "along the north wall",
            "follow the east wall",
            "the corner next to the NW one along the north wall",
            "from the centre go up and left until you hit the corner",
            "from the middle of the north wall, go down until you hit the wall",
            "from the centre go up to the NE corner",
            "from the centre, drive up",
            "go all the way to the north wall",
            "the north wall, all the way",
            "from the middle of the north wall, go to the south wall",
            "from the middle of the north wall go to the NE corner",
            "cross straight over from the middle of the north wall to the middle of the wall facing it",
        ] {
            assert!(matches!(plain(s), Cow::Borrowed(_)), "{s}: {}", plain(s));
        }
    }
}
