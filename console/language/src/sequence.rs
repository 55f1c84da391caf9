//! Sequences and patrols, read before any sentence reaches the encoder: a sentence with
//! "then" is a list of legs, each started when the last is reached, never one averaged goal.
//!
//! ```text
//! go to the NE corner, then the SW corner        legs, in order
//! wait 5 s, then go to the north edge            a wait is a leg too
//! patrol between the NE corner and the SW corner the two legs again and again, until stopped
//! ```

/// The most legs one sequence holds unless configured otherwise (`murmur console --max-legs`).
pub const DEFAULT_MAX_LEGS: usize = 16;

/// One leg of a sequence.
#[derive(Debug, Clone, PartialEq)]
pub enum Leg {
    /// Go where this instruction says (a sentence or a stated goal).
    Go(String),
    /// Stand still this long, seconds.
    Wait(f64),
}

/// Legs in order; a patrol repeats them until stopped.
#[derive(Debug, Clone, PartialEq)]
pub struct Sequence {
    /// The legs.
    pub legs: Vec<Leg>,
    /// Whether the legs repeat (a patrol).
    pub repeat: bool,
}

/// Why a sequence is refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SequenceError {
    /// "then" with nothing after it (or before it).
    #[error(
        "\"then\" with nothing {0} it: say where, e.g. \"go to the NE corner, then the SW corner\""
    )]
    EmptyLeg(&'static str),
    /// A patrol needs two places.
    #[error("a patrol needs two places: \"patrol between the NE corner and the SW corner\"")]
    PatrolPlaces,
    /// Too many legs.
    #[error(
        "{0} legs is more than a sequence holds (at most {1}; `murmur console --max-legs` sets it)"
    )]
    TooLong(usize, usize),
    /// A wait that is not a number of seconds.
    #[error("\"{0}\": a wait takes seconds, 0 to 3600, e.g. \"wait 5 s\"")]
    BadWait(String),
}

/// The sequence in `instruction` of at most `max_legs` legs: `None` when it is a single leg.
pub fn parse(instruction: &str, max_legs: usize) -> Result<Option<Sequence>, SequenceError> {
    let text = instruction.trim().trim_end_matches(['.', '!']);
    if let Some(p) = patrol(text)? {
        return Ok(Some(p));
    }
    let parts = split_then(text);
    if parts.len() < 2 {
        return Ok(None);
    }
    if parts.len() > max_legs {
        return Err(SequenceError::TooLong(parts.len(), max_legs));
    }
    let mut legs = Vec::with_capacity(parts.len());
    for (i, part) in parts.iter().enumerate() {
        if part.is_empty() {
            return Err(SequenceError::EmptyLeg(if i == 0 { "before" } else { "after" }));
        }
        legs.push(leg(part)?);
    }
    // "go to the NE corner, then the SW corner": a later leg without a verb reads as the
    // first leg's verb would, and the encoder reads a bare place as well as a sentence.
    Ok(Some(Sequence { legs, repeat: false }))
}

/// Words that "then" follows at the start of a sentence as a discourse word ("right then,
/// the NE corner"), not a sequence.
const DISCOURSE: &[&str] = &["right", "ok", "okay", "alright", "well", "now", "so"];

/// `text` cut at every "then" (", then", "and then", "then"), each part trimmed of commas;
/// not after a leading discourse word ("right then, ...").
fn split_then(text: &str) -> Vec<String> {
    let words: Vec<&str> = text.split_whitespace().collect();
    let mut parts = vec![Vec::new()];
    for (i, w) in words.iter().enumerate() {
        let bare = w.trim_matches(',').to_ascii_lowercase();
        let discourse =
            i == 1 && DISCOURSE.contains(&words[0].trim_matches(',').to_ascii_lowercase().as_str());
        if bare == "then" && !discourse {
            if let Some(last) = parts.last_mut() {
                if last.last().is_some_and(|l: &&str| l.eq_ignore_ascii_case("and")) {
                    last.pop();
                }
            }
            parts.push(Vec::new());
        } else if let Some(last) = parts.last_mut() {
            last.push(*w);
        }
    }
    parts.iter().map(|p| p.join(" ").trim_matches([',', ' ', ';']).to_string()).collect()
}

fn leg(part: &str) -> Result<Leg, SequenceError> {
    let lower = part.to_ascii_lowercase();
    let Some(rest) = lower.strip_prefix("wait") else { return Ok(Leg::Go(part.to_string())) };
    let secs = rest.trim().trim_end_matches(['s']).trim_end_matches(" second").trim();
    let secs = secs.trim_end_matches(" seconds").trim_end_matches(" sec").trim();
    match secs.parse::<f64>() {
        Ok(s) if (0.0..=3600.0).contains(&s) => Ok(Leg::Wait(s)),
        _ => Err(SequenceError::BadWait(part.to_string())),
    }
}

/// "patrol between A and B" (also "patrol A and B", "patrol from A to B").
fn patrol(text: &str) -> Result<Option<Sequence>, SequenceError> {
    let lower = text.to_ascii_lowercase();
    let Some(rest) = lower.strip_prefix("patrol") else { return Ok(None) };
    if !(rest.is_empty() || rest.starts_with(' ')) {
        return Ok(None);
    }
    let offset = text.len() - rest.len();
    let body = text[offset..].trim();
    let lower_body = body.to_ascii_lowercase();
    let body_start = ["between ", "from "]
        .iter()
        .find_map(|p| lower_body.strip_prefix(p).map(|r| body.len() - r.len()))
        .unwrap_or(0);
    let body = &body[body_start..];
    let lower_body = body.to_ascii_lowercase();
    let cut = [" and ", " to "].iter().find_map(|sep| lower_body.find(sep).map(|i| (i, sep.len())));
    let Some((at, len)) = cut else { return Err(SequenceError::PatrolPlaces) };
    let (a, b) = (body[..at].trim(), body[at + len..].trim());
    if a.is_empty() || b.is_empty() || a.eq_ignore_ascii_case(b) {
        return Err(SequenceError::PatrolPlaces);
    }
    Ok(Some(Sequence { legs: vec![Leg::Go(a.to_string()), Leg::Go(b.to_string())], repeat: true }))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn go(s: &str) -> Leg {
        Leg::Go(s.into())
    }

    #[test]
    fn legs_in_order_never_one_averaged_goal() {
        let s =
            parse("go to the NE corner, then the SW corner", DEFAULT_MAX_LEGS).unwrap().unwrap();
        assert_eq!(s.legs, vec![go("go to the NE corner"), go("the SW corner")]);
        assert!(!s.repeat);
        let s = parse("wait 5 s, then go to the north edge and then come back", DEFAULT_MAX_LEGS)
            .unwrap()
            .unwrap();
        assert_eq!(s.legs, vec![Leg::Wait(5.0), go("go to the north edge"), go("come back")]);
        assert_eq!(parse("go to the NE corner", DEFAULT_MAX_LEGS), Ok(None));
        assert_eq!(parse("right then, the NE corner", DEFAULT_MAX_LEGS), Ok(None));
        assert_eq!(parse("ok then go to the NE corner", DEFAULT_MAX_LEGS), Ok(None));
        assert_eq!(
            parse("go to the NE corner then", DEFAULT_MAX_LEGS),
            Err(SequenceError::EmptyLeg("after"))
        );
        assert_eq!(
            parse("then the SW corner", DEFAULT_MAX_LEGS),
            Err(SequenceError::EmptyLeg("before"))
        );
        let long = vec!["the NE corner"; DEFAULT_MAX_LEGS + 1].join(", then ");
        let e = parse(&long, DEFAULT_MAX_LEGS);
        assert_eq!(e, Err(SequenceError::TooLong(DEFAULT_MAX_LEGS + 1, DEFAULT_MAX_LEGS)));
        assert!(e.unwrap_err().to_string().contains("--max-legs"));
        let four = ["the NE corner"; 4].join(", then ");
        assert_eq!(parse(&four, 3), Err(SequenceError::TooLong(4, 3)));
        assert_eq!(parse(&four, 4).unwrap().unwrap().legs.len(), 4);
        assert!(matches!(
            parse("wait soon, then the NE corner", DEFAULT_MAX_LEGS),
            Err(SequenceError::BadWait(_))
        ));
    }

    #[test]
    fn patrols_repeat_two_places() {
        let s = parse("patrol between the NE corner and the SW corner", DEFAULT_MAX_LEGS)
            .unwrap()
            .unwrap();
        assert_eq!(s.legs, vec![go("the NE corner"), go("the SW corner")]);
        assert!(s.repeat);
        let s = parse("Patrol from 0.5, 0.5 to -0.5, -0.5", DEFAULT_MAX_LEGS).unwrap().unwrap();
        assert_eq!(s.legs, vec![go("0.5, 0.5"), go("-0.5, -0.5")]);
        assert_eq!(
            parse("patrol the NE corner", DEFAULT_MAX_LEGS),
            Err(SequenceError::PatrolPlaces)
        );
        assert_eq!(
            parse("patrol between the NE corner and the ne corner", DEFAULT_MAX_LEGS),
            Err(SequenceError::PatrolPlaces)
        );
        assert_eq!(parse("patrolling is fun", DEFAULT_MAX_LEGS), Ok(None));
    }
}
