//! Goals stated outright, read before any sentence reaches the encoder:
//!
//! ```text
//! go to 0.5, -0.3        coordinates: north, east in metres, as the map shows them
//! move 0.5 m north       from where the robot is (north / south / east / west,
//! go 30 cm left          up / down / right / left; m, cm or mm, metres when no unit)
//! come back              to where its current task started
//! go to robot 2          next to robot 2, a safe distance short of it
//! follow robot 2         a goal that moves with robot 2, held that distance behind it
//! ```
//!
//! A sentence with a number in it that is none of these is refused: a number the encoder
//! cannot read would otherwise be averaged into some place nobody said.

use std::fmt;

/// What the operator stated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StatedGoal {
    /// A point, `[north, east]` metres.
    At([f64; 2]),
    /// An offset from the robot's position, `[north, east]` metres.
    Offset([f64; 2]),
    /// Where the robot's current task started.
    Back,
    /// Next to robot `n` (1-based, as the table numbers robots).
    ToRobot(usize),
    /// Behind robot `n`, wherever it goes.
    Follow(usize),
}

impl fmt::Display for StatedGoal {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::At(g) => write!(f, "({:+.2} N, {:+.2} E)", g[0], g[1]),
            Self::Offset(d) => write!(f, "{}", describe_offset(*d)),
            Self::Back => write!(f, "back to where its task started"),
            Self::ToRobot(n) => write!(f, "next to robot {n}"),
            Self::Follow(n) => write!(f, "following robot {n}"),
        }
    }
}

/// "0.50 m north", "0.30 m west", "0.20 m north and 0.10 m east".
fn describe_offset(d: [f64; 2]) -> String {
    let axis = |v: f64, pos: &str, neg: &str| {
        (v.abs() > 1e-9).then(|| format!("{:.2} m {}", v.abs(), if v > 0.0 { pos } else { neg }))
    };
    let parts: Vec<String> =
        [axis(d[0], "north", "south"), axis(d[1], "east", "west")].into_iter().flatten().collect();
    if parts.is_empty() {
        return "where it is".into();
    }
    parts.join(" and ")
}

/// A sentence with numbers in it that is not a stated goal.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "\"{0}\" has a number murmur cannot read as a goal; say it as one of: {FORMS} (type `places` for the rest)"
)]
pub struct UnreadableGoal(pub String);

/// The stated forms, as the refusal and the help list them.
pub const FORMS: &str = "\"go to 0.5, -0.3\" (north, east in metres), \"move 0.5 m north\", \
                         \"go 30 cm left\", \"come back\", \"go to robot 2\", \"follow robot 2\"";

/// Words that may lead a stated goal and mean nothing more ("please go over to").
const LEAD: [&str; 17] = [
    "please",
    "go",
    "goto",
    "move",
    "drive",
    "head",
    "navigate",
    "roll",
    "come",
    "get",
    "over",
    "to",
    "the",
    "point",
    "position",
    "coordinates",
    "coordinate",
];

/// The stated goal in `instruction`, `None` when it states none (it goes to the encoder), or
/// an error when it holds a number in no stated form.
pub fn parse(instruction: &str) -> Result<Option<StatedGoal>, UnreadableGoal> {
    let lower = instruction.to_ascii_lowercase();
    let words = tokens(&lower);
    let rest = lead_stripped(&words);
    if let Some(goal) = back(&words).or_else(|| robot_goal(&words)).or_else(|| point(rest)) {
        return Ok(Some(goal));
    }
    if let Some(goal) = offset(rest) {
        return Ok(Some(goal));
    }
    if instruction.chars().any(|c| c.is_ascii_digit()) {
        return Err(UnreadableGoal(instruction.trim().to_string()));
    }
    Ok(None)
}

/// Words, with `,` `(` `)` as words of their own and the end's `.` `!` dropped.
fn tokens(lower: &str) -> Vec<String> {
    let spaced = lower.trim().trim_end_matches(['.', '!']).replace(',', " , ");
    spaced
        .split(|c: char| c.is_whitespace() || c == '(' || c == ')')
        .filter(|w| !w.is_empty())
        .map(str::to_string)
        .collect()
}

fn lead_stripped(words: &[String]) -> &[String] {
    let n = words.iter().take_while(|w| LEAD.contains(&w.as_str())).count();
    &words[n..]
}

/// The words without "please", which says nothing of the goal.
fn unpleased(words: &[String]) -> Vec<&str> {
    words.iter().map(String::as_str).filter(|w| *w != "please").collect()
}

fn back(words: &[String]) -> Option<StatedGoal> {
    let w = unpleased(words);
    let forms: [&[&str]; 6] = [
        &["come", "back"],
        &["go", "back"],
        &["back"],
        &["return"],
        &["go", "back", "to", "where", "you", "started"],
        &["return", "to", "start"],
    ];
    forms.contains(&w.as_slice()).then_some(StatedGoal::Back)
}

/// "go to robot 2", "meet robot 2", "follow robot 2", "follow r2".
fn robot_goal(words: &[String]) -> Option<StatedGoal> {
    let w = unpleased(words);
    let (verb, tail) = match w.as_slice() {
        ["follow", tail @ ..] => (true, tail),
        ["meet" | "join", tail @ ..] => (false, tail),
        [_, "to", tail @ ..] if LEAD.contains(&w[0]) => (false, tail),
        _ => return None,
    };
    let number = match tail {
        ["robot" | "r", n] => n.parse().ok(),
        [n] => n.strip_prefix('r').and_then(|d| d.parse().ok()),
        _ => None,
    }?;
    Some(if verb { StatedGoal::Follow(number) } else { StatedGoal::ToRobot(number) })
}

/// "0.5 , -0.3", "0.5 m , -0.3 m", "0.5 -0.3".
fn point(rest: &[String]) -> Option<StatedGoal> {
    let nums: Vec<&str> =
        rest.iter().map(String::as_str).filter(|w| !matches!(*w, "," | "m")).collect();
    match nums.as_slice() {
        [n, e] => Some(StatedGoal::At([metres(n, "m")?, metres(e, "m")?])),
        _ => None,
    }
}

/// "0.5 m north", "30 cm left", "north 0.5 m", "0.5 north".
fn offset(rest: &[String]) -> Option<StatedGoal> {
    let w: Vec<&str> =
        rest.iter().map(String::as_str).filter(|w| !matches!(*w, "to" | "the")).collect();
    let (amount, unit, dir) = match w.as_slice() {
        [n, u, d] if is_unit(u) => (*n, *u, *d),
        [d, n, u] if is_unit(u) => (*n, *u, *d),
        [n, d] if metres(n, "m").is_some() => (*n, "m", *d),
        [d, n] => (*n, "m", *d),
        _ => return None,
    };
    let unit_dir = direction(dir)?;
    let m = metres(amount, unit)?;
    Some(StatedGoal::Offset([unit_dir[0] * m, unit_dir[1] * m]))
}

fn is_unit(u: &str) -> bool {
    matches!(u, "m" | "cm" | "mm" | "metres" | "meters" | "metre" | "meter")
}

/// A number with its unit as metres; a unit glued on ("30cm") is read too.
fn metres(word: &str, unit: &str) -> Option<f64> {
    let split = word.find(|c: char| c.is_ascii_alphabetic()).unwrap_or(word.len());
    let (num, glued) = word.split_at(split);
    let unit = if glued.is_empty() { unit } else { glued };
    let scale = match unit {
        "m" | "metres" | "meters" | "metre" | "meter" => 1.0,
        "cm" => 0.01,
        "mm" => 0.001,
        _ => return None,
    };
    let v: f64 = num.parse().ok()?;
    v.is_finite().then_some(v * scale)
}

fn direction(d: &str) -> Option<[f64; 2]> {
    Some(match d {
        "north" | "up" | "northward" | "northwards" => [1.0, 0.0],
        "south" | "down" | "southward" | "southwards" => [-1.0, 0.0],
        "east" | "right" | "eastward" | "eastwards" => [0.0, 1.0],
        "west" | "left" | "westward" | "westwards" => [0.0, -1.0],
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ok(s: &str) -> StatedGoal {
        parse(s).unwrap_or_else(|e| panic!("{s}: {e}")).unwrap_or_else(|| panic!("{s}: none"))
    }

    #[test]
    fn coordinates_in_the_forms_operators_type() {
        for s in [
            "go to 0.5, -0.3",
            "Go to (0.5, -0.3).",
            "0.5, -0.3",
            "move to 0.5 m, -0.3 m",
            "please drive over to the point 0.5 -0.3",
            "head to 0.5,-0.3",
            "goto (0.5, -0.3)",
        ] {
            assert_eq!(ok(s), StatedGoal::At([0.5, -0.3]), "{s}");
        }
    }

    #[test]
    fn relative_moves_in_metres_from_any_unit() {
        let near = |s: &str, want: [f64; 2]| match ok(s) {
            StatedGoal::Offset(d) => {
                assert!((d[0] - want[0]).abs() < 1e-12 && (d[1] - want[1]).abs() < 1e-12, "{s}")
            }
            other => panic!("{s}: {other:?}"),
        };
        near("move 0.5 m north", [0.5, 0.0]);
        near("go 30 cm left", [0.0, -0.3]);
        near("go 30cm left", [0.0, -0.3]);
        near("move south 200 mm", [-0.2, 0.0]);
        near("go 1 right", [0.0, 1.0]);
        near("drive 0.4 metres to the east", [0.0, 0.4]);
        assert_eq!(ok("move 0.5 m north").to_string(), "0.50 m north");
    }

    #[test]
    fn back_and_other_robots() {
        assert_eq!(ok("come back"), StatedGoal::Back);
        assert_eq!(ok("please go back."), StatedGoal::Back);
        assert_eq!(ok("go to robot 2"), StatedGoal::ToRobot(2));
        assert_eq!(ok("meet r3"), StatedGoal::ToRobot(3));
        assert_eq!(ok("follow robot 2"), StatedGoal::Follow(2));
        assert_eq!(ok("Follow R12"), StatedGoal::Follow(12));
    }

    #[test]
    fn place_sentences_go_to_the_encoder() {
        for s in [
            "go to the north west corner",
            "go back to the NE corner",
            "head north",
            "scoot over to the upper left hand corner",
            "move to the left side",
        ] {
            assert_eq!(parse(s), Ok(None), "{s}");
        }
    }

    #[test]
    fn numbers_in_no_stated_form_are_refused() {
        for s in ["go to 0.5", "go to corner 2", "move 0.5 furlongs north", "go to 1e999, 0"] {
            let e = parse(s).unwrap_err();
            assert!(e.to_string().contains("go to 0.5, -0.3"), "{s}: {e}");
        }
    }
}
