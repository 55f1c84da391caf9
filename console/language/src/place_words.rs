//! The place evidence in a sentence: which of its words name places, and whether they agree
//! with the goal it decoded to. A word's meaning is learned from the training sentences
//! alone: what every goal of the sentences holding it has in common ("north": north = +k;
//! "corner": both axes off-centre; "the": nothing). A sentence is doubtful when its words
//! name no place, contradict each other, leave the place open (a corner on one side), or
//! point at another place than the decoder's; words the catalogue lacks ("scoot", "ok so",
//! "please") say nothing either way.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

/// Goals closer than this on an axis are one value, metres.
const SAME_M: f64 = 1e-6;

/// What every training goal of the sentences holding a word shares. Only what a word could
/// say is kept: an axis value off the centre (the centre is what a place leaves unnamed, see
/// [`PlaceWords::verdict`]), and a count of off-centre axes only for a word that fixes no
/// axis and was seen with two places or more ("corner", "edge"): that "bottom" was only
/// ever seen in corners is no reason to refuse it an edge.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WordPlace {
    /// Their north, when it is one value.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub north: Option<f64>,
    /// Their east, when it is one value.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub east: Option<f64>,
    /// How many of their two axes are off the centre, when that is one count (an edge 1, a
    /// corner 2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub off_centre: Option<u8>,
}

impl WordPlace {
    fn of(goals: &[[f64; 2]]) -> Self {
        let one = |f: &dyn Fn(&[f64; 2]) -> f64| {
            let first = f(goals.first()?);
            goals.iter().all(|g| (f(g) - first).abs() < SAME_M).then_some(first)
        };
        let places = goals.iter().skip(1).any(|g| distance(*g, goals[0]) >= SAME_M);
        let north = one(&|g| g[0]).filter(|v| v.abs() >= SAME_M);
        let east = one(&|g| g[1]).filter(|v| v.abs() >= SAME_M);
        let class = places && north.is_none() && east.is_none();
        let off_centre = one(&|g| f64::from(off_centre(*g))).filter(|_| class).map(|n| n as u8);
        Self { north, east, off_centre }
    }

    fn axis(&self, axis: usize) -> Option<f64> {
        if axis == 0 {
            self.north
        } else {
            self.east
        }
    }

    fn clear(&mut self, axis: usize) {
        if axis == 0 {
            self.north = None;
        } else {
            self.east = None;
        }
    }

    fn says_something(&self) -> bool {
        self.north.is_some() || self.east.is_some() || self.off_centre.is_some()
    }

    fn admits(&self, g: [f64; 2]) -> bool {
        let on = |want: Option<f64>, v: f64| want.is_none_or(|w| (w - v).abs() < SAME_M);
        on(self.north, g[0])
            && on(self.east, g[1])
            && self.off_centre.is_none_or(|n| n == off_centre(g))
    }
}

fn off_centre(g: [f64; 2]) -> u8 {
    g.iter().filter(|v| v.abs() >= SAME_M).count() as u8
}

/// The place words learned from a set of training sentences, and their goals.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PlaceWords {
    /// Each word that says something about the goal.
    pub words: BTreeMap<String, WordPlace>,
    /// The site's places, `[north, east]`: the goals a sentence may name.
    pub places: Vec<[f64; 2]>,
}

/// What a sentence's place words say about its decoded goal.
#[derive(Debug, Clone, PartialEq)]
pub enum PlaceVerdict {
    /// None of its words names a place.
    NoPlace,
    /// Its place words admit no place together (`words`: all of them).
    Conflict { words: Vec<String> },
    /// They admit several places and do not say which.
    Ambiguous { places: Vec<[f64; 2]> },
    /// They name `place`, and the decoded goal is nearer another.
    Disagrees { place: [f64; 2] },
    /// They name `place`, where the goal decoded.
    Agrees { place: [f64; 2] },
}

impl PlaceWords {
    /// Learn from `words` (each training sentence as the encoder read it) and their `goals`,
    /// for a site whose places are `site` (those of the goals and any others it has).
    pub fn learn(words: &[Vec<String>], goals: &[[f64; 2]], site: &[[f64; 2]]) -> Self {
        let sentences: Vec<Vec<&str>> = words
            .iter()
            .map(|ws| {
                let mut seen: Vec<&str> = ws.iter().map(String::as_str).collect();
                seen.sort_unstable();
                seen.dedup();
                seen
            })
            .collect();
        let mut by_word: BTreeMap<&str, Vec<usize>> = BTreeMap::new();
        for (i, seen) in sentences.iter().enumerate() {
            for w in seen {
                by_word.entry(w).or_default().push(i);
            }
        }
        let goals_of = |rows: &[usize]| rows.iter().map(|&i| goals[i]).collect::<Vec<_>>();
        let mut learned: BTreeMap<&str, (WordPlace, bool)> = by_word
            .iter()
            .map(|(w, rows)| {
                let gs = goals_of(rows);
                let one_place = gs.iter().all(|g| distance(*g, gs[0]) < SAME_M);
                (*w, (WordPlace::of(&gs), one_place))
            })
            .collect();
        // A word seen with one place only ("bottom" where every "bottom" is the south-west
        // corner) fixes no axis that a word seen with several places fixes beside it in one
        // of its sentences ("left"): that axis is the other word's.
        let robust = |w: &str, axis: usize| {
            learned.get(w).is_some_and(|(p, one)| !one && p.axis(axis).is_some())
        };
        let mut explained: Vec<(&str, usize)> = Vec::new();
        for (w, (p, one)) in &learned {
            for axis in (0..2).filter(|&a| *one && p.axis(a).is_some()) {
                let by_other = |i: &usize| sentences[*i].iter().any(|o| o != w && robust(o, axis));
                if by_word[w].iter().any(by_other) {
                    explained.push((w, axis));
                }
            }
        }
        for (w, axis) in explained {
            if let Some((p, _)) = learned.get_mut(w) {
                p.clear(axis);
            }
        }
        let words = learned
            .into_iter()
            .map(|(w, (p, _))| (w.to_string(), p))
            .filter(|(_, p)| p.says_something())
            .collect();
        let mut places: Vec<[f64; 2]> = Vec::new();
        for g in goals.iter().chain(site) {
            if !places.iter().any(|p| distance(*p, *g) < SAME_M) {
                places.push(*g);
            }
        }
        places.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
        Self { words, places }
    }

    /// What `words` (one sentence as the encoder read it) say about `decoded`.
    pub fn verdict(&self, words: &[String], decoded: [f64; 2]) -> PlaceVerdict {
        let found: Vec<(&String, &WordPlace)> =
            words.iter().filter_map(|w| self.words.get(w).map(|p| (w, p))).collect();
        if found.is_empty() {
            return PlaceVerdict::NoPlace;
        }
        let admitted: Vec<[f64; 2]> = self
            .places
            .iter()
            .copied()
            .filter(|&g| found.iter().all(|(_, p)| p.admits(g)))
            .collect();
        if admitted.is_empty() {
            let mut words: Vec<String> = found.iter().map(|(w, _)| (*w).clone()).collect();
            words.dedup();
            return PlaceVerdict::Conflict { words };
        }
        // A place is said when every axis it leaves the centre on is named ("top" is the north
        // edge, not a northern corner); if none is, every place the words admit is open.
        let named = |axis: usize| found.iter().any(|(_, p)| p.axis(axis).is_some());
        let said: Vec<[f64; 2]> = admitted
            .iter()
            .copied()
            .filter(|g| (0..2).all(|a| g[a].abs() < SAME_M || named(a)))
            .collect();
        let open = if said.is_empty() { admitted } else { said };
        match open.as_slice() {
            [place] if self.nearest(decoded).is_some_and(|n| distance(n, *place) < SAME_M) => {
                PlaceVerdict::Agrees { place: *place }
            }
            [place] => PlaceVerdict::Disagrees { place: *place },
            _ => PlaceVerdict::Ambiguous { places: open },
        }
    }

    /// The site's place nearest `g`.
    pub fn nearest(&self, g: [f64; 2]) -> Option<[f64; 2]> {
        self.places.iter().copied().min_by(|a, b| distance(*a, g).total_cmp(&distance(*b, g)))
    }
}

impl PlaceVerdict {
    /// Why a sentence with this verdict should be asked about, if it should (places as
    /// coordinates).
    pub fn doubt(&self) -> Option<String> {
        self.doubt_naming(&at)
    }

    /// [`Self::doubt`], each place said by `name`.
    pub fn doubt_naming(&self, name: &dyn Fn([f64; 2]) -> String) -> Option<String> {
        let at = name;
        match self {
            Self::NoPlace => Some(
                "it names no place this stage knows: say where, e.g. \"the north edge\" or \
                 \"the top left corner\""
                    .into(),
            ),
            Self::Conflict { words } => Some(format!(
                "its place words contradict each other ({}): say one place",
                quoted(words)
            )),
            Self::Ambiguous { places } => Some(format!(
                "its place words do not say which of {} it means",
                places.iter().map(|g| at(*g)).collect::<Vec<_>>().join(" or ")
            )),
            Self::Disagrees { place } => {
                Some(format!("its place words point at {}, not where it decoded", at(*place)))
            }
            Self::Agrees { .. } => None,
        }
    }

    /// Whether it doubts the reading.
    pub fn doubts(&self) -> bool {
        !matches!(self, Self::Agrees { .. })
    }
}

/// The name of the place among `places` (name, `[north, east]`) within `within` metres of
/// `goal`, if any: how the console and its questions name a goal.
pub fn place_named(places: &[(String, [f64; 2])], goal: [f64; 2], within: f64) -> Option<&str> {
    places.iter().find(|(_, g)| distance(*g, goal) < within).map(|(n, _)| n.as_str())
}

fn quoted(words: &[String]) -> String {
    words.iter().map(|w| format!("\"{w}\"")).collect::<Vec<_>>().join(", ")
}

fn at(g: [f64; 2]) -> String {
    format!("({:+.2} N, {:+.2} E)", g[0], g[1])
}

fn distance(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

#[cfg(test)]
mod tests {
    use super::*;

    const K: f64 = 1.1;

    fn words(s: &str) -> Vec<String> {
        s.split_whitespace().map(str::to_string).collect()
    }

    /// Two templates over eight places, as the catalogue builds them.
    fn lexicon() -> PlaceWords {
        let phrases = [
            ("north edge", [K, 0.0]),
            ("south edge", [-K, 0.0]),
            ("east edge", [0.0, K]),
            ("west edge", [0.0, -K]),
            ("top edge", [K, 0.0]),
            ("bottom edge", [-K, 0.0]),
            ("top right corner", [K, K]),
            ("top left corner", [K, -K]),
            ("bottom right corner", [-K, K]),
            ("bottom left corner", [-K, -K]),
            ("ne corner", [K, K]),
            ("sw corner", [-K, -K]),
        ];
        let (mut ws, mut gs) = (Vec::new(), Vec::new());
        for template in ["go to the", "reach the"] {
            for (p, g) in phrases {
                ws.push(words(&format!("agent {template} {p}")));
                gs.push(g);
            }
        }
        PlaceWords::learn(&ws, &gs, &[])
    }

    #[test]
    fn a_word_means_what_all_its_goals_share_and_template_words_mean_nothing() {
        let l = lexicon();
        assert_eq!(l.places.len(), 8);
        // "north" is only ever the north edge here: it says north, and no more than that.
        assert_eq!(l.words["north"], WordPlace { north: Some(K), east: None, off_centre: None });
        assert_eq!(l.words["top"], WordPlace { north: Some(K), east: None, off_centre: None });
        assert_eq!(l.words["corner"], WordPlace { north: None, east: None, off_centre: Some(2) });
        assert_eq!(l.words["edge"], WordPlace { north: None, east: None, off_centre: Some(1) });
        assert_eq!(l.words["ne"].east, Some(K));
        for w in ["agent", "go", "the", "reach"] {
            assert!(!l.words.contains_key(w), "{w} names no place");
        }
    }

    #[test]
    fn a_word_seen_with_one_place_leaves_the_axis_a_surer_word_beside_it_fixes() {
        // "lower" only ever in "lower left corner", "left" also on the west edge: "lower"
        // says south, not west; "sw", alone with "corner", keeps both.
        let said = [
            "lower left corner",
            "left edge",
            "top left corner",
            "sw corner",
            "top edge",
            "top right corner",
            "bottom edge",
        ];
        let goals = [[-K, -K], [0.0, -K], [K, -K], [-K, -K], [K, 0.0], [K, K], [-K, 0.0]];
        let ws: Vec<Vec<String>> = said.iter().map(|s| words(s)).collect();
        let l = PlaceWords::learn(&ws, &goals, &[]);
        assert_eq!(l.words["lower"], WordPlace { north: Some(-K), east: None, off_centre: None });
        assert_eq!(l.words["sw"], WordPlace { north: Some(-K), east: Some(-K), off_centre: None });
        let v = l.verdict(&words("the lower edge"), [-1.0, 0.0]);
        assert!(!matches!(v, PlaceVerdict::Conflict { .. }), "{v:?}");
    }

    #[test]
    fn a_goal_is_named_by_the_place_within_reach() {
        let places = [("NE corner".to_string(), [K, K]), ("west edge".to_string(), [0.0, -K])];
        assert_eq!(place_named(&places, [1.05, 1.08], 0.15), Some("NE corner"));
        assert_eq!(place_named(&places, [0.5, 0.5], 0.15), None);
    }

    #[test]
    fn fillers_do_not_matter_and_a_place_said_in_full_agrees_with_its_decode() {
        let l = lexicon();
        let v = l.verdict(&words("ok so scoot over to the top left corner please"), [1.05, -1.0]);
        assert_eq!(v, PlaceVerdict::Agrees { place: [K, -K] });
        assert!(v.doubt().is_none());
        let v = l.verdict(&words("the bottom please"), [-1.0, 0.1]);
        assert_eq!(v, PlaceVerdict::Agrees { place: [-K, 0.0] }, "one side named: its edge");
    }

    #[test]
    fn no_place_contradiction_an_open_choice_and_another_place_are_doubted() {
        let l = lexicon();
        assert_eq!(l.verdict(&words("agent the"), [0.0, 0.0]), PlaceVerdict::NoPlace);
        let v = l.verdict(&words("top corner sorry bottom"), [0.0, 0.0]);
        assert_eq!(v, PlaceVerdict::Conflict { words: words("top corner bottom") });
        let v = l.verdict(&words("up and to the left into the corner"), [-K, -K]);
        assert_eq!(v, PlaceVerdict::Ambiguous { places: vec![[-K, -K], [K, -K]] });
        assert!(v.doubt().unwrap().contains("(-1.10 N, -1.10 E) or (+1.10 N, -1.10 E)"));
        let v = l.verdict(&words("the ne corner"), [-1.0, -1.0]);
        assert_eq!(v, PlaceVerdict::Disagrees { place: [K, K] });
        for v in [PlaceVerdict::NoPlace, v] {
            assert!(v.doubts() && v.doubt().is_some());
        }
    }
}
