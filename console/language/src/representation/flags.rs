//! The stage's own confidence calibration (`[flags]`): the flag threshold is chosen when the
//! stage is fitted, on folds of the training catalogue decoded by ensembles shaped like the
//! stage's own, and saved with it, so the console asks with the threshold that belongs to
//! the stage it loaded rather than a number copied from a report.

use std::sync::Arc;

use murmur_policy_api::host::PluginLibrary;

use super::benchmark::fold_data;
use super::config::{FlagsConfig, RepresentationConfig};
use super::RepresentationError;
use crate::catalogue::Catalogue;
use crate::embedding::Embedder;
use crate::probe::{calibrate, fold_families, Calibration};

/// Choose the threshold for `config`'s stage. `embedder` is the plain one (before any pool):
/// each fold fits its own pool, augmentation and post-processing on its training rows only.
pub(super) fn calibrate_stage(
    config: &RepresentationConfig,
    flags: &FlagsConfig,
    cat: &Catalogue,
    embedder: &mut Embedder,
    lib: &Arc<PluginLibrary>,
) -> Result<Calibration, RepresentationError> {
    let families = fold_families(cat, flags.folds, flags.folds);
    let seeds: Vec<u64> = (0..config.decoder.seeds as u64).collect();
    let settings = config.decoder.probe_settings();
    Ok(calibrate(lib, &settings, &seeds, &families, &mut |fold| {
        fold_data(cat, config, embedder, fold)
    })?)
}
