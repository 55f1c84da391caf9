//! The latent-space probe: a decoder from task vector to goal (the paper's MLP), trained on
//! the training tasks and scored on held-out ones, to tell whether an encoder's space
//! generalises; and, saved, the library call that shows an operator where a sentence points
//! before anything moves. Training and inference run in the encoder plugin (candle); this
//! side holds the data, the ensemble over seeds, scoring and validation.

mod confidence;
mod decoder;
mod error;
mod locator;
mod repeats;
mod run;
mod scoring;
mod settings;
mod validation;

pub use confidence::{
    calibrate, choose_rule, choose_threshold, Calibration, FlagCounts, FoldRead, Rule, BAD_ERROR_M,
    CONFIDENCE_FILE,
};
pub use decoder::{combine, distance, GoalData, GoalDecoder, GoalEstimate, Manifest, MANIFEST};
pub use error::ProbeError;
pub use locator::{default_probe_dir, SentenceLocator};
pub use repeats::{describe_repeats, distinct_folds, RepeatedFold};
pub use run::{run_probe, ProbeReport, ProbeRun};
pub use scoring::{mean, score, SplitScore, TaskScore};
pub use settings::{ProbeSettings, DEFAULT_EPOCHS, DEFAULT_LR, DEFAULT_SEEDS};
pub use validation::{
    family, fold_families, grouped, leave_one_location_out, leave_one_template_out,
    leave_one_word_out, plain_fold_data, select_rows, validate, validate_families, Curve,
    FamilyCurve, FamilyKind, Fold, FoldData, FoldFamily, Validation, MIN_CROSS_FOLDS,
};
