//! Choosing the learning rate and epochs (and, in the variant benchmark, the representation)
//! without the test tasks: folds carved from the training tasks only. Two families, because
//! the test split holds out both a template ("go to the {}") and a location phrase ("north
//! east corner"): leave-one-template-out (train on all but one template, score that template's
//! sentences) and leave-one-location-out (train on all but one location phrase and its
//! reorderings, score their sentences; other phrases for the same direction stay in
//! training, as in the test split).
//! A third family, leave-template-and-location-out ([`cross_family`]), holds out a template
//! and a location together and scores only their crossings, as the test split's "go to the
//! north east corner" (unseen template, unseen location) is scored.
//! A fourth, leave-one-word-out ([`leave_one_word_out`]), hides one word of the location
//! phrases from training, as an operator's own words are hidden from the catalogue.
//! The validation score is the mean over the families of each family's mean fold error,
//! each distinct experiment counted once ([`distinct_folds`]).

use std::sync::Arc;

use murmur_policy_api::host::PluginLibrary;
use serde::{Deserialize, Serialize};

use super::decoder::{GoalData, GoalDecoder, Manifest};
use super::repeats::{distinct_folds, RepeatedFold};
use super::scoring::mean;
use super::{ProbeError, ProbeSettings};
use crate::catalogue::{Catalogue, Origin};

/// Train rows and held-out rows (indices into the catalogue's training tasks).
#[derive(Debug, Clone, PartialEq)]
pub struct Fold {
    /// E.g. `template "reach the {}"`.
    pub name: String,
    /// Rows to train on.
    pub train: Vec<usize>,
    /// Rows to score.
    pub val: Vec<usize>,
}

/// Folds of one kind (e.g. every leave-one-template-out fold).
#[derive(Debug, Clone, PartialEq)]
pub struct FoldFamily {
    /// `template` or `location`.
    pub name: String,
    /// Its folds.
    pub folds: Vec<Fold>,
}

/// One fold per distinct value of `key` over the training origins.
fn leave_one_out(
    cat: &Catalogue,
    key: impl Fn(&Origin) -> usize,
    name: impl Fn(usize) -> String,
) -> Vec<Fold> {
    let origins = cat.train_origins();
    let mut values: Vec<usize> = origins.iter().map(&key).collect();
    values.sort_unstable();
    values.dedup();
    values
        .into_iter()
        .map(|v| {
            let (val, train): (Vec<usize>, Vec<usize>) =
                (0..origins.len()).partition(|&i| key(&origins[i]) == v);
            Fold { name: name(v), train, val }
        })
        .collect()
}

/// One fold per template that occurs in the training split.
pub fn leave_one_template_out(cat: &Catalogue) -> Vec<Fold> {
    leave_one_out(cat, |o| o.template, |t| format!("template \"{}\"", cat.templates()[t]))
}

/// One fold per location of the training split, all its sentences held out. A location is
/// a phrase with its reorderings (the same words in another order: "north west corner" and
/// "west north corner"): with one held out and its twin in training, the fold would score
/// word order, not a place named in words the decoder never saw together. Other phrases
/// for the same direction ("NW corner", "top left corner") stay in training, as in the test
/// split.
pub fn leave_one_location_out(cat: &Catalogue) -> Vec<Fold> {
    let sets = word_sets(cat);
    let trained: Vec<usize> = cat.train_origins().iter().map(|o| o.location).collect();
    // Named by the phrases it holds out (a test-only twin holds out nothing).
    let name = |l: usize| {
        let phrases: Vec<String> = (0..sets.len())
            .filter(|&k| sets[k] == l && trained.contains(&k))
            .map(|k| format!("\"{}\"", cat.locations()[k].phrase))
            .collect();
        format!("location {}", phrases.join(" + "))
    };
    leave_one_out(cat, |o| sets[o.location], name)
}

/// One fold per word of the training location phrases (any case): every training sentence
/// whose location phrase has that word is held out, so the decoder never sees the word and
/// must read the held-out sentences through what the encoder knows of it ("upper" with
/// "top" still in training; "edge" with only corners left). The other families hold out a
/// phrase or a template, but every direction word stays in training; an operator's own
/// words ("side", "northern") are the case this family measures. Folds overlap (a sentence
/// has several words), so each word's fold is scored on its own. A word in every training
/// phrase (a catalogue of corners only) would leave nothing to train on and gets no fold.
pub fn leave_one_word_out(cat: &Catalogue) -> Vec<Fold> {
    let origins = cat.train_origins();
    let phrase_words: Vec<Vec<String>> =
        cat.locations().iter().map(|l| phrase_words(&l.phrase)).collect();
    let words: std::collections::BTreeSet<&String> =
        origins.iter().flat_map(|o| &phrase_words[o.location]).collect();
    words
        .into_iter()
        .map(|w| {
            let (val, train): (Vec<usize>, Vec<usize>) =
                (0..origins.len()).partition(|&i| phrase_words[origins[i].location].contains(w));
            Fold { name: format!("word \"{w}\""), train, val }
        })
        .filter(|f| !f.train.is_empty())
        .collect()
}

/// A location phrase's words, lowercased, sorted.
fn phrase_words(phrase: &str) -> Vec<String> {
    let mut w: Vec<String> = phrase.split_whitespace().map(str::to_lowercase).collect();
    w.sort_unstable();
    w
}

/// For each location phrase, the index of the first phrase made of the same words (in any
/// order, any case).
fn word_sets(cat: &Catalogue) -> Vec<usize> {
    let keys: Vec<Vec<String>> = cat.locations().iter().map(|l| phrase_words(&l.phrase)).collect();
    keys.iter().enumerate().map(|(i, k)| keys.iter().position(|o| o == k).unwrap_or(i)).collect()
}

/// Merge `folds` into at most `groups` folds (fold i joins group i mod groups), each holding
/// out the union of its members' rows: fewer, larger folds for a quicker benchmark.
pub fn grouped(folds: Vec<Fold>, groups: usize) -> Vec<Fold> {
    if groups == 0 || groups >= folds.len() {
        return folds;
    }
    let rows = folds.first().map_or(0, |f| f.train.len() + f.val.len());
    (0..groups)
        .map(|g| {
            let members: Vec<&Fold> = folds.iter().skip(g).step_by(groups).collect();
            let mut held = vec![false; rows];
            members.iter().flat_map(|f| &f.val).for_each(|&i| held[i] = true);
            let names: Vec<&str> = members.iter().map(|f| f.name.as_str()).collect();
            Fold {
                name: names.join(" + "),
                train: (0..rows).filter(|&i| !held[i]).collect(),
                val: (0..rows).filter(|&i| held[i]).collect(),
            }
        })
        .collect()
}

/// A validation fold family.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FamilyKind {
    /// Leave-one-template-out.
    Template,
    /// Leave-one-location-out (a phrase with its reorderings).
    Location,
    /// Leave-template-and-location-out, scored on their crossings ([`cross_family`]).
    Cross,
    /// Leave-one-word-out over the location phrases' words ([`leave_one_word_out`]).
    Word,
}

impl FamilyKind {
    /// Its name in files and reports (the fold family's name).
    pub fn name(self) -> &'static str {
        match self {
            Self::Template => "template",
            Self::Location => "location",
            Self::Cross => "cross",
            Self::Word => "word",
        }
    }
}

/// The fewest folds the cross family takes: with one, every sentence would pair a held-out
/// template with a held-out location, leaving nothing to train on.
pub const MIN_CROSS_FOLDS: usize = 2;

/// The `kind` family, merged into `groups` folds (see [`grouped`]; 0 keeps one fold per
/// template / location; the cross family takes at least [`MIN_CROSS_FOLDS`]).
pub fn family(cat: &Catalogue, kind: FamilyKind, groups: usize) -> FoldFamily {
    let merged =
        |folds: Vec<Fold>| FoldFamily { name: kind.name().into(), folds: grouped(folds, groups) };
    match kind {
        FamilyKind::Template => merged(leave_one_template_out(cat)),
        FamilyKind::Location => merged(leave_one_location_out(cat)),
        FamilyKind::Cross => cross_family(cat, groups),
        FamilyKind::Word => merged(leave_one_word_out(cat)),
    }
}

/// Refuse a family with a fold that holds out every training sentence (merged folds hold
/// out their members' union: two word groups with "corner" and "edge" leave nothing).
pub fn check_trainable(families: &[FoldFamily]) -> Result<(), ProbeError> {
    let mut folds = families.iter().flat_map(|f| f.folds.iter().map(move |x| (f, x)));
    match folds.find(|(_, fold)| fold.train.is_empty()) {
        None => Ok(()),
        Some((fam, fold)) => Err(ProbeError::Invalid(format!(
            "validation fold {} of the {} family holds out every training sentence (a merged \
             fold holds out all its members' sentences): merge the {} family into more folds, \
             up to one fold per {}",
            fold.name, fam.name, fam.name, fam.name
        ))),
    }
}

/// Both families, each merged into that many folds (see [`family`]; 0 keeps one fold per
/// template / location).
pub fn fold_families(
    cat: &Catalogue,
    template_groups: usize,
    location_groups: usize,
) -> Vec<FoldFamily> {
    vec![
        family(cat, FamilyKind::Template, template_groups),
        family(cat, FamilyKind::Location, location_groups),
    ]
}

/// The leave-template-and-location-out family in `groups` folds (at least
/// [`MIN_CROSS_FOLDS`]): fold g holds
/// out template group g and location group g (merged as [`grouped`] merges them) together,
/// trains on the sentences with neither and scores the sentences with both, so every
/// scored sentence pairs a template and a location phrase the decoder never saw.
fn cross_family(cat: &Catalogue, groups: usize) -> FoldFamily {
    let groups = groups.max(MIN_CROSS_FOLDS);
    let templates = grouped(leave_one_template_out(cat), groups);
    let locations = grouped(leave_one_location_out(cat), groups);
    let rows = cat.train_origins().len();
    let folds = templates
        .iter()
        .zip(&locations)
        .map(|(t, l)| {
            let mut held = vec![(false, false); rows];
            t.val.iter().for_each(|&i| held[i].0 = true);
            l.val.iter().for_each(|&i| held[i].1 = true);
            Fold {
                name: format!("{} x {}", t.name, l.name),
                train: (0..rows).filter(|&i| held[i] == (false, false)).collect(),
                val: (0..rows).filter(|&i| held[i] == (true, true)).collect(),
            }
        })
        .collect();
    FoldFamily { name: FamilyKind::Cross.name().into(), folds }
}

/// One family's mean fold error at each sample epoch.
#[derive(Debug, Clone, Serialize)]
pub struct FamilyCurve {
    /// Family name.
    pub family: String,
    /// Mean over its folds, metres.
    pub val_mean_m: Vec<f64>,
}

/// Mean validation error over families, sampled every `eval_every` epochs, for one lr.
#[derive(Debug, Clone, Serialize)]
pub struct Curve {
    /// Learning rate.
    pub lr: f64,
    /// Sample epochs.
    pub epochs: Vec<usize>,
    /// Mean over families of each family's mean fold error at each sample, metres.
    pub val_mean_m: Vec<f64>,
    /// Per family.
    pub per_family: Vec<FamilyCurve>,
}

/// The result of a validation sweep.
#[derive(Debug, Clone, Serialize)]
pub struct Validation {
    /// Fold names.
    pub folds: Vec<String>,
    /// One curve per learning rate.
    pub curves: Vec<Curve>,
    /// The best (lr, epochs) and its validation error.
    pub best_lr: f64,
    /// See `best_lr`.
    pub best_epochs: usize,
    /// See `best_lr`.
    pub best_val_m: f64,
    /// Each family's mean fold error at the best point, `(family, metres)`.
    pub best_per_family: Vec<(String, f64)>,
    /// Each fold's error at the best point, `(fold, metres)`, in `folds` order: which
    /// template, phrase or word a representation fails on.
    pub best_per_fold: Vec<(String, f64)>,
    /// Folds left out because an earlier fold is the same experiment ([`distinct_folds`]).
    pub repeated: Vec<RepeatedFold>,
}

#[derive(Deserialize)]
struct Report {
    epochs: Vec<usize>,
    val_mean_dist: Vec<f64>,
}

/// A fold's training and held-out data, as the caller prepares it (e.g. augmented and
/// post-processed with what was fitted on the fold's train rows only).
#[derive(Debug, Clone, Default)]
pub struct FoldData {
    /// Vector width.
    pub dim: usize,
    /// `[n_train, dim]`.
    pub train_x: Vec<f32>,
    /// `n_train` goals.
    pub train_goals: Vec<[f64; 2]>,
    /// `[n_val, dim]`.
    pub val_x: Vec<f32>,
    /// `n_val` goals.
    pub val_goals: Vec<[f64; 2]>,
    /// Each held-out row's share of pooling weight on words the fold's pool never saw, when
    /// its pool reports one (the calibration can then flag on it).
    pub val_unseen: Option<Vec<f64>>,
    /// Each training row's words as the fold's encoder read them, when it says (the
    /// calibration then learns place words from them).
    pub train_words: Option<Vec<Vec<String>>>,
    /// Each held-out row's words, likewise.
    pub val_words: Option<Vec<Vec<String>>>,
    /// The site's places: every goal a sentence may name, held out or not.
    pub places: Vec<[f64; 2]>,
}

/// Rows `idx` of the flat `[n, dim]` matrix `x`.
pub fn select_rows(x: &[f32], dim: usize, idx: &[usize]) -> Vec<f32> {
    idx.iter().flat_map(|&i| x[i * dim..(i + 1) * dim].iter().copied()).collect()
}

/// The plain fold data: `train`'s rows as they are.
pub fn plain_fold_data(train: GoalData<'_>, fold: &Fold) -> FoldData {
    FoldData {
        dim: train.dim,
        train_x: select_rows(train.x, train.dim, &fold.train),
        train_goals: fold.train.iter().map(|&i| train.goals[i]).collect(),
        val_x: select_rows(train.x, train.dim, &fold.val),
        val_goals: fold.val.iter().map(|&i| train.goals[i]).collect(),
        val_unseen: None,
        train_words: None,
        val_words: None,
        places: Vec::new(),
    }
}

/// Sweep `lrs` over `folds` (one family), up to `settings.epochs`, with one seed.
pub fn validate(
    lib: &Arc<PluginLibrary>,
    settings: &ProbeSettings,
    lrs: &[f64],
    folds: &[Fold],
    train: GoalData<'_>,
    seed: u64,
) -> Result<Validation, ProbeError> {
    let family = FoldFamily { name: "folds".into(), folds: folds.to_vec() };
    validate_families(lib, settings, lrs, &[family], seed, &mut |f| Ok(plain_fold_data(train, f)))
}

/// Sweep `lrs` over every fold of `families` with one seed; `data` prepares each fold's
/// data (called once per fold). The score is the mean over families of the mean fold error.
pub fn validate_families(
    lib: &Arc<PluginLibrary>,
    settings: &ProbeSettings,
    lrs: &[f64],
    families: &[FoldFamily],
    seed: u64,
    data: &mut dyn FnMut(&Fold) -> Result<FoldData, ProbeError>,
) -> Result<Validation, ProbeError> {
    if families.iter().all(|f| f.folds.is_empty()) || lrs.is_empty() {
        return Err(ProbeError::Invalid(
            "validation needs at least one fold and one learning rate".into(),
        ));
    }
    check_trainable(families)?;
    let (families, repeated) = distinct_folds(families);
    // reports[family][lr][fold]
    let mut reports: Vec<Vec<Vec<Report>>> = Vec::new();
    for fam in families.iter().filter(|f| !f.folds.is_empty()) {
        let mut per_lr: Vec<Vec<Report>> = lrs.iter().map(|_| Vec::new()).collect();
        for fold in &fam.folds {
            let d = data(fold)?;
            for (j, &lr) in lrs.iter().enumerate() {
                per_lr[j].push(fit_fold(lib, &ProbeSettings { lr, ..settings.clone() }, &d, seed)?);
            }
        }
        reports.push(per_lr);
    }
    let names: Vec<&FoldFamily> = families.iter().filter(|f| !f.folds.is_empty()).collect();
    let curves: Vec<Curve> = lrs
        .iter()
        .enumerate()
        .map(|(j, &lr)| {
            let epochs = reports[0][j][0].epochs.clone();
            let per_family: Vec<FamilyCurve> = names
                .iter()
                .zip(&reports)
                .map(|(fam, r)| FamilyCurve {
                    family: fam.name.clone(),
                    val_mean_m: fold_mean(&r[j], epochs.len()),
                })
                .collect();
            let val_mean_m = (0..epochs.len())
                .map(|k| mean(per_family.iter().map(|f| f.val_mean_m[k])))
                .collect();
            Curve { lr, epochs, val_mean_m, per_family }
        })
        .collect();
    let (ci, k) = curves
        .iter()
        .enumerate()
        .flat_map(|(ci, c)| (0..c.epochs.len()).map(move |k| (ci, k)))
        .min_by(|a, b| curves[a.0].val_mean_m[a.1].total_cmp(&curves[b.0].val_mean_m[b.1]))
        .ok_or_else(|| ProbeError::Invalid("no validation samples".into()))?;
    let best = &curves[ci];
    let best_per_fold = names
        .iter()
        .zip(&reports)
        .flat_map(|(fam, r)| fam.folds.iter().zip(&r[ci]))
        .map(|(fold, rep)| {
            (fold.name.clone(), rep.val_mean_dist.get(k).copied().unwrap_or(f64::NAN))
        })
        .collect();
    Ok(Validation {
        folds: names.iter().flat_map(|f| f.folds.iter().map(|x| x.name.clone())).collect(),
        best_lr: best.lr,
        best_epochs: best.epochs[k],
        best_val_m: best.val_mean_m[k],
        best_per_family: best
            .per_family
            .iter()
            .map(|f| (f.family.clone(), f.val_mean_m[k]))
            .collect(),
        best_per_fold,
        repeated,
        curves,
    })
}

/// Mean over folds at each of `samples` sample points.
fn fold_mean(per_fold: &[Report], samples: usize) -> Vec<f64> {
    (0..samples)
        .map(|k| mean(per_fold.iter().filter_map(|r| r.val_mean_dist.get(k).copied())))
        .collect()
}

/// Train one member on a fold and return its validation curve.
fn fit_fold(
    lib: &Arc<PluginLibrary>,
    settings: &ProbeSettings,
    d: &FoldData,
    seed: u64,
) -> Result<Report, ProbeError> {
    let (_, reports) = GoalDecoder::fit(
        lib,
        settings,
        &[seed],
        GoalData { dim: d.dim, x: &d.train_x, goals: &d.train_goals },
        Some(GoalData { dim: d.dim, x: &d.val_x, goals: &d.val_goals }),
        Manifest::unsaved(d.dim, "validation fold"),
    )?;
    serde_json::from_str(&reports[0]).map_err(|e| ProbeError::Plugin(format!("probe report: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn folds_hold_out_each_training_template_once() {
        let cat = Catalogue::builtin();
        let folds = leave_one_template_out(&cat);
        assert_eq!(folds.len(), 11);
        for f in &folds {
            assert_eq!(f.val.len(), 36);
            assert_eq!(f.train.len(), 360);
            let held = cat.train_origins()[f.val[0]].template;
            assert!(f.train.iter().all(|&i| cat.train_origins()[i].template != held));
        }
        let mut all: Vec<usize> = folds.iter().flat_map(|f| f.val.clone()).collect();
        all.sort_unstable();
        assert_eq!(all, (0..396).collect::<Vec<_>>());
    }

    #[test]
    fn location_folds_hold_out_each_phrase_with_its_reorderings() {
        let cat = Catalogue::builtin();
        let folds = leave_one_location_out(&cat);
        // 36 training phrases: 10 edges, 4 two-letter corners, and 11 corners named in both
        // word orders (22 phrases), one fold each.
        assert_eq!(folds.len(), 25);
        let o = cat.train_origins();
        let phrase = |i: usize| cat.locations()[o[i].location].phrase.as_str();
        let mut all: Vec<usize> = folds.iter().flat_map(|f| f.val.clone()).collect();
        all.sort_unstable();
        assert_eq!(all, (0..396).collect::<Vec<_>>());
        for f in &folds {
            let mut held: Vec<&str> = f.val.iter().map(|&i| phrase(i)).collect();
            held.sort_unstable();
            held.dedup();
            assert_eq!(f.val.len(), 11 * held.len(), "{}", f.name);
            assert_eq!(f.train.len() + f.val.len(), 396);
            assert!(f.train.iter().all(|&i| !held.contains(&phrase(i))), "{}", f.name);
        }
        let twins = folds.iter().find(|f| f.name.contains("\"north west corner\"")).unwrap();
        assert_eq!(twins.name, "location \"north west corner\" + \"west north corner\"");
        assert_eq!(twins.val.len(), 22);
        let alone = folds.iter().find(|f| f.name.contains("NW corner")).unwrap();
        assert_eq!(alone.val.len(), 11);
        assert!(folds.iter().all(|f| !f.name.contains("north east corner")));
    }

    #[test]
    fn word_folds_hide_each_location_word_from_training() {
        let cat = Catalogue::builtin();
        let folds = leave_one_word_out(&cat);
        let names: Vec<&str> = folds.iter().map(|f| f.name.as_str()).collect();
        // The 16 words of the 36 training phrases: 4 compass words, 6 other direction
        // words (top, bottom, upper, lower, left, right), 4 abbreviations, 2 kinds of place.
        assert_eq!(folds.len(), 16, "{names:?}");
        let words = |i: usize| -> Vec<String> {
            cat.train()[i]
                .command
                .split(|c: char| !c.is_alphanumeric())
                .map(str::to_lowercase)
                .collect()
        };
        for f in &folds {
            let w = f.name.trim_start_matches("word \"").trim_end_matches('"');
            assert_eq!(f.train.len() + f.val.len(), 396, "{}", f.name);
            assert!(f.val.iter().all(|&i| words(i).iter().any(|x| x == w)), "{}", f.name);
            assert!(f.train.iter().all(|&i| !words(i).iter().any(|x| x == w)), "{}", f.name);
        }
        let held = |w: &str| folds.iter().find(|f| f.name == format!("word \"{w}\"")).unwrap();
        // 10 edge phrases and 26 corner phrases, 11 templates each; "north" in three
        // phrases ("north east corner" is test-only); "ne" in one.
        let sizes: Vec<usize> =
            ["edge", "corner", "north", "ne"].iter().map(|w| held(w).val.len()).collect();
        assert_eq!(sizes, [110, 286, 33, 11]);
        let bench = family(&cat, FamilyKind::Word, 4);
        assert_eq!((bench.name.as_str(), bench.folds.len()), ("word", 4));
        assert!(check_trainable(&[bench]).is_ok());
        // Two groups: one holds "corner" and "edge" together, so nothing is left to train on.
        let two = family(&cat, FamilyKind::Word, 2);
        let e = check_trainable(&[two]).unwrap_err().to_string();
        assert!(
            e.contains("holds out every training sentence") && e.contains("word family"),
            "{e}"
        );
    }

    #[test]
    fn a_word_in_every_phrase_gets_no_fold() {
        let dir = crate::catalogue::tests::catalogue_dir_with(&[
            ("locations.tsv", "north west corner\t1\t-1\nsouth east corner\t-1\t1\n"),
            (
                "train.txt",
                "Agent, reach the north west corner\nAgent, reach the south east corner\n",
            ),
            ("test.txt", "# none\n"),
        ]);
        let cat = Catalogue::from_dir(dir.path()).unwrap();
        let names: Vec<String> = leave_one_word_out(&cat).into_iter().map(|f| f.name).collect();
        assert_eq!(names, ["word \"east\"", "word \"north\"", "word \"south\"", "word \"west\""]);
        assert!(check_trainable(&[family(&cat, FamilyKind::Word, 0)]).is_ok());
    }

    #[test]
    fn cross_folds_score_only_sentences_with_both_held_out() {
        let cat = Catalogue::builtin();
        let o = cat.train_origins();
        let fam = cross_family(&cat, 3);
        assert_eq!(fam.name, "cross");
        assert_eq!(fam.folds.len(), 3);
        let mut scored: Vec<usize> = fam.folds.iter().flat_map(|f| f.val.clone()).collect();
        scored.sort_unstable();
        scored.dedup();
        assert_eq!(scored.len(), fam.folds.iter().map(|f| f.val.len()).sum::<usize>());
        for f in &fam.folds {
            assert!(!f.val.is_empty() && f.train.len() > 100, "{}", f.name);
            let held_t: Vec<usize> = f.val.iter().map(|&i| o[i].template).collect();
            let held_l: Vec<usize> = f.val.iter().map(|&i| o[i].location).collect();
            // Training never sees a held-out template or a held-out location phrase...
            assert!(f.train.iter().all(|&i| !held_t.contains(&o[i].template)), "{}", f.name);
            assert!(f.train.iter().all(|&i| !held_l.contains(&o[i].location)), "{}", f.name);
            // ...and every crossing of them is scored, nothing else is dropped.
            let both =
                |i: &usize| held_t.contains(&o[*i].template) && held_l.contains(&o[*i].location);
            assert_eq!(f.val.len(), (0..396).filter(both).count(), "{}", f.name);
            let neither =
                |i: &usize| !held_t.contains(&o[*i].template) && !held_l.contains(&o[*i].location);
            assert_eq!(f.train.len(), (0..396).filter(neither).count(), "{}", f.name);
        }
        // Template group 0 (templates 0, 3, 6, 9) by location group 0: a reordering pair
        // stays together in one group.
        let twins = |f: &Fold| f.name.contains("\"north west corner\" + \"west north corner\"");
        assert_eq!(fam.folds.iter().filter(|f| twins(f)).count(), 1);
        let two = cross_family(&cat, 0);
        assert!(two.folds.len() == 2 && two.folds.iter().all(|f| !f.train.is_empty()));
    }

    #[test]
    fn grouping_partitions_the_held_out_rows() {
        let cat = Catalogue::builtin();
        let folds = grouped(leave_one_template_out(&cat), 3);
        assert_eq!(folds.len(), 3);
        let mut all: Vec<usize> = folds.iter().flat_map(|f| f.val.clone()).collect();
        all.sort_unstable();
        assert_eq!(all, (0..396).collect::<Vec<_>>());
        // 11 templates of 36 sentences: groups of 4, 4 and 3.
        let sizes: Vec<usize> = folds.iter().map(|f| f.val.len()).collect();
        assert_eq!(sizes, [144, 144, 108]);
        for f in &folds {
            assert!(f.train.iter().all(|i| !f.val.contains(i)));
            assert_eq!(f.train.len() + f.val.len(), 396);
        }
        assert_eq!(grouped(leave_one_template_out(&cat), 0).len(), 11);
        let fams = fold_families(&cat, 0, 4);
        assert_eq!((fams[0].folds.len(), fams[1].folds.len()), (11, 4));
    }
}
