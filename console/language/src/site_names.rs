//! Reading the site's own place names in a sentence, as operators type them: any case, any
//! word order ("the rack of tools"), other forms of a word ("chargers", "charging",
//! "recharge"), closed or open compounds ("work bench", "toolrack"), one typing slip in a
//! long word ("chrager") and a part of a name that only one place has ("the bay", "the
//! charging point"). A word two places share ("dock": the charging dock, the loading dock)
//! names neither. A sentence that also holds words of the catalogue's places ("corner",
//! "north", "left") names a site place only when a name follows an article or preposition
//! ("to the charger, on the west side"); otherwise ("park in the top left corner") the
//! encoder reads it. Spelling rules only: no word list of any one site.

use std::collections::BTreeSet;

use crate::site::SitePlace;
use crate::spelling::{edits, words};

/// Words that name no place: a name made of them and other words is matched on the others.
const STOP: &[&str] = &["the", "a", "an", "of", "for", "and", "to", "at", "by", "in", "on"];

/// Words that place something in the catalogue's arena (its corners, edges and sides).
const DIRECTIONS: &[&str] = &[
    "north",
    "south",
    "east",
    "west",
    "northeast",
    "northwest",
    "southeast",
    "southwest",
    "northern",
    "southern",
    "eastern",
    "western",
    "top",
    "bottom",
    "upper",
    "lower",
    "left",
    "right",
    "corner",
    "edge",
    "side",
    "wall",
    "middle",
    "centre",
    "center",
];

/// Words after which a name is the thing a sentence goes to ("the charger"); not "to",
/// which also leads a verb ("to park in the middle").
const LEADS: &[&str] = &[
    "the", "a", "an", "at", "by", "near", "toward", "towards", "into", "your", "our", "its",
    "that", "this", "my",
];

/// Shortest stem a word is matched by as the start of a longer word ("tool" in "toolrack").
const PREFIX_LETTERS: usize = 4;
/// Shortest stem a word is matched by as the end of a longer word ("bench" in "workbench";
/// four letters would read "rack" in "track").
const SUFFIX_LETTERS: usize = 5;
/// Shortest word a typing slip is forgiven in (one edit; two from [`TWO_SLIPS_LETTERS`]).
const SLIP_LETTERS: usize = 5;
const TWO_SLIPS_LETTERS: usize = 9;

/// What a sentence says of the site's own places.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Named<'a> {
    /// No place of the site's own.
    None,
    /// This one.
    One(&'a SitePlace),
    /// Why it cannot be read as one place (two places, or a word two places share).
    Unclear(String),
}

/// A word without the endings its forms add: "chargers", "charging", "charge" -> "charg".
fn stem(word: &str) -> &str {
    const ENDINGS: &[&str] = &["ings", "ing", "ers", "er", "es", "ed", "s", "e"];
    ENDINGS.iter().filter_map(|e| word.strip_suffix(e)).find(|s| s.len() >= 3).unwrap_or(word)
}

/// Whether sentence word `w` is a form of name word `n` (or `n` misspelt).
fn same_word(w: &str, n: &str) -> bool {
    if w == n {
        return true;
    }
    let (sw, sn) = (stem(w), stem(n));
    if sw == sn {
        return true;
    }
    let (short, long) = if sw.len() <= sn.len() { (sw, sn) } else { (sn, sw) };
    if (short.len() >= PREFIX_LETTERS && long.starts_with(short))
        || (short.len() >= SUFFIX_LETTERS && long.ends_with(short))
    {
        return true;
    }
    let len = w.len().min(n.len());
    let slips = if len >= TWO_SLIPS_LETTERS { 2 } else { 1 };
    len >= SLIP_LETTERS && edits(w, n) <= slips
}

/// A place's names (name and aliases) as content words.
fn phrases(p: &SitePlace) -> Vec<Vec<String>> {
    std::iter::once(&p.name)
        .chain(&p.aliases)
        .map(|n| words(n).into_iter().filter(|w| !STOP.contains(&w.as_str())).collect())
        .filter(|ws: &Vec<String>| !ws.is_empty())
        .collect()
}

/// How one place is named in a sentence.
#[derive(Debug, Default)]
struct Evidence {
    /// Some name or alias has every word in the sentence.
    whole: bool,
    /// Sentence words that are a word only this place's names have.
    own: BTreeSet<usize>,
    /// Sentence words that are one of its name words another place shares.
    shared: BTreeSet<usize>,
    /// Every sentence word matched to it.
    all: BTreeSet<usize>,
}

/// The site's own places `places` as `sentence` names them; `catalogue` is the catalogue's
/// place names, whose words are direction words too.
pub(crate) fn named<'a>(
    sentence: &str,
    places: &'a [SitePlace],
    catalogue: &[SitePlace],
) -> Named<'a> {
    let words = words(sentence);
    let names: Vec<Vec<Vec<String>>> = places.iter().map(phrases).collect();
    let direction_words: BTreeSet<String> = DIRECTIONS
        .iter()
        .map(|d| d.to_string())
        .chain(catalogue.iter().flat_map(|p| crate::spelling::words(&p.name)))
        .collect();
    let is_direction = |w: &str| direction_words.contains(w);
    let evidence = evidence(&words, &names, &is_direction);
    let pick = |f: &dyn Fn(&Evidence) -> bool| -> Vec<usize> {
        (0..places.len()).filter(|&k| f(&evidence[k])).collect()
    };
    let mut chosen = pick(&|e| e.whole && (!e.own.is_empty() || e.shared.is_empty()));
    if chosen.is_empty() {
        chosen = pick(&|e| !e.own.is_empty());
    }
    match chosen.as_slice() {
        [] => shared_word(&words, places, &evidence),
        [k] => {
            let e = &evidence[*k];
            let elsewhere =
                words.iter().enumerate().any(|(i, w)| !e.all.contains(&i) && is_direction(w));
            let first = e.all.iter().next().copied().unwrap_or(0);
            let led = first > 0 && LEADS.contains(&words[first - 1].as_str());
            // Beside the catalogue's words, only a whole name after an article is the site's.
            if elsewhere && !(e.whole && led) {
                Named::None
            } else {
                Named::One(&places[*k])
            }
        }
        [a, b, ..] => Named::Unclear(format!(
            "it names two places, \"{}\" and \"{}\": name one",
            places[*a].name, places[*b].name
        )),
    }
}

/// How each place (its names, as content words) is named among `words`.
fn evidence(
    words: &[String],
    names: &[Vec<Vec<String>>],
    is_direction: &dyn Fn(&str) -> bool,
) -> Vec<Evidence> {
    let shares = |n: &str, me: usize| {
        names
            .iter()
            .enumerate()
            .any(|(k, ps)| k != me && ps.iter().flatten().any(|m| same_word(n, m)))
    };
    let mut all = Vec::with_capacity(names.len());
    for (me, ps) in names.iter().enumerate() {
        let mut e = Evidence::default();
        for p in ps {
            let hits: Vec<Option<usize>> =
                p.iter().map(|n| words.iter().position(|w| same_word(w, n))).collect();
            e.whole |= hits.iter().all(Option::is_some);
            for (n, i) in p.iter().zip(hits).filter_map(|(n, h)| Some((n, h?))) {
                e.all.insert(i);
                if is_direction(n) || STOP.contains(&n.as_str()) {
                    continue;
                }
                if shares(n, me) {
                    e.shared.insert(i);
                } else {
                    e.own.insert(i);
                }
            }
        }
        all.push(e);
    }
    all
}

/// A sentence that names a site place only by a word two of them share ("the dock").
fn shared_word<'a>(words: &[String], places: &'a [SitePlace], evidence: &[Evidence]) -> Named<'a> {
    let sharing: Vec<usize> =
        (0..places.len()).filter(|&k| !evidence[k].shared.is_empty()).collect();
    let [a, b, ..] = sharing.as_slice() else { return Named::None };
    let word = evidence[*a].shared.iter().next().map_or("", |&i| words[i].as_str());
    Named::Unclear(format!(
        "\"{word}\" could be \"{}\" or \"{}\": name one",
        places[*a].name, places[*b].name
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn place(name: &str, aliases: &[&str], at: [f64; 2]) -> SitePlace {
        SitePlace {
            name: name.into(),
            aliases: aliases.iter().map(|a| a.to_string()).collect(),
            at,
        }
    }

    fn site() -> Vec<SitePlace> {
        vec![
            place("charger", &["charging dock", "charging station"], [0.5, -1.5]),
            place("loading bay", &["loading dock"], [-1.5, 0.5]),
            place("north door", &["front door"], [1.6, 0.5]),
            place("workbench", &["bench"], [-0.5, -0.5]),
            place("parking", &["parking spot", "park"], [0.5, 0.5]),
            place("tool rack", &["tools"], [-0.5, 1.5]),
        ]
    }

    fn catalogue() -> Vec<SitePlace> {
        vec![place("NE corner", &[], [1.1, 1.1]), place("north edge", &[], [1.1, 0.0])]
    }

    fn read(s: &str) -> Option<String> {
        let places = site();
        match named(s, &places, &catalogue()) {
            Named::One(p) => Some(p.name.clone()),
            Named::None => None,
            Named::Unclear(why) => Some(format!("unclear: {why}")),
        }
    }

    #[test]
    fn names_forms_compounds_and_slips_are_read() {
        assert_eq!(read("head over to the Charger please").as_deref(), Some("charger"));
        assert_eq!(read("go recharge").as_deref(), Some("charger"));
        assert_eq!(read("to the chrager, robot 4").as_deref(), Some("charger"));
        assert_eq!(read("the rack of tools").as_deref(), Some("tool rack"));
        assert_eq!(read("go to the toolrack").as_deref(), Some("tool rack"));
        assert_eq!(read("over to the work bench").as_deref(), Some("workbench"));
        assert_eq!(read("roll over to the bay").as_deref(), Some("loading bay"));
        assert_eq!(read("battery's low, find a charging point").as_deref(), Some("charger"));
        assert_eq!(read("go to the doorway").as_deref(), Some("north door"));
    }

    #[test]
    fn the_catalogues_places_and_unknown_words_stay_the_encoders() {
        assert_eq!(read("go to the NE corner"), None);
        assert_eq!(read("go to the north edge"), None, "north alone is the catalogue's");
        assert_eq!(read("park in the top left corner"), None);
        assert_eq!(read("I'd like you to park in the middle of the bottom edge"), None);
        assert_eq!(read("go to the track"), None, "rack is not read inside track");
        assert_eq!(read("go to the stool"), None);
        assert_eq!(read("go to the front left corner"), None, "a part of a name is not enough");
        assert_eq!(
            read("drive to the charger on the west side").as_deref(),
            Some("charger"),
            "a name after \"the\" wins over the catalogue's words"
        );
    }

    #[test]
    fn two_places_or_a_shared_word_are_unclear() {
        let two = read("from the charger to the loading bay").unwrap();
        assert!(two.starts_with("unclear: it names two places"), "{two}");
        let dock = read("go to the dock").unwrap();
        assert!(dock.contains("\"dock\" could be \"charger\" or \"loading bay\""), "{dock}");
        assert_eq!(read("go to the charging dock").as_deref(), Some("charger"));
        assert_eq!(read("back to the loading dock").as_deref(), Some("loading bay"));
    }

    #[test]
    fn stems_and_edits() {
        assert_eq!(stem("chargers"), "charg");
        assert_eq!(stem("charging"), "charg");
        assert_eq!(stem("charge"), "charg");
        assert_eq!(stem("bus"), "bus");
    }
}
