//! Tab completion of the command line: the address words first, then, after an address, the
//! catalogue's own sentences and phrases (the words the policy was trained on). Completion
//! extends to the longest prefix every match shares, as shells do.

/// What Tab did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Completion {
    /// The new line.
    pub line: String,
    /// Candidates that match (for the hint line), at most a few.
    pub shown: Vec<String>,
    /// How many matched.
    pub matches: usize,
}

const COMMANDS: [&str; 8] =
    ["robot ", "robots ", "all, ", "stop", "estop", "release", "help", "quit"];

/// Complete `line` against the catalogue's `phrases` (instructions without an address).
pub fn complete(line: &str, phrases: &[String]) -> Completion {
    match crate::operator::command::instruction_start(line) {
        Some(at) => {
            let (address, instruction) = line.split_at(at);
            let c = extend(instruction, phrases.iter().map(String::as_str));
            Completion { line: format!("{address}{}", c.line), ..c }
        }
        None => extend(line, COMMANDS.iter().copied()),
    }
}

fn extend<'a>(typed: &str, candidates: impl Iterator<Item = &'a str>) -> Completion {
    // ASCII case-folding keeps byte offsets equal between `typed` and each match.
    let lower = typed.to_ascii_lowercase();
    let mut matches: Vec<&str> =
        candidates.filter(|c| c.to_ascii_lowercase().starts_with(&lower)).collect();
    matches.dedup();
    let count = matches.len();
    let line = match matches.first() {
        None => typed.to_string(),
        Some(first) => {
            let common = matches.iter().fold(first.len(), |n, m| common_len(&first[..n], m));
            // Keep what was typed, add the shared rest in the candidates' spelling.
            let n = common.max(typed.len());
            if n > typed.len() && first.is_char_boundary(n) {
                format!("{typed}{}", &first[typed.len()..n])
            } else {
                typed.to_string()
            }
        }
    };
    Completion {
        line,
        shown: matches.iter().take(4).map(|s| s.to_string()).collect(),
        matches: count,
    }
}

/// Length of the case-insensitive common prefix of `a` and `b`, in bytes of `a`.
fn common_len(a: &str, b: &str) -> usize {
    a.char_indices()
        .zip(b.chars())
        .find(|((_, x), y)| !x.eq_ignore_ascii_case(y))
        .map_or(a.len().min(b.len()), |((i, _), _)| i)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn phrases() -> Vec<String> {
        [
            "go to the north edge",
            "go to the north west corner",
            "go to the north east corner",
            "reach the SW corner",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect()
    }

    #[test]
    fn completes_addresses_then_catalogue_sentences_to_the_shared_prefix() {
        assert_eq!(complete("rel", &phrases()).line, "release");
        let c = complete("rob", &phrases());
        assert_eq!((c.line.as_str(), c.matches), ("robot", 2), "robot / robots share \"robot\"");
        let c = complete("robot 2, go", &phrases());
        assert_eq!(c.line, "robot 2, go to the north ");
        assert_eq!(c.matches, 3);
        let c = complete("robot 2, go to the north w", &phrases());
        assert_eq!((c.line.as_str(), c.matches), ("robot 2, go to the north west corner", 1));
        // Case-insensitive, in the catalogue's spelling after what was typed.
        assert_eq!(complete("all, reach the sw", &phrases()).line, "all, reach the sw corner");
        let c = complete("robot 2, fly", &phrases());
        assert_eq!((c.line.as_str(), c.matches), ("robot 2, fly", 0), "nothing matches: unchanged");
    }
}
