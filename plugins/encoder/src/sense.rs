//! Location words used in a sense the catalogue never shows ("right in the middle", "right,
//! now the corner"): the stage reads each word on its own, so such a word votes for a
//! direction. Here each location word's contextual state (after encoder layer `layer`) in a
//! new sentence is compared with its centroid over the sentences a pool was fitted on; a
//! word further from it than any fitted occurrence is from the centroid of the *other*
//! patterns (leave one pattern out) is "used in another sense" and left out of the sentence.
//! The threshold is learned from the catalogue alone, and nothing here names a direction:
//! the host says which words are location words (its catalogue's location phrases).
//!
//! Fitted with the pool ([`SenseConfig`] in the pool's settings) and saved beside it as
//! [`FILE`]; an encoder opened with `sense = true` applies it. The host asks that encoder only
//! about sentences its flags already doubt (docs/research/language.md): read everywhere, the check also drops short commands'
//! direction words ("upper right, now").

use std::collections::{BTreeMap, HashMap, HashSet};
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::EncoderError;

/// The table's file in a pool directory.
pub const FILE: &str = "sense.json";
/// The fitting rule's version (in the table, and so in the embedding key).
pub const RULE: u32 = 1;

pub use murmur_encoder_config::SenseConfig;

/// What [`FILE`] holds.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Table {
    rule: u32,
    /// The encoder (model id) whose states these are.
    model_id: String,
    layer: usize,
    /// Cosine below which a word is used in another sense.
    threshold: f32,
    /// The word whose leave-one-pattern-out cosine set the threshold.
    closest: String,
    /// Fitted sentences it was learned from.
    sentences: usize,
    /// Their patterns.
    patterns: usize,
    /// Word -> its unit centroid.
    centroids: BTreeMap<String, Vec<f32>>,
}

/// What fitting found, for the pool's report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SenseReport {
    /// Cosine below which a word is used in another sense.
    pub threshold: f32,
    /// The word whose fitted occurrence set it.
    pub closest: String,
    /// Location words with a centroid.
    pub words: usize,
    /// Patterns (templates) among the fitted sentences.
    pub patterns: usize,
}

/// One location word in one fitted sentence.
#[derive(Debug, Clone)]
pub struct Occurrence {
    /// The word's token id.
    pub word: u32,
    /// Its sentence's pattern (index).
    pub pattern: usize,
    /// Its state, unit length.
    pub unit: Vec<f32>,
}

/// A loaded table: token id -> unit centroid, and the threshold.
#[derive(Debug, Clone)]
pub struct Sense {
    layer: usize,
    threshold: f32,
    centroids: HashMap<u32, Vec<f32>>,
    digest: String,
}

impl Sense {
    /// The table in `pool_dir`, for a tokenizer `vocabulary` and the encoder `model_id`.
    pub fn load(
        pool_dir: &Path,
        vocabulary: &HashMap<String, u32>,
        model_id: &str,
    ) -> Result<Self, EncoderError> {
        let path = pool_dir.join(FILE);
        let bad =
            |msg: String| EncoderError::Config(format!("sense = true: {}: {msg}", path.display()));
        let text = std::fs::read_to_string(&path).map_err(|e| {
            bad(format!(
                "cannot read ({e}): it is fitted with the pool when the stage has [sense]; fit the stage again"
            ))
        })?;
        let t: Table = serde_json::from_str(&text)
            .map_err(|e| bad(format!("not a sense table ({e}): fit the stage again")))?;
        if t.rule != RULE || t.model_id != model_id {
            return Err(bad(format!(
                "fitted by rule {} on encoder {:.12}; this is rule {RULE} on {model_id:.12}: fit the stage again",
                t.rule, t.model_id
            )));
        }
        if !t.threshold.is_finite() {
            return Err(bad(format!("its threshold {} is not a cosine", t.threshold)));
        }
        let mut centroids = HashMap::new();
        for (w, c) in &t.centroids {
            let id = vocabulary
                .get(w)
                .ok_or_else(|| bad(format!("{w:?} is not a token of this tokenizer")))?;
            centroids.insert(*id, c.clone());
        }
        let digest = crate::model_id::hex(&<sha2::Sha256 as sha2::Digest>::digest(&text));
        Ok(Self { layer: t.layer, threshold: t.threshold, centroids, digest })
    }

    /// The layer whose states it compares.
    pub fn layer(&self) -> usize {
        self.layer
    }

    /// A hash of the table (for the embedding key).
    pub fn digest(&self) -> &str {
        &self.digest
    }

    /// Whether `ids` has a word this table checks (else no states are needed).
    pub fn concerns(&self, ids: &[u32], pieces: &[bool]) -> bool {
        !self.checked(ids, pieces).is_empty()
    }

    /// Positions of the words in `ids` this table checks.
    fn checked(&self, ids: &[u32], pieces: &[bool]) -> Vec<usize> {
        whole_words(ids, pieces, |id| self.centroids.contains_key(&id))
    }

    /// Positions of the location words in `ids` whose state in `states` (one row per
    /// token) is further from their centroid than the threshold: the words set aside.
    pub fn drifted(&self, ids: &[u32], states: &[Vec<f32>], pieces: &[bool]) -> Vec<usize> {
        self.checked(ids, pieces)
            .into_iter()
            .filter(|&i| {
                let c = &self.centroids[&ids[i]];
                states.get(i).is_some_and(|s| dot(&unit(s), c) < self.threshold)
            })
            .collect()
    }

    /// `ids` without the words at `drifted` positions.
    pub fn keep(ids: &[u32], drifted: &[usize]) -> Vec<u32> {
        let drift: HashSet<&usize> = drifted.iter().collect();
        ids.iter().enumerate().filter(|(i, _)| !drift.contains(i)).map(|(_, &id)| id).collect()
    }
}

/// Positions of whole-word tokens (not a piece, and not followed by one) that `is_word`
/// accepts, leaving out the first and last token ([CLS], [SEP]). `pieces[id]`: the token
/// continues a word ("##…").
pub fn whole_words(ids: &[u32], pieces: &[bool], is_word: impl Fn(u32) -> bool) -> Vec<usize> {
    let piece = |id: u32| pieces.get(id as usize).copied().unwrap_or(false);
    (1..ids.len().saturating_sub(1))
        .filter(|&i| is_word(ids[i]) && !piece(ids[i]) && !piece(ids[i + 1]))
        .collect()
}

/// A fitted sentence's pattern: its lower-case words (runs of letters and digits) without
/// those made only of location words, one or several written together ("topright"). Same
/// template, same pattern, whatever the location phrase and its spelling.
pub fn pattern(text: &str, words: &HashSet<String>) -> String {
    text.split(|c: char| !c.is_alphanumeric())
        .filter(|w| !w.is_empty())
        .map(str::to_lowercase)
        .filter(|w| !made_of(w, words))
        .collect::<Vec<_>>()
        .join(" ")
}

fn made_of(w: &str, words: &HashSet<String>) -> bool {
    words.contains(w)
        || words.iter().any(|a| {
            a.len() < w.len() && w.starts_with(a.as_str()) && made_of(&w[a.len()..], words)
        })
}

/// The centroids and threshold of `occurrences`: each word's centroid is the sum of its
/// unit states; the threshold is the smallest cosine of any occurrence with its word's sum
/// over the other patterns (a word seen in one pattern only sets none). `None` when no word
/// is seen in two patterns.
pub fn fit(occurrences: &[Occurrence]) -> Option<(HashMap<u32, Vec<f32>>, f32, u32)> {
    let mut total: HashMap<u32, Vec<f32>> = HashMap::new();
    let mut own: HashMap<(u32, usize), Vec<f32>> = HashMap::new();
    for o in occurrences {
        add(total.entry(o.word).or_insert_with(|| vec![0.0; o.unit.len()]), &o.unit);
        add(own.entry((o.word, o.pattern)).or_insert_with(|| vec![0.0; o.unit.len()]), &o.unit);
    }
    let mut best: Option<(f32, u32)> = None;
    for o in occurrences {
        let rest: Vec<f32> =
            total[&o.word].iter().zip(&own[&(o.word, o.pattern)]).map(|(t, s)| t - s).collect();
        if rest.iter().all(|x| x.abs() < 1e-6) {
            continue;
        }
        let c = dot(&o.unit, &unit(&rest));
        if best.is_none_or(|(b, _)| c < b) {
            best = Some((c, o.word));
        }
    }
    let (threshold, word) = best?;
    let centroids = total.into_iter().map(|(w, s)| (w, unit(&s))).collect();
    Some((centroids, threshold, word))
}

/// Everything [`fit_and_save`] needs from the encoder.
pub struct FitInput<'a> {
    /// The fitted sentences' raw token ids.
    pub ids: &'a [Vec<u32>],
    /// Their texts (for the patterns).
    pub texts: &'a [&'a str],
    /// Each sentence's states after the layer, one row per token.
    pub states: &'a [Vec<Vec<f32>>],
    /// Which token ids continue a word.
    pub pieces: &'a [bool],
    /// Token -> id.
    pub vocabulary: &'a HashMap<String, u32>,
    /// The encoder's model id (a table is refused by another encoder).
    pub model_id: &'a str,
}

/// Fit the table on `input` and write it into `dir`, atomically.
pub fn fit_and_save(
    cfg: &SenseConfig,
    input: &FitInput<'_>,
    dir: &Path,
) -> Result<SenseReport, EncoderError> {
    let words: HashSet<String> = cfg.words.iter().map(|w| w.to_lowercase()).collect();
    let ids_of: HashMap<u32, &str> =
        words.iter().filter_map(|w| input.vocabulary.get(w).map(|id| (*id, w.as_str()))).collect();
    let mut patterns: HashMap<String, usize> = HashMap::new();
    let mut occurrences = Vec::new();
    for ((ids, text), states) in input.ids.iter().zip(input.texts).zip(input.states) {
        let next = patterns.len();
        let p = *patterns.entry(pattern(text, &words)).or_insert(next);
        for i in whole_words(ids, input.pieces, |id| ids_of.contains_key(&id)) {
            occurrences.push(Occurrence { word: ids[i], pattern: p, unit: unit(&states[i]) });
        }
    }
    let (centroids, threshold, closest) = fit(&occurrences).ok_or_else(|| {
        EncoderError::Config(
            "sense: no location word appears in two patterns of the fitted sentences, so \
             there is nothing to learn a threshold from: drop [sense] or give it the \
             catalogue's location words"
                .into(),
        )
    })?;
    let name = |id: &u32| ids_of[id].to_string();
    let table = Table {
        rule: RULE,
        model_id: input.model_id.to_string(),
        layer: cfg.layer,
        threshold,
        closest: name(&closest),
        sentences: input.ids.len(),
        patterns: patterns.len(),
        centroids: centroids.iter().map(|(id, c)| (name(id), c.clone())).collect(),
    };
    let json = serde_json::to_vec(&table).map_err(|e| EncoderError::Config(e.to_string()))?;
    write_atomically(&dir.join(FILE), &json)?;
    Ok(SenseReport {
        threshold,
        closest: table.closest,
        words: table.centroids.len(),
        patterns: table.patterns,
    })
}

/// Under a temporary name, then renamed: a reader never sees half a table.
fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), EncoderError> {
    let io = |e: std::io::Error| EncoderError::Corrupt {
        path: path.to_path_buf(),
        msg: format!("cannot write: {e}"),
    };
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(io)?;
    }
    let tmp = path.with_extension("json.tmp");
    std::fs::write(&tmp, bytes).map_err(io)?;
    std::fs::rename(&tmp, path).map_err(io)
}

fn add(acc: &mut [f32], v: &[f32]) {
    acc.iter_mut().zip(v).for_each(|(a, b)| *a += b);
}

fn dot(a: &[f32], b: &[f32]) -> f32 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn unit(v: &[f32]) -> Vec<f32> {
    let n = dot(v, v).sqrt();
    if n == 0.0 {
        return v.to_vec();
    }
    v.iter().map(|x| x / n).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn set(words: &[&str]) -> HashSet<String> {
        words.iter().map(|w| w.to_string()).collect()
    }

    #[test]
    fn a_pattern_is_the_sentence_without_its_location_words_however_written() {
        let w = set(&["north", "east", "top", "right", "corner"]);
        let p = |s| pattern(s, &w);
        assert_eq!(p("Agent, go to the north east corner"), "agent go to the");
        assert_eq!(p("Agent, go to the north-east corner"), "agent go to the");
        assert_eq!(p("Agent, go to the topright corner now"), "agent go to the now");
        // A word that only begins with one is the template's own.
        assert_eq!(p("Agent, northern lights"), "agent northern lights");
        assert_eq!(p("north"), "");
    }

    #[test]
    fn whole_words_skip_pieces_and_the_special_tokens() {
        // ids: [CLS]=0 right=1 ##er=2 right=1 [SEP]=3; 2 is a piece.
        let pieces = [false, false, true, false];
        let got = whole_words(&[0, 1, 2, 1, 3], &pieces, |id| id == 1);
        assert_eq!(got, [3], "the first `right` continues into `##er`");
        assert!(whole_words(&[1], &pieces, |_| true).is_empty());
    }

    fn occ(word: u32, pattern: usize, v: [f32; 2]) -> Occurrence {
        Occurrence { word, pattern, unit: unit(&v) }
    }

    #[test]
    fn the_threshold_is_the_lowest_cosine_with_the_other_patterns() {
        let o = [
            occ(1, 0, [1.0, 0.0]),
            occ(1, 1, [1.0, 0.0]),
            // Word 1 in pattern 2 leans away: its cosine with the others' sum (1, 0) is 0.6.
            occ(1, 2, [0.6, 0.8]),
            // Word 2 in one pattern only: it sets no threshold.
            occ(2, 0, [0.0, 1.0]),
        ];
        let (c, t, w) = fit(&o).unwrap();
        assert!((t - 0.6).abs() < 1e-6, "{t}");
        assert_eq!(w, 1);
        let c1 = &c[&1];
        assert!((dot(c1, c1) - 1.0).abs() < 1e-6 && c1[0] > c1[1]);
        assert!(fit(&o[3..]).is_none(), "one pattern teaches no threshold");
    }

    #[test]
    fn only_checked_words_further_than_the_threshold_drift_and_are_dropped() {
        let mut centroids = HashMap::new();
        centroids.insert(1, vec![1.0, 0.0]);
        let s = Sense { layer: 3, threshold: 0.8, centroids, digest: String::new() };
        let pieces = [false; 4];
        // [CLS] right(near) other right(far) [SEP]
        let ids = [0, 1, 2, 1, 3];
        let states =
            [vec![0.0, 1.0], vec![0.9, 0.1], vec![0.0, 1.0], vec![0.5, 0.5], vec![0.0, 1.0]];
        assert!(s.concerns(&ids, &pieces));
        let drifted = s.drifted(&ids, &states, &pieces);
        assert_eq!(drifted, [3]);
        assert_eq!(Sense::keep(&ids, &drifted), [0, 1, 2, 3]);
        assert!(!s.concerns(&[0, 2, 3], &pieces));
    }
}
