//! The arena's direction words and their opposites, for the readers that rewrite a place said
//! through another one ("the corner opposite the south-west one" is the north-east corner).

use crate::spelling::is_or_slip_of;

/// Each direction word with its opposite (either way round).
const OPPOSITES: &[(&str, &str)] = &[
    ("north", "south"),
    ("east", "west"),
    ("northern", "southern"),
    ("eastern", "western"),
    ("northeast", "southwest"),
    ("northwest", "southeast"),
    ("top", "bottom"),
    ("upper", "lower"),
    ("left", "right"),
    ("topmost", "bottommost"),
    ("uppermost", "lowermost"),
    ("leftmost", "rightmost"),
    ("northernmost", "southernmost"),
    ("easternmost", "westernmost"),
    ("ne", "sw"),
    ("nw", "se"),
    ("n", "s"),
    ("e", "w"),
];

/// The words for a wall's middle.
pub const MIDDLES: &[&str] = &["middle", "midpoint", "centre", "center"];

/// The nouns of the arena's places.
pub const NOUNS: &[&str] = &["corner", "wall", "edge", "side"];

/// Whether a word (lowercase) is a wall's noun, one or several ("wall", "edges").
pub fn is_wall_noun(word: &str) -> bool {
    matches!(word, "wall" | "walls" | "edge" | "edges" | "side" | "sides")
}

/// Whether the first corner-or-wall word of `words` (lowercase) is a corner: "between the two
/// south corners" names a corner pair, "the corner between the north and west walls" walls.
pub fn corner_before_wall(words: &[String]) -> bool {
    const CORNERS: &[&str] = &["corner", "corners"];
    let first = words.iter().find(|w| CORNERS.contains(&w.as_str()) || is_wall_noun(w));
    first.is_some_and(|w| CORNERS.contains(&w.as_str()))
}

/// Words before "left" that make it "remaining" ("nowhere left to go", "what's left").
const LEFT_OVER: &[&str] =
    &["nowhere", "nothing", "what's", "whats", "anything", "one", "is", "that's", "are"];

/// Whether word `at` of `words` (lowercase) is a "left" that means "remaining" ("what's
/// left", "the one left"), not "west" ("the one left of the NE corner" is west of it).
pub fn is_left_over(words: &[String], at: usize) -> bool {
    let of_follows = words.get(at + 1).is_some_and(|w| w == "of");
    let before = at.checked_sub(1).map(|b| words[b].as_str());
    // "the last corner left" at the end; "the corner left of ..." is west of it.
    let last_noun = at + 1 == words.len() && matches!(before, Some("corner" | "spot" | "place"));
    words[at] == "left"
        && (before.is_some_and(|b| LEFT_OVER.contains(&b)) || last_noun)
        && !of_follows
}

/// A run of direction words ("top left", "the right-hand bottom"): its compass points, its
/// first and last word, and the place noun within two words after it ("the north side").
pub struct Run {
    pub points: Vec<&'static str>,
    pub first: usize,
    pub last: usize,
    pub noun: Option<String>,
}

/// The runs of direction words in `words` (lowercase): consecutive words join while they name
/// distinct axes. `points_of(k)` is what word `k` names; [`compass_at`] unless a reader reads
/// more ("up" after a relation).
pub fn runs(words: &[String], points_of: impl Fn(usize) -> Vec<&'static str>) -> Vec<Run> {
    let mut found: Vec<Run> = Vec::new();
    for at in 0..words.len() {
        let points = points_of(at);
        let Some(&point) = points.first() else { continue };
        match found.last_mut() {
            Some(r) if r.last + 1 == at && !r.points.iter().any(|p| same_axis(p, point)) => {
                r.points.extend(points);
                r.last = at;
            }
            _ => found.push(Run { points, first: at, last: at, noun: None }),
        }
    }
    for r in &mut found {
        r.noun = words[r.last + 1..].iter().take(2).find(|w| NOUNS.contains(&w.as_str())).cloned();
    }
    found
}

/// The compass points word `at` of `words` names, a "left" that means "remaining" none.
pub fn compass_at(words: &[String], at: usize) -> Vec<&'static str> {
    if is_left_over(words, at) {
        Vec::new()
    } else {
        compass(&words[at])
    }
}

/// Words that name part of a place without a direction.
const PARTS: &[&str] =
    &["corner", "corners", "wall", "walls", "edge", "edges", "side", "sides", "middle", "centre"];

/// The direction word `word` is (one slip forgiven in long words), as the list spells it.
fn direction(word: &str) -> Option<(&'static str, &'static str)> {
    OPPOSITES.iter().find_map(|&(a, b)| {
        if is_or_slip_of(word, a) {
            Some((a, b))
        } else if is_or_slip_of(word, b) {
            Some((b, a))
        } else {
            None
        }
    })
}

/// The opposite of a direction word, a hyphenated one part by part ("south-west" ->
/// "north-east", "left-hand" -> "right-hand"); `None` when no part is a direction.
pub fn opposite(word: &str) -> Option<String> {
    let parts: Vec<&str> = word.split('-').collect();
    let mut any = false;
    let flipped: Vec<String> = parts
        .iter()
        .map(|p| match direction(&p.to_lowercase()) {
            Some((_, o)) => {
                any = true;
                o.to_string()
            }
            None => p.to_string(),
        })
        .collect();
    any.then(|| flipped.join("-"))
}

/// How many axes a direction word names: "north-east" and "NE" two, "north" one, else none.
pub fn axes(word: &str) -> usize {
    compass(word).len()
}

/// Whether a word says where: a direction, a place's noun or part, or a number.
pub fn is_place_word(word: &str) -> bool {
    let lower = word.to_lowercase();
    axes(&lower) > 0
        || PARTS.iter().any(|p| is_or_slip_of(&lower, p))
        || lower.chars().any(|c| c.is_ascii_digit())
}

/// Whether a word (lowercase) is a place word as spelled: a direction or a place's part, no
/// slip forgiven ("power" is not "lower").
pub fn is_place_word_as_spelled(word: &str) -> bool {
    PARTS.contains(&word) || word.split('-').any(|p| COMPASS.iter().any(|(w, _)| *w == p))
}

/// The compass point across from `point` ("north" -> "south").
pub fn opposite_point(point: &str) -> &'static str {
    match point {
        "north" => "south",
        "south" => "north",
        "east" => "west",
        _ => "east",
    }
}

/// Whether two compass points lie on one axis ("north" and "south" do).
pub fn same_axis(a: &str, b: &str) -> bool {
    let ns = |p: &str| matches!(p, "north" | "south");
    ns(a) == ns(b)
}

/// Each direction word's compass points.
const COMPASS: &[(&str, &[&str])] = &[
    ("north", &["north"]),
    ("northern", &["north"]),
    ("top", &["north"]),
    ("topmost", &["north"]),
    ("upper", &["north"]),
    ("uppermost", &["north"]),
    ("n", &["north"]),
    ("northernmost", &["north"]),
    ("southernmost", &["south"]),
    ("easternmost", &["east"]),
    ("westernmost", &["west"]),
    ("south", &["south"]),
    ("southern", &["south"]),
    ("bottom", &["south"]),
    ("bottommost", &["south"]),
    ("lower", &["south"]),
    ("lowermost", &["south"]),
    ("s", &["south"]),
    ("east", &["east"]),
    ("eastern", &["east"]),
    ("right", &["east"]),
    ("rightmost", &["east"]),
    ("e", &["east"]),
    ("west", &["west"]),
    ("western", &["west"]),
    ("left", &["west"]),
    ("leftmost", &["west"]),
    ("w", &["west"]),
    ("ne", &["north", "east"]),
    ("northeast", &["north", "east"]),
    ("nw", &["north", "west"]),
    ("northwest", &["north", "west"]),
    ("se", &["south", "east"]),
    ("southeast", &["south", "east"]),
    ("sw", &["south", "west"]),
    ("southwest", &["south", "west"]),
];

/// The compass points `word` names, part by part: "South-West" -> ["south", "west"], "NE" ->
/// ["north", "east"], "top" -> ["north"].
pub fn compass(word: &str) -> Vec<&'static str> {
    word.split('-')
        .filter_map(|p| direction(&p.to_lowercase()))
        .flat_map(|(d, _)| COMPASS.iter().find(|(w, _)| *w == d).map_or(&[][..], |(_, c)| *c))
        .copied()
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn opposites_flip_every_part() {
        assert_eq!(opposite("south-west").as_deref(), Some("north-east"));
        assert_eq!(opposite("NE").as_deref(), Some("sw"));
        assert_eq!(opposite("left-hand").as_deref(), Some("right-hand"));
        assert_eq!(opposite("bottom").as_deref(), Some("top"));
        assert_eq!(opposite("souht").as_deref(), Some("north"), "one slip in a long word");
        assert_eq!(opposite("corner"), None);
    }

    #[test]
    fn axes_and_place_words() {
        assert_eq!(axes("north-east"), 2);
        assert_eq!(axes("NW"), 2);
        assert_eq!(axes("north"), 1);
        assert_eq!(axes("the"), 0);
        assert!(is_place_word("Corner"));
        assert!(is_place_word("1.1,1.1"));
        assert!(!is_place_word("wait"));
        assert_eq!(compass("South-West"), ["south", "west"]);
        assert_eq!(compass("NE"), ["north", "east"]);
        assert_eq!(compass("bottom"), ["south"]);
        assert!(compass("corner").is_empty());
    }
}
