//! The operator's command language: who is addressed and what they are told.
//!
//! ```text
//! robot 2, go to the north west corner      one robot (numbers as the console shows them)
//! robots 1 and 3: reach the top edge        several ("1, 3", "1 and 3", "1-3")
//! all, navigate to the SW corner            every robot ("everyone", "all robots")
//! stop | robot 2, stop | stop robots 1 and 3
//! estop | e-stop | emergency stop           stop everything until `release`
//! release                                   end the e-stop (robots stay stopped)
//! status                                    every robot's position and task, in the log
//! places                                    the site's places and the goals stated outright
//! swap robots 1 and 2                       each to where the other is
//! cancel | robot 2, cancel                  drop queued legs (sequences, patrols)
//! undo                                      the tasks and queues before the last command
//! help | ?      quit | exit
//! ```
//!
//! Only the address is parsed here. What the robots are told is the sentence after it: a goal
//! stated outright (`murmur_language::stated`: coordinates, moves, other robots), else a
//! sentence for the encoder, as it is. No word of it is interpreted by this module.

use std::fmt;

use murmur_bridge::numbers::MAX_ROBOTS;

/// Who a command is for.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Targets {
    /// Every robot of the fleet.
    All,
    /// These robots, by their 1-based number, ascending, no repeats.
    Robots(Vec<usize>),
}

impl Targets {
    /// The 0-based indices these targets name in a fleet of `n`, or why not.
    pub fn resolve(&self, n: usize) -> Result<Vec<usize>, CommandError> {
        match self {
            Self::All => Ok((0..n).collect()),
            Self::Robots(ids) => {
                if let Some(bad) = ids.iter().find(|i| **i == 0 || **i > n) {
                    return Err(CommandError::UnknownRobot { robot: *bad, fleet: n });
                }
                Ok(ids.iter().map(|i| i - 1).collect())
            }
        }
    }
}

impl fmt::Display for Targets {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::All => write!(f, "all robots"),
            Self::Robots(ids) if ids.len() == 1 => write!(f, "robot {}", ids[0]),
            Self::Robots(ids) => {
                let list: Vec<String> = ids.iter().map(usize::to_string).collect();
                write!(f, "robots {}", list.join(", "))
            }
        }
    }
}

/// One parsed line.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Command {
    /// Give `targets` the task `instruction` (the sentence after the address, as typed).
    Task { targets: Targets, instruction: String },
    /// Stop these robots and drop their tasks.
    Stop(Targets),
    /// Emergency stop: every robot, every task, until [`Command::Release`].
    EStop,
    /// End the emergency stop.
    Release,
    /// Say where every robot is and what it is doing.
    Status,
    /// List the site's places and the forms of a goal stated outright.
    Places,
    /// Drop these robots' queues (sequences, patrols); their current legs go on.
    Cancel(Targets),
    /// Put back the tasks and queues from before the last command.
    Undo,
    /// Robots `a` and `b` (1-based, distinct) trade places.
    Swap(usize, usize),
    /// Show the help.
    Help,
    /// Leave the console (robots are stopped first).
    Quit,
}

/// Why a line is not a command. The message says what to type instead.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CommandError {
    /// Nothing typed.
    #[error("empty command")]
    Empty,
    /// A task with no address.
    #[error(
        "say which robot: \"robot 2, {0}\" or \"all, {0}\" (robots are numbered as the table shows)"
    )]
    NoAddress(String),
    /// An address with nothing after it.
    #[error("{0}: what should they do? e.g. \"{0}, go to the north west corner\"")]
    NoInstruction(String),
    /// A robot number that is not a number.
    #[error("\"{0}\" is not a robot number (robots are numbered 1, 2, ... as the table shows)")]
    BadNumber(String),
    /// A robot number past the largest fleet (checked before a range is expanded).
    #[error("there is no robot {0}: murmur drives at most {MAX_ROBOTS} robots")]
    PastAnyFleet(usize),
    /// A robot the fleet does not have.
    #[error("there is no robot {robot}: the fleet has {fleet} (numbered 1 to {fleet})")]
    UnknownRobot { robot: usize, fleet: usize },
    /// `swap` names one robot twice.
    #[error("robot {0} cannot swap with itself: name two robots, \"swap robots 1 and 2\"")]
    SwapSelf(usize),
    /// `swap` without two robots.
    #[error("\"swap {0}\": name two robots, \"swap robots 1 and 2\"")]
    SwapForm(String),
    /// A control character inside the line (a pasted carriage return can hide a second
    /// command inside the first).
    #[error("the line holds a control character ({0:?}): type one command per line")]
    ControlCharacter(char),
}

/// Parse one line.
pub fn parse(line: &str) -> Result<Command, CommandError> {
    let line = line.trim();
    if line.is_empty() {
        return Err(CommandError::Empty);
    }
    if let Some(c) = line.chars().find(|c| c.is_control() && *c != '\t') {
        return Err(CommandError::ControlCharacter(c));
    }
    // ASCII lower-casing keeps byte offsets, so the original line is cut where `lower` is
    // (every keyword is ASCII; `to_lowercase` can change the length of other letters).
    let lower = line.to_ascii_lowercase();
    match lower.trim_end_matches(['.', '!']) {
        "estop" | "e-stop" | "emergency stop" | "stop all now" => return Ok(Command::EStop),
        "release" | "release estop" | "release e-stop" => return Ok(Command::Release),
        "help" | "?" => return Ok(Command::Help),
        "status" | "list" | "robots" => return Ok(Command::Status),
        "places" | "where" => return Ok(Command::Places),
        "undo" => return Ok(Command::Undo),
        "cancel" => return Ok(Command::Cancel(Targets::All)),
        "quit" | "exit" | ":q" => return Ok(Command::Quit),
        "stop" | "halt" => return Ok(Command::Stop(Targets::All)),
        _ => {}
    }
    if let Some(rest) = strip_word(&lower, "swap") {
        return swap(rest);
    }
    if let Some(rest) = strip_word(&lower, "cancel") {
        if let Some((targets, tail)) = address(rest)? {
            if tail.is_empty() {
                return Ok(Command::Cancel(targets));
            }
        }
    }
    if let Some(rest) = strip_word(&lower, "stop").or_else(|| strip_word(&lower, "halt")) {
        if let Some((targets, tail)) = address(rest)? {
            if tail.is_empty() {
                return Ok(Command::Stop(targets));
            }
        }
    }
    let Some((targets, tail)) = address(&lower)? else {
        return Err(CommandError::NoAddress(line.to_string()));
    };
    // Keep the operator's own casing ("SW corner") for the encoder.
    let instruction = line[line.len() - tail.len()..].trim();
    let instruction = instruction.trim_start_matches([',', ':', ';']).trim();
    if instruction.is_empty() {
        return Err(CommandError::NoInstruction(targets.to_string()));
    }
    if is_stop(instruction) {
        return Ok(Command::Stop(targets));
    }
    if instruction.eq_ignore_ascii_case("cancel") {
        return Ok(Command::Cancel(targets));
    }
    Ok(Command::Task { targets, instruction: instruction.to_string() })
}

/// Where the instruction starts in `line` (a byte offset), when `line` begins with an address
/// and a separator (`,` `:` `;`): what Tab completion completes.
pub fn instruction_start(line: &str) -> Option<usize> {
    let lower = line.to_ascii_lowercase();
    let (_, tail) = address(&lower).ok()??;
    let rest = tail.trim_start().strip_prefix([',', ':', ';'])?.trim_start();
    Some(line.len() - rest.len())
}

/// `swap robots 1 and 2` (after "swap").
fn swap(rest: &str) -> Result<Command, CommandError> {
    match address(rest)? {
        Some((Targets::Robots(ids), tail)) if tail.trim().is_empty() && ids.len() == 2 => {
            Ok(Command::Swap(ids[0], ids[1]))
        }
        Some((Targets::Robots(ids), tail)) if tail.trim().is_empty() && ids.len() == 1 => {
            Err(CommandError::SwapSelf(ids[0]))
        }
        _ => Err(CommandError::SwapForm(rest.to_string())),
    }
}

fn is_stop(s: &str) -> bool {
    matches!(s.to_ascii_lowercase().trim_end_matches(['.', '!']), "stop" | "halt")
}

/// `s` without a leading `word` and the spaces after it (only at a word boundary).
fn strip_word<'a>(s: &'a str, word: &str) -> Option<&'a str> {
    let rest = s.strip_prefix(word)?;
    (rest.is_empty() || rest.starts_with(' ')).then(|| rest.trim_start())
}

/// A leading address and the rest of `lower` (its suffix, so the caller can cut the original
/// line at the same place); `None` when `lower` does not start with one.
fn address(lower: &str) -> Result<Option<(Targets, &str)>, CommandError> {
    for all in ["all robots", "everyone", "everybody", "all"] {
        if let Some(rest) = strip_address_word(lower, all) {
            return Ok(Some((Targets::All, rest)));
        }
    }
    let rest = ["robots", "robot", "r"].iter().find_map(|w| strip_address_word(lower, w));
    let Some(rest) = rest else { return Ok(None) };
    let end = list_end(rest);
    let (list, tail) = rest.split_at(end);
    if list.trim().is_empty() {
        let word = rest.split([' ', ',', ':', ';']).next().unwrap_or(rest);
        return Err(CommandError::BadNumber(word.to_string()));
    }
    Ok(Some((Targets::Robots(numbers(list)?), tail)))
}

/// Where a list of robot numbers ("1, 3 and 4", "1-3") ends: at the first character that
/// cannot be part of one, or at a `:` / `;`. A comma belongs to the list only when another
/// number follows, so "robot 2, go" and "robots 3, 1: go" both split where they should.
fn list_end(rest: &str) -> usize {
    let b = rest.as_bytes();
    let mut i = 0;
    let mut end = 0;
    while i < b.len() {
        let c = b[i];
        if c.is_ascii_digit() {
            i += 1;
            end = i;
        } else if matches!(c, b' ' | b',' | b'&' | b'#' | b'-') {
            i += 1;
        } else if rest[i..].starts_with("and ") {
            i += 4;
        } else {
            break;
        }
    }
    end
}

/// `lower` without a leading address `word`, if the word ends there or is followed by a space
/// or separator (so "robotic arm" is not "robot").
fn strip_address_word<'a>(lower: &'a str, word: &str) -> Option<&'a str> {
    let rest = lower.strip_prefix(word)?;
    let next = rest.chars().next();
    let boundary = match next {
        None => true,
        Some(c) => {
            c == ' ' || c == ',' || c == ':' || c == ';' || (word == "r" && c.is_ascii_digit())
        }
    };
    boundary.then(|| rest.trim_start())
}

/// "1", "1, 3", "1 and 3", "1 & 3", "1-3", "#2" -> sorted unique numbers.
fn numbers(list: &str) -> Result<Vec<usize>, CommandError> {
    let mut out = Vec::new();
    let cleaned = list.replace(" and ", " ").replace(['&', ','], " ");
    for tok in cleaned.split_whitespace() {
        let tok = tok.trim_start_matches('#');
        if let Some((a, b)) = tok.split_once('-') {
            let (a, b) = (number(a)?, number(b)?);
            out.extend(a.min(b)..=a.max(b));
        } else {
            out.push(number(tok)?);
        }
    }
    if out.is_empty() {
        return Err(CommandError::BadNumber(list.trim().to_string()));
    }
    out.sort_unstable();
    out.dedup();
    Ok(out)
}

fn number(tok: &str) -> Result<usize, CommandError> {
    let n = tok.parse::<usize>().map_err(|_| CommandError::BadNumber(tok.to_string()))?;
    if n > MAX_ROBOTS {
        return Err(CommandError::PastAnyFleet(n));
    }
    Ok(n)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn task(targets: Targets, instruction: &str) -> Command {
        Command::Task { targets, instruction: instruction.into() }
    }

    #[test]
    fn addresses_one_several_or_all_and_keeps_the_sentence_as_typed() {
        let one = Targets::Robots(vec![2]);
        assert_eq!(
            parse("robot 2, go to the North West corner").unwrap(),
            task(one.clone(), "go to the North West corner")
        );
        assert_eq!(
            parse("Robot 2: reach the SW corner").unwrap(),
            task(one.clone(), "reach the SW corner")
        );
        assert_eq!(parse("r2, reach the top edge").unwrap(), task(one, "reach the top edge"));
        let two = Targets::Robots(vec![1, 3]);
        for line in ["robots 1 and 3, go north", "robots 3, 1: go north", "robots 1 & 3; go north"]
        {
            assert_eq!(parse(line).unwrap(), task(two.clone(), "go north"), "{line}");
        }
        assert_eq!(
            parse("robots 1-3, go north").unwrap(),
            task(Targets::Robots(vec![1, 2, 3]), "go north")
        );
        let e = parse("robot 2, go north\rrobot 3, go south").unwrap_err();
        assert_eq!(e, CommandError::ControlCharacter('\r'));
        assert!(parse("robot 2,\tgo north").is_ok(), "a tab is white space");
        // A range past any fleet is refused before it is expanded (no 80 GB list).
        let e = parse("robots 1-10000000000, go north").unwrap_err();
        assert_eq!(e, CommandError::PastAnyFleet(10_000_000_000));
        assert!(e.to_string().contains("at most 1000 robots"), "{e}");
        for line in ["all, go north", "everyone: go north", "all robots, go north"] {
            assert_eq!(parse(line).unwrap(), task(Targets::All, "go north"), "{line}");
        }
    }

    #[test]
    fn stops_and_the_emergency_stop() {
        assert_eq!(parse("stop").unwrap(), Command::Stop(Targets::All));
        assert_eq!(parse("Stop robot 2").unwrap(), Command::Stop(Targets::Robots(vec![2])));
        assert_eq!(parse("robot 2, stop!").unwrap(), Command::Stop(Targets::Robots(vec![2])));
        assert_eq!(
            parse("halt robots 1 and 2").unwrap(),
            Command::Stop(Targets::Robots(vec![1, 2]))
        );
        for line in ["estop", "E-STOP", "emergency stop"] {
            assert_eq!(parse(line).unwrap(), Command::EStop, "{line}");
        }
        assert_eq!(parse("release").unwrap(), Command::Release);
        assert_eq!(parse("Status").unwrap(), Command::Status);
        assert_eq!(parse("?").unwrap(), Command::Help);
        assert_eq!(parse("quit").unwrap(), Command::Quit);
    }

    #[test]
    fn bad_lines_say_what_to_type() {
        assert_eq!(parse("  "), Err(CommandError::Empty));
        let e = parse("go to the north west corner").unwrap_err();
        assert!(e.to_string().contains("\"robot 2, go to the north west corner\""), "{e}");
        let e = parse("robot two, go north").unwrap_err();
        assert_eq!(e, CommandError::BadNumber("two".into()));
        let e = parse("robot 2,").unwrap_err();
        assert!(e.to_string().contains("robot 2, go to"), "{e}");
        // A word that only starts like an address is not one.
        assert!(matches!(parse("robotic arm, go"), Err(CommandError::NoAddress(_))));
        assert!(matches!(parse("allow it"), Err(CommandError::NoAddress(_))));
    }

    #[test]
    fn letters_that_change_length_when_lower_cased_do_not_break_the_cut() {
        // "İ" is two bytes and lower-cases to three: the instruction must still be cut whole.
        assert_eq!(
            parse("İİ robot 2, go").unwrap_err(),
            CommandError::NoAddress("İİ robot 2, go".into())
        );
        assert_eq!(
            parse("robot 2, İstanbul köşesine git").unwrap(),
            task(Targets::Robots(vec![2]), "İstanbul köşesine git")
        );
        assert_eq!(instruction_start("robot 2, go"), Some(9));
        assert_eq!(instruction_start("all: İ"), Some(5));
        assert_eq!(instruction_start("robot 2"), None, "no separator yet");
        assert_eq!(instruction_start("go north"), None);
    }

    #[test]
    fn targets_resolve_against_the_fleet_size() {
        assert_eq!(Targets::All.resolve(3).unwrap(), vec![0, 1, 2]);
        assert_eq!(Targets::Robots(vec![1, 3]).resolve(3).unwrap(), vec![0, 2]);
        let e = Targets::Robots(vec![4]).resolve(3).unwrap_err();
        assert_eq!(e, CommandError::UnknownRobot { robot: 4, fleet: 3 });
        assert!(e.to_string().contains("numbered 1 to 3"), "{e}");
        assert!(Targets::Robots(vec![0]).resolve(3).is_err());
    }
}
