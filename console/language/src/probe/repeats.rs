//! Folds that are the same experiment. Two folds with the same training rows and the same
//! held-out rows give the same numbers (same data, same seed): word "sw" holds out exactly
//! the sentences of location "SW corner", the only phrase with that word. Scoring both
//! would count those sentences in two families' means, so they would weigh twice in the
//! validation score for no new information. The fold met first (the family named first in
//! `families`) is kept; the others are left out and reported.

use serde::Serialize;

use super::validation::{Fold, FoldFamily};

/// A fold left out because an earlier fold is the same experiment.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct RepeatedFold {
    /// The fold left out, e.g. `word "sw"`.
    pub fold: String,
    /// The fold kept, e.g. `location "SW corner"`.
    pub same_as: String,
}

/// `families` without the folds that repeat an earlier one (see the module note), and the
/// folds left out. A family whose folds all repeat earlier ones is kept, empty (validation
/// skips empty families).
pub fn distinct_folds(families: &[FoldFamily]) -> (Vec<FoldFamily>, Vec<RepeatedFold>) {
    let mut seen: Vec<(Vec<usize>, Vec<usize>, &str)> = Vec::new();
    let mut repeated = Vec::new();
    let kept = families
        .iter()
        .map(|fam| {
            let folds = fam
                .folds
                .iter()
                .filter(|fold| {
                    let (train, val) = (sorted(&fold.train), sorted(&fold.val));
                    match seen.iter().find(|(t, v, _)| *t == train && *v == val) {
                        Some((_, _, first)) => {
                            repeated.push(RepeatedFold {
                                fold: fold.name.clone(),
                                same_as: (*first).to_owned(),
                            });
                            false
                        }
                        None => {
                            seen.push((train, val, fold.name.as_str()));
                            true
                        }
                    }
                })
                .cloned()
                .collect::<Vec<Fold>>();
            FoldFamily { name: fam.name.clone(), folds }
        })
        .collect();
    (kept, repeated)
}

/// One line naming the folds left out, or `None` when there are none.
pub fn describe_repeats(repeated: &[RepeatedFold]) -> Option<String> {
    let each: Vec<String> =
        repeated.iter().map(|r| format!("{} (= {})", r.fold, r.same_as)).collect();
    (!each.is_empty()).then(|| {
        format!("folds left out as the same experiment as an earlier fold: {}", each.join(", "))
    })
}

fn sorted(rows: &[usize]) -> Vec<usize> {
    let mut r = rows.to_vec();
    r.sort_unstable();
    r
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::catalogue::Catalogue;
    use crate::probe::{family, FamilyKind};

    fn fold(name: &str, train: &[usize], val: &[usize]) -> Fold {
        Fold { name: name.into(), train: train.to_vec(), val: val.to_vec() }
    }

    #[test]
    fn a_fold_with_the_same_rows_as_an_earlier_one_is_left_out_and_named() {
        let a = FoldFamily { name: "a".into(), folds: vec![fold("a1", &[0, 1], &[2, 3])] };
        let b = FoldFamily {
            name: "b".into(),
            folds: vec![
                fold("b1", &[1, 0], &[3, 2]),
                // Same held-out rows, fewer training rows: another experiment.
                fold("b2", &[0], &[2, 3]),
                fold("b3", &[2, 3], &[0, 1]),
            ],
        };
        let (kept, repeated) = distinct_folds(&[a.clone(), b]);
        assert_eq!(kept[0], a);
        let names: Vec<&str> = kept[1].folds.iter().map(|f| f.name.as_str()).collect();
        assert_eq!(names, ["b2", "b3"]);
        assert_eq!(repeated, [RepeatedFold { fold: "b1".into(), same_as: "a1".into() }]);
        assert_eq!(
            describe_repeats(&repeated).as_deref(),
            Some("folds left out as the same experiment as an earlier fold: b1 (= a1)")
        );
        assert_eq!(describe_repeats(&[]), None);
    }

    #[test]
    fn with_a_fold_per_phrase_and_word_only_the_two_letter_corners_words_repeat_a_location_fold() {
        let cat = Catalogue::builtin();
        let families: Vec<FoldFamily> =
            [FamilyKind::Template, FamilyKind::Location, FamilyKind::Cross, FamilyKind::Word]
                .into_iter()
                .map(|k| {
                    family(
                        &cat,
                        k,
                        if matches!(k, FamilyKind::Template | FamilyKind::Cross) { 3 } else { 0 },
                    )
                })
                .collect();
        let (kept, repeated) = distinct_folds(&families);
        let pairs: Vec<(&str, &str)> =
            repeated.iter().map(|r| (r.fold.as_str(), r.same_as.as_str())).collect();
        assert_eq!(
            pairs,
            [
                ("word \"ne\"", "location \"NE corner\""),
                ("word \"nw\"", "location \"NW corner\""),
                ("word \"se\"", "location \"SE corner\""),
                ("word \"sw\"", "location \"SW corner\""),
            ]
        );
        let sizes: Vec<usize> = kept.iter().map(|f| f.folds.len()).collect();
        let before: Vec<usize> = families.iter().map(|f| f.folds.len()).collect();
        assert_eq!(sizes, [before[0], before[1], before[2], before[3] - 4]);
    }
}
