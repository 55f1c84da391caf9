//! A place chosen from several by a comparison: "of the middle of the east wall and the middle
//! of the west wall, the one closer to the NE corner", "the end of the north wall that is
//! farther from the west wall", "of all the wall middles, the one furthest west", "the lowest
//! of the wall midpoints". The stage reads every place word it is given and lands among them;
//! the choice is made here instead: the candidates (the places listed, or a set: the corners,
//! the wall middles, the ends of a wall) are scored by the comparison (nearest to or farthest
//! from a place said by direction, or furthest in a direction), and the one best place becomes
//! the sentence. A tie, a reference with no direction ("closest to the door") or no candidates
//! leaves the sentence as it is, to be asked about.

use std::borrow::Cow;

use super::directions::{compass, is_wall_noun, runs, Run};
use super::{bare, ends_clause, punctuation, PREFIX};

/// Comparisons by distance to a reference: the word and whether nearer is better.
const BY_DISTANCE: &[(&str, bool)] = &[
    ("closer", true),
    ("closest", true),
    ("nearer", true),
    ("nearest", true),
    ("farther", false),
    ("farthest", false),
    ("further", false),
    ("furthest", false),
];
/// Comparisons by a direction said in the word itself.
const BY_DIRECTION: &[(&str, &str)] = &[
    ("highest", "north"),
    ("higher", "north"),
    ("topmost", "north"),
    ("uppermost", "north"),
    ("northernmost", "north"),
    ("lowest", "south"),
    ("bottommost", "south"),
    ("lowermost", "south"),
    ("southernmost", "south"),
    ("leftmost", "west"),
    ("westernmost", "west"),
    ("rightmost", "east"),
    ("easternmost", "east"),
];
/// Words before a direction that make it a comparison ("the one furthest west", "most
/// easterly").
const MOST: &[&str] = &["furthest", "farthest", "most", "further", "farther"];
/// Nouns of the wall middles as a set or one of them.
const MIDDLES: &[&str] =
    &["middle", "middles", "midpoint", "midpoints", "centre", "centres", "center", "centers"];

/// A place: `[north, east]` in units of k.
type Point = [i8; 2];

/// A comparison: by distance to a point (nearer is better, or farther), or along a direction.
enum Comparison {
    Distance {
        to: Point,
        nearer: bool,
        reference: (usize, usize),
    },
    /// Furthest along each of these directions ("furthest south and furthest east").
    Direction(Vec<&'static str>),
}

/// `sentence` as the one place its comparison chooses; unchanged (and not copied) when it
/// makes no such choice.
pub fn plain(sentence: &str) -> Cow<'_, str> {
    let tokens: Vec<&str> = sentence.split_whitespace().collect();
    let start = usize::from(tokens.first() == Some(&PREFIX));
    let words: Vec<String> = tokens[start..].iter().map(|t| bare(t)).collect();
    let Some(comparison) = comparison(&tokens[start..], &words) else {
        return Cow::Borrowed(sentence);
    };
    let candidates = candidates(&words, &comparison);
    match best(&candidates, &comparison) {
        Some(place) => {
            let prefix = if start == 1 { "Agent, " } else { "" };
            let tail = tokens.last().map_or(String::new(), |t| punctuation(t));
            Cow::Owned(format!("{prefix}{}{tail}", name(place)))
        }
        None => Cow::Borrowed(sentence),
    }
}

/// The comparison `words` make, with the reference's extent for one by distance.
fn comparison(tokens: &[&str], words: &[String]) -> Option<Comparison> {
    let mut directions: Vec<&'static str> = Vec::new();
    for (i, w) in words.iter().enumerate() {
        if let Some((_, d)) = BY_DIRECTION.iter().find(|(b, _)| b == w) {
            directions.push(d);
            continue;
        }
        let next_direction = words.get(i + 1).map(|n| compass(n)).unwrap_or_default();
        if MOST.contains(&w.as_str()) && next_direction.len() == 1 {
            directions.push(next_direction[0]);
            continue;
        }
        if let Some((_, nearer)) = BY_DISTANCE.iter().find(|(b, _)| b == w) {
            let from = (i + 1..words.len())
                .find(|&k| !matches!(words[k].as_str(), "to" | "from" | "away" | "the" | "of"))?;
            let end = (from..tokens.len())
                .find(|&k| ends_clause(tokens[k]))
                .map_or(words.len(), |k| k + 1);
            let to = point(&words[from..end])?;
            return Some(Comparison::Distance { to, nearer: *nearer, reference: (from, end) });
        }
    }
    (!directions.is_empty()).then_some(Comparison::Direction(directions))
}

/// The point a place said by direction is at: a corner for two axes, a wall's middle for one.
fn point(words: &[String]) -> Option<Point> {
    let points: Vec<&str> = words.iter().flat_map(|w| compass(w)).collect();
    let mut at = [0i8; 2];
    for p in &points {
        let (axis, sign) = axis_of(p);
        if at[axis] != 0 && at[axis] != sign {
            return None;
        }
        at[axis] = sign;
    }
    (at != [0, 0]).then_some(at)
}

/// The middle of the wall at compass point `p`.
fn wall_point(p: &str) -> Point {
    let (axis, sign) = axis_of(p);
    let mut at = [0; 2];
    at[axis] = sign;
    at
}

/// A compass point's axis (0 north-south, 1 east-west) and sign.
fn axis_of(point: &str) -> (usize, i8) {
    match point {
        "north" => (0, 1),
        "south" => (0, -1),
        "east" => (1, 1),
        _ => (1, -1),
    }
}

const CORNERS: [Point; 4] = [[1, 1], [1, -1], [-1, 1], [-1, -1]];
const WALL_MIDDLES: [Point; 4] = [[1, 0], [-1, 0], [0, 1], [0, -1]];

/// The places the comparison chooses among: the ends of a wall said ("the end of the north
/// wall"), the places listed, else the set the goal's noun names (corners or wall middles),
/// narrowed by directions said before the noun ("the two south corners"). Never the
/// reference itself.
fn candidates(words: &[String], comparison: &Comparison) -> Vec<Point> {
    let outside = |k: usize| match comparison {
        Comparison::Distance { reference: (a, b), .. } => !(*a..*b).contains(&k),
        Comparison::Direction(_) => true,
    };
    let said: Vec<Run> = runs(words, |k| if outside(k) { compass(&words[k]) } else { Vec::new() });
    let mut found = ends_of_a_wall(words, &said)
        .or_else(|| listed(words, &said))
        .or_else(|| a_set(words, &said, &outside))
        .unwrap_or_default();
    if let Comparison::Distance { to, .. } = comparison {
        found.retain(|p| p != to);
    }
    found
}

/// "the end(s) of the north wall": its two corners.
fn ends_of_a_wall(words: &[String], said: &[Run]) -> Option<Vec<Point>> {
    let end = words.iter().position(|w| w == "end" || w == "ends")?;
    let wall = said.iter().find(|r| {
        r.first > end && r.points.len() == 1 && r.noun.as_deref().is_some_and(is_wall_noun)
    })?;
    let side = wall_point(wall.points[0]);
    Some(CORNERS.iter().copied().filter(|c| on(c, side)).collect())
}

/// Whether corner `c` is on the wall whose middle is `side`.
fn on(c: &Point, side: Point) -> bool {
    (0..2).all(|a| side[a] == 0 || c[a] == side[a])
}

/// Two or more places listed outside the reference, each a corner (two axes) or a wall's
/// middle (one axis, with a middle's noun in the sentence).
fn listed(words: &[String], said: &[Run]) -> Option<Vec<Point>> {
    let middles = words.iter().any(|w| MIDDLES.contains(&w.as_str()) || is_wall_noun(w));
    let places: Vec<Point> = said
        .iter()
        .filter(|r| r.points.len() == 2 || middles)
        .filter_map(|r| point(&r.points.iter().map(|p| p.to_string()).collect::<Vec<_>>()))
        .collect();
    let corners = places.iter().filter(|p| p[0] != 0 && p[1] != 0).count();
    // All of one kind: "the NE and SE corners" or "the east and west wall midpoints".
    (places.len() >= 2 && (corners == 0 || corners == places.len())).then_some(places)
}

/// The set the goal's noun names: the corners or the wall middles, narrowed by a direction
/// said just before the noun ("the two south corners").
fn a_set(words: &[String], said: &[Run], outside: &dyn Fn(usize) -> bool) -> Option<Vec<Point>> {
    let noun = (0..words.len()).find(|&k| {
        outside(k) && (words[k].starts_with("corner") || MIDDLES.contains(&words[k].as_str()))
    })?;
    let set: &[Point] = if words[noun].starts_with("corner") { &CORNERS } else { &WALL_MIDDLES };
    let narrowed = said.iter().find(|r| r.last + 3 >= noun && r.last < noun && r.points.len() == 1);
    Some(match narrowed {
        Some(r) => {
            let side = wall_point(r.points[0]);
            set.iter().copied().filter(|c| on(c, side)).collect()
        }
        None => set.to_vec(),
    })
}

/// The one best of `candidates`; `None` on a tie or with fewer than two.
fn best(candidates: &[Point], comparison: &Comparison) -> Option<Point> {
    if candidates.len() < 2 {
        return None;
    }
    let score = |p: &Point| -> i32 {
        match comparison {
            Comparison::Distance { to, nearer, .. } => {
                let d: i32 = (0..2).map(|a| i32::from(p[a] - to[a]).pow(2)).sum();
                if *nearer {
                    -d
                } else {
                    d
                }
            }
            Comparison::Direction(ds) => ds
                .iter()
                .map(|d| {
                    let (axis, sign) = axis_of(d);
                    i32::from(p[axis] * sign)
                })
                .sum(),
        }
    };
    let top = candidates.iter().map(score).max()?;
    let mut bests = candidates.iter().filter(|p| score(p) == top);
    let one = *bests.next()?;
    bests.next().is_none().then_some(one)
}

/// A point in the catalogue's words.
fn name(p: Point) -> String {
    let ns = match p[0] {
        1 => Some("north"),
        -1 => Some("south"),
        _ => None,
    };
    let ew = match p[1] {
        1 => Some("east"),
        -1 => Some("west"),
        _ => None,
    };
    match (ns, ew) {
        (Some(n), Some(e)) => format!("the {n} {e} corner"),
        (Some(side), None) | (None, Some(side)) => format!("the middle of the {side} wall"),
        (None, None) => "the centre".into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_place_chosen_is_read() {
        for (s, want) in [
            (
                "Of the middle of the east wall and the middle of the west wall, the one closer to the north-east corner.",
                "the middle of the east wall.",
            ),
            ("Of the east and west wall midpoints, the one nearer the south-west corner.", "the middle of the west wall."),
            ("Go to the end of the north wall that is farther from the west wall.", "the north east corner."),
            ("Of all the wall middles, the one that's furthest west.", "the middle of the west wall."),
            ("The lowest of the wall midpoints.", "the middle of the south wall."),
            ("Of all the wall midpoints, the one highest up.", "the middle of the north wall."),
            ("Agent, of the two south corners, the one nearest the east wall", "Agent, the south east corner"),
            ("whichever corner is farthest from the north-east corner", "the south west corner"),
            (
                "docking in the corner that lies furthest south and furthest east, please",
                "the south east corner",
            ),
        ] {
            assert_eq!(plain(s), want, "{s}");
        }
    }

    #[test]
    fn no_one_choice_stays() {
        for s in [
            "go to the nearest corner",
            "the corner closest to the door",
            "the corner nearest the north wall",
            "the corner furthest west",
            "the north-east corner, the one closest to the door",
            "go to the lower left corner",
            "the NE corner",
        ] {
            assert!(matches!(plain(s), Cow::Borrowed(_)), "{s}: {}", plain(s));
        }
    }
}
