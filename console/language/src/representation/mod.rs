//! The task-representation stage between the sentence encoder and the policy: encoder
//! settings (pooling, layers), catalogue augmentation, post-processing fitted on the training
//! vectors, and optionally the goal decoder's estimate as the output. The policy sees a task
//! only through this stage's vector, so training, evaluation, the probe and the console must
//! all use the same fitted stage: it is described by a [`RepresentationConfig`], fitted on
//! the training catalogue, saved beside what uses it and keyed by [`Representation::key`].

mod abbreviations;
mod augment;
mod benchmark;
mod config;
mod error;
mod fitted;
mod flags;
mod pool;
mod post;
mod second_reading;
mod stage;
mod tuned;

pub use augment::{augment, Augment, Vocabulary};
pub use benchmark::{run_variant, BenchmarkConfig, Split, Variant, VariantResult, VariantsFile};
pub use config::{
    AttentionSettings, AugmentConfig, DecoderConfig, EncoderSettings, FlagsConfig, Output,
    RepresentationConfig, TuneSettings,
};
pub use error::RepresentationError;
pub use pool::{fit_pool, POOL_DIR};
pub use post::{Affine, PostConfig};
pub use second_reading::{flagged_rows, location_words, splice, SenseSettings};
pub use stage::{FitInput, Representation, DECODER_DIR, STAGE_FILE};
pub use tuned::tuned_embedder;
