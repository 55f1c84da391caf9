//! Catalogue augmentation: more training sentences made only from the training catalogue's
//! own templates and location phrases, each inheriting its location's goal. They teach the
//! decoder that the goal lives in the location words, not in the template words that
//! dominate a sentence vector (an unseen template otherwise decodes by its nearest seen
//! template). Nothing here knows what any word means: the sentences are recombinations.

use std::collections::BTreeSet;

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::catalogue::{Catalogue, Task};

/// One kind of augmented sentence.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Augment {
    /// The location phrase alone: `west edge`.
    Location,
    /// The prefix and the phrase: `Agent, west edge`.
    PrefixedLocation,
    /// A template with one of its words dropped: `Agent, navigate the west edge`.
    DropWord,
    /// A template with two neighbouring words swapped: `Agent, to navigate the west edge`.
    SwapWords,
    /// One template's first word in front of another's remaining words:
    /// `Agent, navigate towards the west edge`.
    Recombine,
    /// A location phrase with two neighbouring modifier words written closed or hyphenated,
    /// in each template: `Agent, navigate to the southwest corner`, `... south-west corner`.
    /// English writes a compound modifier open, hyphenated or closed, and the tokenizer
    /// makes the three different tokens, so a stage shown one spelling cannot read the
    /// others. Only the phrase's spelling changes, never its words: nothing names a
    /// direction.
    Spellings,
    /// A location phrase without its head noun (its last word), in each template:
    /// `Agent, navigate to the west`, `Agent, navigate to the south west`. People name a
    /// place by its modifiers alone ("head east"). Only the last word is dropped: nothing
    /// names a direction. A probe variant only: it lost validation, and lone modifiers
    /// already decode well without it (docs/research/language.md).
    Modifiers,
}

/// The training templates and locations an augmentation may use (indices into the
/// catalogue), e.g. a validation fold's own.
#[derive(Debug, Clone, Default)]
pub struct Vocabulary {
    /// Template indices.
    pub templates: BTreeSet<usize>,
    /// Location indices.
    pub locations: BTreeSet<usize>,
}

impl Vocabulary {
    /// The templates and locations of the given training rows.
    pub fn of_rows(cat: &Catalogue, rows: &[usize]) -> Self {
        let o = cat.train_origins();
        Self {
            templates: rows.iter().map(|&i| o[i].template).collect(),
            locations: rows.iter().map(|&i| o[i].location).collect(),
        }
    }

    /// Everything the training split uses.
    pub fn of_train(cat: &Catalogue) -> Self {
        Self::of_rows(cat, &(0..cat.train().len()).collect::<Vec<_>>())
    }
}

/// Augmented tasks of `kinds` from `vocab`, without duplicates or sentences of the catalogue
/// grid itself; each sentence is kept when a hash of its text falls below `fraction` (so a
/// subset vocabulary gives a subset of the full set's sentences: folds stay consistent).
pub fn augment(cat: &Catalogue, vocab: &Vocabulary, kinds: &[Augment], fraction: f64) -> Vec<Task> {
    let templates: Vec<&str> =
        vocab.templates.iter().map(|&t| cat.templates()[t].as_str()).collect();
    let mut variants: BTreeSet<String> = BTreeSet::new();
    for kind in kinds {
        variants.extend(template_variants(*kind, &templates));
    }
    // Respelled and shortened phrases go into the templates as they are.
    let plain: Vec<String> = templates.iter().map(|t| format!("{{prefix}}{t}")).collect();
    let mut seen = BTreeSet::new();
    let mut out = Vec::new();
    for &l in &vocab.locations {
        let loc = &cat.locations()[l];
        let goal = loc.direction.map(|d| d * cat.goal_offset());
        let changed = phrase_variants(cat, kinds, l);
        let mut sentences: Vec<(&str, &str)> =
            variants.iter().map(|v| (v.as_str(), loc.phrase.as_str())).collect();
        for phrase in &changed {
            sentences.extend(plain.iter().map(|t| (t.as_str(), phrase.as_str())));
        }
        for (pattern, phrase) in sentences {
            let command = pattern.replace("{prefix}", cat.prefix()).replacen("{}", phrase, 1);
            if cat.goal_of(&command).is_none()
                && keep(&command, fraction)
                && seen.insert(command.clone())
            {
                out.push(Task { command, goal });
            }
        }
    }
    out
}

/// The phrases of `kinds` that change location `l`'s phrase itself (each goes into the plain
/// templates).
fn phrase_variants(cat: &Catalogue, kinds: &[Augment], l: usize) -> Vec<String> {
    let loc = &cat.locations()[l];
    let mut out = Vec::new();
    if kinds.contains(&Augment::Spellings) {
        out.extend(respellings(&loc.phrase));
    }
    if kinds.contains(&Augment::Modifiers) {
        // Modifiers that two places share ("north edge", "north corner" in a user's
        // catalogue) name neither: such a sentence would teach two goals.
        let same = |m: &str| {
            cat.locations()
                .iter()
                .filter(|o| modifiers(&o.phrase).as_deref() == Some(m))
                .all(|o| o.direction == loc.direction)
        };
        out.extend(modifiers(&loc.phrase).filter(|m| same(m)));
    }
    out
}

/// `phrase` without its head noun (the last word); a phrase of one word gives nothing.
fn modifiers(phrase: &str) -> Option<String> {
    let w: Vec<&str> = phrase.split_whitespace().collect();
    (w.len() > 1).then(|| w[..w.len() - 1].join(" "))
}

/// `phrase` with each pair of neighbouring modifier words (every word but the last, the
/// head noun) written closed and hyphenated: `south west corner` gives `southwest corner`
/// and `south-west corner`; a phrase with one modifier gives nothing.
fn respellings(phrase: &str) -> Vec<String> {
    let w: Vec<&str> = phrase.split_whitespace().collect();
    let mut out = Vec::new();
    for i in 0..w.len().saturating_sub(2) {
        for sep in ["", "-"] {
            let joined = format!("{}{sep}{}", w[i], w[i + 1]);
            out.push([&w[..i], &[joined.as_str()], &w[i + 2..]].concat().join(" "));
        }
    }
    out
}

/// Sentence patterns (`{prefix}` and `{}` for the location) of one kind.
fn template_variants(kind: Augment, templates: &[&str]) -> Vec<String> {
    let words = |t: &str| t.split_whitespace().map(str::to_string).collect::<Vec<_>>();
    let join = |w: &[String]| format!("{{prefix}}{}", w.join(" "));
    match kind {
        // Their sentences are the templates with changed phrases (`phrase_variants`).
        Augment::Spellings | Augment::Modifiers => Vec::new(),
        Augment::Location => vec!["{}".into()],
        Augment::PrefixedLocation => vec!["{prefix}{}".into()],
        Augment::DropWord => templates
            .iter()
            .flat_map(|t| {
                let w = words(t);
                (0..w.len())
                    .filter(|&i| w[i] != "{}" && w.len() > 2)
                    .map(|i| {
                        let mut v = w.clone();
                        v.remove(i);
                        join(&v)
                    })
                    .collect::<Vec<_>>()
            })
            .collect(),
        Augment::SwapWords => templates
            .iter()
            .flat_map(|t| {
                let w = words(t);
                (0..w.len().saturating_sub(1))
                    .filter(|&i| w[i] != "{}" && w[i + 1] != "{}")
                    .map(|i| {
                        let mut v = w.clone();
                        v.swap(i, i + 1);
                        join(&v)
                    })
                    .collect::<Vec<_>>()
            })
            .collect(),
        Augment::Recombine => {
            let split: Vec<Vec<String>> = templates.iter().map(|t| words(t)).collect();
            let mut out = Vec::new();
            for a in &split {
                for b in &split {
                    if a != b && a[0] != "{}" && b[0] != "{}" && b.len() > 2 {
                        let mut v = b.clone();
                        v[0] = a[0].clone();
                        out.push(join(&v));
                    }
                }
            }
            out
        }
    }
}

/// Whether `text` is in the kept `fraction` (by a hash of the text, not a random draw).
fn keep(text: &str, fraction: f64) -> bool {
    if fraction >= 1.0 {
        return true;
    }
    let h = Sha256::digest(text.as_bytes());
    let v = u32::from_le_bytes([h[0], h[1], h[2], h[3]]);
    f64::from(v) / f64::from(u32::MAX) < fraction
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sentences_come_from_the_vocabulary_with_their_locations_goals() {
        let cat = Catalogue::builtin();
        let vocab = Vocabulary::of_train(&cat);
        assert_eq!((vocab.templates.len(), vocab.locations.len()), (11, 36));
        let all = [
            Augment::Location,
            Augment::PrefixedLocation,
            Augment::DropWord,
            Augment::SwapWords,
            Augment::Recombine,
        ];
        let tasks = augment(&cat, &vocab, &all, 1.0);
        assert!(tasks.len() > 1000, "{} augmented tasks", tasks.len());
        assert!(tasks.iter().any(|t| t.command == "west edge" && t.goal == [0.0, -1.1]));
        assert!(tasks.iter().any(|t| t.command == "Agent, west edge"));
        assert!(tasks.iter().any(|t| t.command == "Agent, navigate the west edge"));
        assert!(tasks.iter().any(|t| t.command == "Agent, to navigate the west edge"));
        assert!(tasks.iter().any(|t| t.command == "Agent, navigate towards the west edge"));
        // Held-out words never appear: the test location and the test template.
        assert!(tasks.iter().all(|t| !t.command.contains("north east corner")));
        assert!(tasks.iter().all(|t| !t.command.contains("go ")));
        assert!(tasks.iter().all(|t| cat.goal_of(&t.command).is_none()));
    }

    #[test]
    fn spellings_write_the_modifiers_closed_and_hyphenated_in_every_template() {
        assert_eq!(respellings("south west corner"), vec!["southwest corner", "south-west corner"]);
        assert_eq!(respellings("a b c d"), vec!["ab c d", "a-b c d", "a bc d", "a b-c d"]);
        assert!(respellings("west edge").is_empty() && respellings("SW corner").is_empty());
        let cat = Catalogue::builtin();
        let tasks = augment(&cat, &Vocabulary::of_train(&cat), &[Augment::Spellings], 1.0);
        let nw = cat.goal_of("Agent, navigate to the north west corner").unwrap();
        for t in ["navigate to the northwest corner", "reach the north-west corner"] {
            let t = format!("Agent, {t}");
            assert!(tasks.iter().any(|x| x.command == t && x.goal == nw), "{t}");
        }
        // 22 training phrases with two modifiers, two spellings each, in 11 templates.
        assert_eq!(tasks.len(), 22 * 2 * 11);
        // The test location is not in the training vocabulary, so neither are its spellings.
        assert!(tasks.iter().all(|t| !t.command.contains("northeast")));
        assert!(tasks.iter().all(|t| !t.command.contains("north-east")));
        // A fold without "north west corner" and "west north corner" cannot spell them.
        let o = cat.train_origins();
        let nw_locs: Vec<usize> = ["north west corner", "west north corner"]
            .iter()
            .map(|p| cat.locations().iter().position(|l| l.phrase == *p).unwrap())
            .collect();
        let rows: Vec<usize> =
            (0..o.len()).filter(|&i| !nw_locs.contains(&o[i].location)).collect();
        let fold = augment(&cat, &Vocabulary::of_rows(&cat, &rows), &[Augment::Spellings], 1.0);
        assert!(fold.iter().all(|t| !t.command.contains("northwest")));
        assert!(fold.iter().all(|t| !t.command.contains("north-west")));
        assert_eq!(fold.len(), 20 * 2 * 11);
    }

    #[test]
    fn modifiers_drop_the_head_noun_and_keep_the_phrases_goal() {
        assert_eq!(modifiers("south west corner").as_deref(), Some("south west"));
        assert_eq!(modifiers("SW corner").as_deref(), Some("SW"));
        assert_eq!(modifiers("corner"), None);
        let cat = Catalogue::builtin();
        let tasks = augment(&cat, &Vocabulary::of_train(&cat), &[Augment::Modifiers], 1.0);
        let east = cat.goal_of("Agent, navigate to the east edge").unwrap();
        let se = cat.goal_of("Agent, navigate to the south east corner").unwrap();
        let find = |c: &str| tasks.iter().find(|t| t.command == c).map(|t| t.goal);
        assert_eq!(find("Agent, navigate to the east"), Some(east));
        assert_eq!(find("Agent, reach the south east"), Some(se));
        assert_eq!(find("Agent, the SE is your target"), Some(se));
        // One sentence per training location and template; no head noun survives.
        assert_eq!(tasks.len(), 36 * 11);
        assert!(tasks.iter().all(|t| !t.command.contains("corner") && !t.command.contains("edge")));
        let both = augment(
            &cat,
            &Vocabulary::of_train(&cat),
            &[Augment::Modifiers, Augment::Spellings],
            1.0,
        );
        assert!(both.iter().any(|t| t.command == "Agent, reach the south-west corner"));
        assert!(both.iter().any(|t| t.command == "Agent, reach the south west"));
    }

    #[test]
    fn modifiers_two_places_share_name_neither() {
        let builtin = Catalogue::builtin();
        let mut tsv = String::new();
        for l in builtin.locations() {
            tsv.push_str(&format!("{}\t{}\t{}\n", l.phrase, l.direction[0], l.direction[1]));
        }
        tsv.push_str("north corner\t1\t1\n");
        let dir = crate::catalogue::tests::catalogue_dir_with(&[("locations.tsv", &tsv)]);
        let cat = Catalogue::from_dir(dir.path()).unwrap();
        let tasks = augment(&cat, &Vocabulary::of_train(&cat), &[Augment::Modifiers], 1.0);
        assert!(tasks.iter().all(|t| !t.command.ends_with("the north")), "north is two places");
        assert!(tasks.iter().any(|t| t.command == "Agent, reach the south"));
    }

    #[test]
    fn a_fold_vocabulary_gives_a_subset_without_its_held_out_words() {
        let cat = Catalogue::builtin();
        let o = cat.train_origins();
        // Hold out the template "reach the {}" (its words must not come back).
        let reach = cat.templates().iter().position(|t| t == "reach the {}").unwrap();
        let rows: Vec<usize> = (0..o.len()).filter(|&i| o[i].template != reach).collect();
        let fold = augment(
            &cat,
            &Vocabulary::of_rows(&cat, &rows),
            &[Augment::Recombine, Augment::DropWord],
            0.5,
        );
        let full = augment(
            &cat,
            &Vocabulary::of_train(&cat),
            &[Augment::Recombine, Augment::DropWord],
            0.5,
        );
        assert!(fold.iter().all(|t| !t.command.contains("reach")));
        assert!(fold.iter().all(|t| full.contains(t)));
        assert!(fold.len() < full.len() && !fold.is_empty());
        let half = augment(&cat, &Vocabulary::of_train(&cat), &[Augment::DropWord], 0.5).len();
        let whole = augment(&cat, &Vocabulary::of_train(&cat), &[Augment::DropWord], 1.0).len();
        assert!(half > whole / 4 && half < whole * 3 / 4, "{half} of {whole}");
    }
}
