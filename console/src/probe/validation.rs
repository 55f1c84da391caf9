//! Choosing the learning rate and epochs without the test tasks: leave-one-template-out
//! folds of the training tasks (train on all but one template, score on that template's
//! sentences), because the test split's hard part is an unseen template.

use std::sync::Arc;

use murmur_policy_api::host::PluginLibrary;
use serde::{Deserialize, Serialize};

use super::decoder::{GoalData, GoalDecoder, Manifest};
use super::scoring::mean;
use super::{ProbeError, ProbeSettings};
use crate::tasks::Catalogue;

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

/// One fold per template that occurs in the training split.
pub fn leave_one_template_out(cat: &Catalogue) -> Vec<Fold> {
    let origins = cat.train_origins();
    let mut templates: Vec<usize> = origins.iter().map(|o| o.template).collect();
    templates.sort_unstable();
    templates.dedup();
    templates
        .into_iter()
        .map(|t| {
            let (val, train): (Vec<usize>, Vec<usize>) =
                (0..origins.len()).partition(|&i| origins[i].template == t);
            Fold { name: format!("template \"{}\"", cat.templates()[t]), train, val }
        })
        .collect()
}

/// Mean validation error over folds, sampled every `eval_every` epochs, for one lr.
#[derive(Debug, Clone, Serialize)]
pub struct Curve {
    /// Learning rate.
    pub lr: f64,
    /// Sample epochs.
    pub epochs: Vec<usize>,
    /// Mean over folds of the validation goal error at each sample, metres.
    pub val_mean_m: Vec<f64>,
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
}

#[derive(Deserialize)]
struct Report {
    epochs: Vec<usize>,
    val_mean_dist: Vec<f64>,
}

/// Rows `idx` of the flat `[n, dim]` matrix `x`.
pub fn select_rows(x: &[f32], dim: usize, idx: &[usize]) -> Vec<f32> {
    idx.iter().flat_map(|&i| x[i * dim..(i + 1) * dim].iter().copied()).collect()
}

/// Sweep `lrs` over `folds`, up to `settings.epochs`, with one seed.
pub fn validate(
    lib: &Arc<PluginLibrary>,
    settings: &ProbeSettings,
    lrs: &[f64],
    folds: &[Fold],
    train: GoalData<'_>,
    seed: u64,
) -> Result<Validation, ProbeError> {
    if folds.is_empty() || lrs.is_empty() {
        return Err(ProbeError::Invalid(
            "validation needs at least one fold and one learning rate".into(),
        ));
    }
    let mut curves = Vec::new();
    for &lr in lrs {
        let s = ProbeSettings { lr, ..settings.clone() };
        let mut per_fold: Vec<Report> = Vec::new();
        for f in folds {
            let (tx, vx) = (
                select_rows(train.x, train.dim, &f.train),
                select_rows(train.x, train.dim, &f.val),
            );
            let tg: Vec<[f64; 2]> = f.train.iter().map(|&i| train.goals[i]).collect();
            let vg: Vec<[f64; 2]> = f.val.iter().map(|&i| train.goals[i]).collect();
            let (_, reports) = GoalDecoder::fit(
                lib,
                &s,
                &[seed],
                GoalData { dim: train.dim, x: &tx, goals: &tg },
                Some(GoalData { dim: train.dim, x: &vx, goals: &vg }),
                blank_manifest(),
            )?;
            let r: Report = serde_json::from_str(&reports[0])
                .map_err(|e| ProbeError::Plugin(format!("probe report: {e}")))?;
            per_fold.push(r);
        }
        let epochs = per_fold[0].epochs.clone();
        let val_mean_m = (0..epochs.len())
            .map(|j| mean(per_fold.iter().filter_map(|r| r.val_mean_dist.get(j).copied())))
            .collect();
        curves.push(Curve { lr, epochs, val_mean_m });
    }
    let (best_lr, best_epochs, best_val_m) = curves
        .iter()
        .flat_map(|c| c.epochs.iter().zip(&c.val_mean_m).map(move |(e, v)| (c.lr, *e, *v)))
        .min_by(|a, b| a.2.total_cmp(&b.2))
        .ok_or_else(|| ProbeError::Invalid("no validation samples".into()))?;
    Ok(Validation {
        folds: folds.iter().map(|f| f.name.clone()).collect(),
        curves,
        best_lr,
        best_epochs,
        best_val_m,
    })
}

/// A manifest for fold models that are never saved.
fn blank_manifest() -> Manifest {
    Manifest {
        format: 1,
        embedding_key: String::new(),
        model_id: String::new(),
        dim: 0,
        seeds: Vec::new(),
        lr: 0.0,
        epochs: 0,
        trained_on: "validation fold".into(),
        train_tasks: 0,
    }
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
}
