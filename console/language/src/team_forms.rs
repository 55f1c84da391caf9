//! Orders for a team, read before any sentence reaches the encoder:
//!
//! ```text
//! spread out                          distinct places of the site, least total distance
//! line up along the north edge        evenly spaced on that edge (the edge read as a place)
//! gather at the NE corner             distinct spots around that place
//! ```

/// A team order; the place in it, if any, is a sentence for the encoder.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum TeamForm {
    /// Each robot to a distinct place of the site.
    SpreadOut,
    /// Evenly spaced along the edge `place` names.
    LineUp { place: String },
    /// Distinct spots around `place`.
    Gather { place: String },
}

/// The team order in `instruction`, if it is one.
pub fn parse(instruction: &str) -> Option<TeamForm> {
    let text = instruction.trim().trim_end_matches(['.', '!']);
    // The operator's own words (and casing, "NE corner") for the place; lower case to match.
    let original: Vec<&str> =
        text.split_whitespace().filter(|w| !w.eq_ignore_ascii_case("please")).collect();
    let lower: Vec<String> = original.iter().map(|w| w.to_ascii_lowercase()).collect();
    let words: Vec<&str> = lower.iter().map(String::as_str).collect();
    match words.as_slice() {
        ["spread", "out"] | ["spread", "out", "across", "the", "site"] | ["scatter"] => {
            return Some(TeamForm::SpreadOut)
        }
        _ => {}
    }
    let rest = |n: usize| original[n..].join(" ");
    match words.as_slice() {
        ["line", "up", "along" | "on" | "at", _, ..] => Some(TeamForm::LineUp { place: rest(3) }),
        ["gather" | "meet" | "assemble", "at" | "by" | "near", _, ..] => {
            Some(TeamForm::Gather { place: rest(2) })
        }
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn team_forms_and_their_places() {
        assert_eq!(parse("spread out"), Some(TeamForm::SpreadOut));
        assert_eq!(parse("Please spread out."), Some(TeamForm::SpreadOut));
        assert_eq!(
            parse("line up along the north edge"),
            Some(TeamForm::LineUp { place: "the north edge".into() })
        );
        assert_eq!(
            parse("gather at the NE corner"),
            Some(TeamForm::Gather { place: "the NE corner".into() })
        );
        assert_eq!(parse("go to the NE corner"), None);
        assert_eq!(parse("line up"), None);
        assert_eq!(parse("meet robot 2"), None, "a stated goal, not a team form");
    }
}
